// SPDX-License-Identifier: MIT
#include "daemon/net/pki.hpp"

#include <fcntl.h>
#include <openssl/bn.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/x509v3.h>
#include <unistd.h>

#include <asio/ip/address.hpp>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <system_error>

#include "daemon/net/protocol.hpp"
#include "daemon/net/tls_context.hpp"

namespace wandrec::net::pki {
namespace fs = std::filesystem;
namespace {

struct Free {
  void operator()(EVP_PKEY* p) const { EVP_PKEY_free(p); }
  void operator()(X509* p) const { X509_free(p); }
  void operator()(BIGNUM* p) const { BN_free(p); }
  void operator()(X509_EXTENSION* p) const { X509_EXTENSION_free(p); }
  void operator()(FILE* f) const { std::fclose(f); }
};
using Key = std::unique_ptr<EVP_PKEY, Free>;
using Cert = std::unique_ptr<X509, Free>;

[[noreturn]] void fail(const std::string& what) {
  throw std::runtime_error("pki: " + what + ": " + openssl_errors());
}

Key make_key() {
  Key k(EVP_EC_gen("P-256"));
  if (!k) fail("cannot make an EC P-256 key");
  return k;
}

void add_ext(X509* cert, X509V3_CTX& ctx, int nid, const std::string& value) {
  std::unique_ptr<X509_EXTENSION, Free> ext(X509V3_EXT_conf_nid(nullptr, &ctx, nid, value.c_str()));
  if (!ext || X509_add_ext(cert, ext.get(), -1) != 1)
    fail(std::string("cannot add the extension ") + OBJ_nid2sn(nid) + " = " + value);
}

struct Spec {
  std::string cn;
  int days = 3650;
  bool ca = false;
  std::string eku;  // "serverAuth" / "clientAuth" for a leaf
  std::string san;  // subjectAltName value, "" = none
};

// A certificate for `key` as `spec` says, signed by issuer/issuer_key (self
// when issuer is null).
Cert make_cert(const Spec& spec, EVP_PKEY* key, X509* issuer, EVP_PKEY* issuer_key) {
  Cert c(X509_new());
  if (!c || X509_set_version(c.get(), 2) != 1) fail("cannot make a certificate");
  std::unique_ptr<BIGNUM, Free> serial(BN_new());
  if (!serial || BN_rand(serial.get(), 127, BN_RAND_TOP_ANY, BN_RAND_BOTTOM_ANY) != 1 ||
      !BN_to_ASN1_INTEGER(serial.get(), X509_get_serialNumber(c.get())))
    fail("cannot draw a serial number");
  X509_gmtime_adj(X509_getm_notBefore(c.get()), -3600);
  X509_time_adj_ex(X509_getm_notAfter(c.get()), spec.days, 0, nullptr);
  X509_NAME* name = X509_get_subject_name(c.get());
  if (X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_UTF8,
                                 reinterpret_cast<const unsigned char*>(spec.cn.c_str()), -1, -1,
                                 0) != 1)
    fail("cannot set the name " + spec.cn);
  X509_set_issuer_name(c.get(), issuer ? X509_get_subject_name(issuer) : name);
  if (X509_set_pubkey(c.get(), key) != 1) fail("cannot set the public key");
  X509V3_CTX ctx;
  X509V3_set_ctx(&ctx, issuer ? issuer : c.get(), c.get(), nullptr, nullptr, 0);
  if (spec.ca) {
    add_ext(c.get(), ctx, NID_basic_constraints, "critical,CA:TRUE,pathlen:0");
    add_ext(c.get(), ctx, NID_key_usage, "critical,keyCertSign,cRLSign");
  } else {
    add_ext(c.get(), ctx, NID_basic_constraints, "critical,CA:FALSE");
    add_ext(c.get(), ctx, NID_key_usage, "critical,digitalSignature");
    add_ext(c.get(), ctx, NID_ext_key_usage, spec.eku);
  }
  add_ext(c.get(), ctx, NID_subject_key_identifier, "hash");
  if (issuer) add_ext(c.get(), ctx, NID_authority_key_identifier, "keyid:always");
  if (!spec.san.empty()) add_ext(c.get(), ctx, NID_subject_alt_name, spec.san);
  if (X509_sign(c.get(), issuer_key ? issuer_key : key, EVP_sha256()) <= 0)
    fail("cannot sign the certificate for " + spec.cn);
  return c;
}

// Creates `path` (never replacing a file, never following a symlink) with
// `mode` (less the umask) and writes it with `write`.
template <class Write>
void write_new(const fs::path& path, mode_t mode, Write write) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, mode);
  if (fd < 0)
    throw std::runtime_error("pki: cannot create " + path.string() + ": " +
                             std::system_category().message(errno));
  std::unique_ptr<FILE, Free> f(::fdopen(fd, "w"));
  if (!f) {
    ::close(fd);
    throw std::runtime_error("pki: cannot open " + path.string());
  }
  if (!write(f.get()) || std::fflush(f.get()) != 0 || ::fsync(fd) != 0)
    fail("cannot write " + path.string());
}

void write_key(const fs::path& path, EVP_PKEY* key) {
  write_new(path, 0600, [key](FILE* f) {
    return PEM_write_PrivateKey(f, key, nullptr, nullptr, 0, nullptr, nullptr) == 1;
  });
}

void write_cert(const fs::path& path, X509* cert) {
  write_new(path, 0644, [cert](FILE* f) { return PEM_write_X509(f, cert) == 1; });
}

std::unique_ptr<FILE, Free> open_read(const fs::path& path) {
  std::unique_ptr<FILE, Free> f(std::fopen(path.c_str(), "re"));
  if (!f)
    throw std::runtime_error("pki: cannot open " + path.string() + ": " +
                             std::system_category().message(errno) +
                             " (make the CA with `wandrec pki init`)");
  return f;
}

void refuse_existing(const fs::path& path) {
  std::error_code ec;
  if (fs::exists(fs::symlink_status(path, ec)))
    throw std::runtime_error("pki: " + path.string() + " exists; nothing was overwritten");
}

void make_dir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("pki: cannot create " + dir.string() + ": " + ec.message());
}

std::string san_of(const std::vector<std::string>& hosts) {
  std::string san;
  for (const auto& h : hosts) {
    if (h.empty() || h.find(',') != std::string::npos)
      throw std::invalid_argument("pki: '" + h + "' is not a host name or IP address");
    asio::error_code ec;
    asio::ip::make_address(h, ec);
    san += (san.empty() ? "" : ",") + std::string(ec ? "DNS:" : "IP:") + h;
  }
  return san;
}

}  // namespace

void init(const fs::path& dir, const InitOptions& o) {
  if (o.receiver_hosts.empty())
    throw std::invalid_argument("pki: the receiver needs at least one host name or address");
  const std::string san = san_of(o.receiver_hosts);
  for (const char* f : {"ca.key", "ca.crt", "receiver.key", "receiver.crt"})
    refuse_existing(dir / f);
  make_dir(dir);
  Key ca_key = make_key();
  Cert ca = make_cert({o.ca_name, o.days, true, "", ""}, ca_key.get(), nullptr, nullptr);
  Key rx_key = make_key();
  Cert rx = make_cert({o.receiver_hosts.front(), o.days, false, "serverAuth", san}, rx_key.get(),
                      ca.get(), ca_key.get());
  write_key(dir / "ca.key", ca_key.get());
  write_cert(dir / "ca.crt", ca.get());
  write_key(dir / "receiver.key", rx_key.get());
  write_cert(dir / "receiver.crt", rx.get());
}

fs::path enroll(const fs::path& dir, const std::string& name, int days) {
  if (auto why = check_name(name, kMaxSessionIdLength))
    throw std::invalid_argument("pki: wand name " + *why);
  Key ca_key(PEM_read_PrivateKey(open_read(dir / "ca.key").get(), nullptr, nullptr, nullptr));
  if (!ca_key) fail("cannot read the CA key " + (dir / "ca.key").string());
  Cert ca(PEM_read_X509(open_read(dir / "ca.crt").get(), nullptr, nullptr, nullptr));
  if (!ca) fail("cannot read the CA certificate " + (dir / "ca.crt").string());
  const fs::path out = dir / "wands" / name;
  refuse_existing(out);
  make_dir(out);
  Key key = make_key();
  Cert cert = make_cert({name, days, false, "clientAuth", ""}, key.get(), ca.get(), ca_key.get());
  write_key(out / "wand.key", key.get());
  write_cert(out / "wand.crt", cert.get());
  write_cert(out / "ca.crt", ca.get());
  return out;
}

}  // namespace wandrec::net::pki
