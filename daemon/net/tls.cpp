// SPDX-License-Identifier: MIT
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/x509v3.h>

#include <asio/ip/address.hpp>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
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

namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;
using X509Ptr = std::unique_ptr<X509, decltype(&X509_free)>;
using KeyPtr = std::unique_ptr<EVP_PKEY, decltype(&EVP_PKEY_free)>;

[[noreturn]] void tls_file_error(const std::string& key, const std::filesystem::path& file,
                                 const std::string& why) {
  throw std::runtime_error(key + ": " + file.string() + ": " + why);
}

File open_pem(const std::string& key, const std::filesystem::path& file) {
  if (file.empty()) throw std::runtime_error(key + ": no file configured");
  File f(std::fopen(file.c_str(), "rb"));
  if (!f) tls_file_error(key, file, std::string("cannot read: ") + std::strerror(errno));
  return f;
}

X509Ptr read_certificate(const std::string& key, const std::filesystem::path& file) {
  const File f = open_pem(key, file);
  ERR_clear_error();
  X509Ptr cert(PEM_read_X509(f.get(), nullptr, nullptr, nullptr), X509_free);
  if (!cert) tls_file_error(key, file, "not a PEM certificate (" + openssl_errors() + ")");
  return cert;
}

std::string asn1_time(const ASN1_TIME* t) {
  BIO* bio = BIO_new(BIO_s_mem());
  ASN1_TIME_print(bio, t);
  char* data = nullptr;
  const long n = BIO_get_mem_data(bio, &data);
  std::string out(data, static_cast<std::size_t>(n > 0 ? n : 0));
  BIO_free(bio);
  return out;
}

// Not yet valid or expired, said with the date.
void check_validity(const std::string& key, const std::filesystem::path& file, X509* cert) {
  if (X509_cmp_current_time(X509_get0_notBefore(cert)) >= 0)
    tls_file_error(key, file, "not valid before " + asn1_time(X509_get0_notBefore(cert)));
  if (X509_cmp_current_time(X509_get0_notAfter(cert)) <= 0)
    tls_file_error(key, file, "expired on " + asn1_time(X509_get0_notAfter(cert)));
}

}  // namespace

void check_client_tls_files(const TlsSettings& tls, const std::string& prefix) {
  const std::string ca_key = prefix + "ca_file", cert_key = prefix + "cert_file",
                    key_key = prefix + "key_file";
  const X509Ptr ca = read_certificate(ca_key, tls.ca_file);
  const X509Ptr cert = read_certificate(cert_key, tls.cert_file);
  KeyPtr key(nullptr, EVP_PKEY_free);
  {
    const File f = open_pem(key_key, tls.key_file);
    ERR_clear_error();
    key.reset(PEM_read_PrivateKey(f.get(), nullptr, nullptr, nullptr));
    if (!key)
      tls_file_error(key_key, tls.key_file, "not a PEM private key (" + openssl_errors() + ")");
  }
  if (X509_check_private_key(cert.get(), key.get()) != 1) {
    ERR_clear_error();
    tls_file_error(
        key_key, tls.key_file,
        "does not belong to the certificate " + tls.cert_file.string() + " (" + cert_key + ")");
  }
  check_validity(ca_key, tls.ca_file, ca.get());
  check_validity(cert_key, tls.cert_file, cert.get());
  std::unique_ptr<X509_STORE, decltype(&X509_STORE_free)> store(X509_STORE_new(), X509_STORE_free);
  X509_STORE_add_cert(store.get(), ca.get());
  std::unique_ptr<X509_STORE_CTX, decltype(&X509_STORE_CTX_free)> ctx(X509_STORE_CTX_new(),
                                                                      X509_STORE_CTX_free);
  X509_STORE_CTX_init(ctx.get(), store.get(), cert.get(), nullptr);
  X509_STORE_CTX_set_purpose(ctx.get(), X509_PURPOSE_SSL_CLIENT);
  if (X509_verify_cert(ctx.get()) != 1) {
    const int err = X509_STORE_CTX_get_error(ctx.get());
    ERR_clear_error();
    const std::string why = X509_verify_cert_error_string(err);
    if (err == X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT_LOCALLY ||
        err == X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT || err == X509_V_ERR_CERT_SIGNATURE_FAILURE ||
        err == X509_V_ERR_DEPTH_ZERO_SELF_SIGNED_CERT)
      tls_file_error(cert_key, tls.cert_file,
                     "not signed by the CA " + tls.ca_file.string() + " (" + ca_key + "): " + why);
    tls_file_error(cert_key, tls.cert_file,
                   "rejected against the CA " + tls.ca_file.string() + " (" + ca_key + "): " + why);
  }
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
