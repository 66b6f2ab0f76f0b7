// SPDX-License-Identifier: MIT
#include <openssl/err.h>
#include <openssl/x509v3.h>

#include <asio/ip/address.hpp>
#include <stdexcept>

#include "daemon/net/tls_context.hpp"

namespace wandrec::net {
namespace {

void load(const char* what, const std::filesystem::path& file, bool (*fn)(SSL_CTX*, const char*),
          SSL_CTX* ctx) {
  if (file.empty()) throw std::runtime_error(std::string("TLS: no ") + what + " file configured");
  ERR_clear_error();
  if (!fn(ctx, file.c_str()))
    throw std::runtime_error(std::string("TLS: cannot load the ") + what + " " + file.string() +
                             ": " + openssl_errors());
}

void configure(asio::ssl::context& c, const TlsSettings& tls) {
  SSL_CTX* ctx = c.native_handle();
  SSL_CTX_set_min_proto_version(ctx, TLS1_3_VERSION);
  SSL_CTX_set_max_proto_version(ctx, TLS1_3_VERSION);
  load(
      "CA certificate", tls.ca_file,
      [](SSL_CTX* x, const char* f) { return SSL_CTX_load_verify_locations(x, f, nullptr) == 1; },
      ctx);
  load(
      "certificate", tls.cert_file,
      [](SSL_CTX* x, const char* f) { return SSL_CTX_use_certificate_chain_file(x, f) == 1; }, ctx);
  load(
      "private key", tls.key_file,
      [](SSL_CTX* x, const char* f) {
        return SSL_CTX_use_PrivateKey_file(x, f, SSL_FILETYPE_PEM) == 1;
      },
      ctx);
  if (SSL_CTX_check_private_key(ctx) != 1)
    throw std::runtime_error("TLS: the private key " + tls.key_file.string() +
                             " does not belong to the certificate " + tls.cert_file.string());
}

}  // namespace

bool is_loopback_host(const std::string& host) {
  if (host == "localhost") return true;
  asio::error_code ec;
  const auto a = asio::ip::make_address(host, ec);
  return !ec && a.is_loopback();
}

std::optional<std::string> check_tls_settings(const TlsSettings& tls, const std::string& host) {
  if (tls.insecure_plaintext) {
    if (!is_loopback_host(host))
      return "plaintext is allowed on loopback addresses only, not on " + host;
    return std::nullopt;
  }
  if (tls.ca_file.empty()) return std::string("no CA certificate file");
  if (tls.cert_file.empty()) return std::string("no certificate file");
  if (tls.key_file.empty()) return std::string("no private key file");
  return std::nullopt;
}

std::string openssl_errors() {
  std::string out;
  while (const unsigned long e = ERR_get_error()) {
    char buf[256];
    ERR_error_string_n(e, buf, sizeof buf);
    if (!out.empty()) out += "; ";
    out += buf;
  }
  return out.empty() ? std::string("unknown OpenSSL error") : out;
}

asio::ssl::context make_server_context(const TlsSettings& tls) {
  asio::ssl::context c(asio::ssl::context::tls_server);
  configure(c, tls);
  c.set_verify_mode(asio::ssl::verify_peer | asio::ssl::verify_fail_if_no_peer_cert);
  // Only certificates made for clients (extended key usage clientAuth).
  SSL_CTX_set_purpose(c.native_handle(), X509_PURPOSE_SSL_CLIENT);
  return c;
}

asio::ssl::context make_client_context(const TlsSettings& tls) {
  asio::ssl::context c(asio::ssl::context::tls_client);
  configure(c, tls);
  c.set_verify_mode(asio::ssl::verify_peer);
  // Only certificates made for servers (serverAuth): a wand's certificate
  // cannot stand in for the receiver.
  SSL_CTX_set_purpose(c.native_handle(), X509_PURPOSE_SSL_SERVER);
  return c;
}

void expect_server_name(SSL* ssl, const std::string& host) {
  X509_VERIFY_PARAM* param = SSL_get0_param(ssl);
  asio::error_code ec;
  asio::ip::make_address(host, ec);
  if (!ec) {
    X509_VERIFY_PARAM_set1_ip_asc(param, host.c_str());
  } else {
    X509_VERIFY_PARAM_set_hostflags(param, X509_CHECK_FLAG_NO_PARTIAL_WILDCARDS);
    X509_VERIFY_PARAM_set1_host(param, host.c_str(), 0);
    SSL_set_tlsext_host_name(ssl, host.c_str());
  }
}

std::string peer_common_name(SSL* ssl) {
  X509* cert = SSL_get0_peer_certificate(ssl);
  if (!cert) return {};
  X509_NAME* subject = X509_get_subject_name(cert);
  const int i = X509_NAME_get_index_by_NID(subject, NID_commonName, -1);
  if (i < 0) return {};
  ASN1_STRING* data = X509_NAME_ENTRY_get_data(X509_NAME_get_entry(subject, i));
  unsigned char* utf8 = nullptr;
  const int n = ASN1_STRING_to_UTF8(&utf8, data);
  if (n < 0) return {};
  std::string cn(reinterpret_cast<char*>(utf8), static_cast<std::size_t>(n));
  OPENSSL_free(utf8);
  return cn;
}

}  // namespace wandrec::net
