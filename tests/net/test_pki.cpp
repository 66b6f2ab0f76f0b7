// SPDX-License-Identifier: MIT
// The PKI of the upload link: files and modes, names checked, nothing
// overwritten, certificates that chain to the CA with the right purposes.
#include <gtest/gtest.h>
#include <openssl/pem.h>
#include <openssl/x509v3.h>

#include <cstdio>

#include "daemon/net/pki.hpp"
#include "daemon/net/tls.hpp"
#include "net_test_util.hpp"

namespace wandrec::net {
namespace {
namespace fs = std::filesystem;
using test::TempDir;

X509* load_cert(const fs::path& p) {
  FILE* f = std::fopen(p.c_str(), "r");
  if (!f) return nullptr;
  X509* c = PEM_read_X509(f, nullptr, nullptr, nullptr);
  std::fclose(f);
  return c;
}

// Whether `leaf` verifies against `ca` for `purpose`.
bool verifies(const fs::path& ca, const fs::path& leaf, int purpose) {
  X509* ca_cert = load_cert(ca);
  X509* cert = load_cert(leaf);
  X509_STORE* store = X509_STORE_new();
  X509_STORE_add_cert(store, ca_cert);
  X509_STORE_CTX* ctx = X509_STORE_CTX_new();
  X509_STORE_CTX_init(ctx, store, cert, nullptr);
  X509_STORE_CTX_set_purpose(ctx, purpose);
  const bool ok = X509_verify_cert(ctx) == 1;
  X509_STORE_CTX_free(ctx);
  X509_STORE_free(store);
  X509_free(cert);
  X509_free(ca_cert);
  return ok;
}

TEST(Pki, InitAndEnrollWriteTheFilesWithPrivateKeys) {
  TempDir tmp("pki");
  const fs::path dir = tmp.path / "pki";
  pki::init(dir);
  const fs::path wand = pki::enroll(dir, "wand-7");
  EXPECT_EQ(wand, dir / "wands" / "wand-7");
  using P = fs::perms;
  for (const fs::path& key : {dir / "ca.key", dir / "receiver.key", wand / "wand.key"})
    EXPECT_EQ(fs::status(key).permissions() & (P::group_all | P::others_all), P::none) << key;
  EXPECT_EQ(test::read_file(wand / "ca.crt"), test::read_file(dir / "ca.crt"));
  EXPECT_TRUE(verifies(dir / "ca.crt", dir / "receiver.crt", X509_PURPOSE_SSL_SERVER));
  EXPECT_FALSE(verifies(dir / "ca.crt", dir / "receiver.crt", X509_PURPOSE_SSL_CLIENT));
  EXPECT_TRUE(verifies(dir / "ca.crt", wand / "wand.crt", X509_PURPOSE_SSL_CLIENT));
  EXPECT_FALSE(verifies(dir / "ca.crt", wand / "wand.crt", X509_PURPOSE_SSL_SERVER));
  EXPECT_FALSE(
      verifies(test::foreign_pki().dir / "ca.crt", wand / "wand.crt", X509_PURPOSE_SSL_CLIENT));
}

TEST(Pki, NothingIsOverwrittenAndBadNamesAreRefused) {
  TempDir tmp("pki");
  pki::init(tmp.path);
  const std::string ca = test::read_file(tmp.path / "ca.crt");
  EXPECT_THROW(pki::init(tmp.path), std::runtime_error);
  EXPECT_EQ(test::read_file(tmp.path / "ca.crt"), ca);
  pki::enroll(tmp.path, "w1");
  const std::string key = test::read_file(tmp.path / "wands/w1/wand.key");
  EXPECT_THROW(pki::enroll(tmp.path, "w1"), std::runtime_error);
  EXPECT_EQ(test::read_file(tmp.path / "wands/w1/wand.key"), key);
  EXPECT_THROW(pki::enroll(tmp.path, "../w2"), std::invalid_argument);
  EXPECT_THROW(pki::enroll(tmp.path, ""), std::invalid_argument);
  EXPECT_FALSE(fs::exists(tmp.path / "w2"));
  TempDir empty("pki");
  EXPECT_THROW(pki::enroll(empty.path, "w1"), std::runtime_error);  // no CA there
}

// The message check_client_tls_files throws for `tls`, or "" when it passes.
std::string tls_files_problem(const TlsSettings& tls) {
  try {
    check_client_tls_files(tls, "server.");
    return "";
  } catch (const std::runtime_error& e) {
    return e.what();
  }
}

TEST(Pki, ClientTlsFilesAreCheckedWithTheKeyAtFault) {
  TempDir tmp("pki");
  pki::init(tmp.path / "a");
  pki::init(tmp.path / "b");
  const fs::path w1 = pki::enroll(tmp.path / "a", "w1");
  const fs::path w2 = pki::enroll(tmp.path / "a", "w2");
  const fs::path other = pki::enroll(tmp.path / "b", "w1");
  const fs::path old = pki::enroll(tmp.path / "a", "old", -1);  // expired yesterday
  const TlsSettings good{w1 / "ca.crt", w1 / "wand.crt", w1 / "wand.key", false};
  EXPECT_EQ(tls_files_problem(good), "");
  test::write_file(tmp.path / "junk.pem", "not PEM\n");

  auto with = [&](auto change) {
    TlsSettings t = good;
    change(t);
    return tls_files_problem(t);
  };
  auto starts = [](const std::string& text, const std::string& prefix) {
    return text.rfind(prefix, 0) == 0;
  };
  std::string e = with([&](TlsSettings& t) { t.ca_file = tmp.path / "none.crt"; });
  EXPECT_TRUE(starts(e, "server.ca_file: " + (tmp.path / "none.crt").string() + ": cannot read"))
      << e;
  e = with([&](TlsSettings& t) { t.cert_file = tmp.path / "junk.pem"; });
  EXPECT_TRUE(starts(e, "server.cert_file: ") && e.find("not a PEM certificate") != e.npos) << e;
  e = with([&](TlsSettings& t) { t.key_file = tmp.path / "junk.pem"; });
  EXPECT_TRUE(starts(e, "server.key_file: ") && e.find("not a PEM private key") != e.npos) << e;
  e = with([&](TlsSettings& t) { t.key_file = w2 / "wand.key"; });
  EXPECT_TRUE(starts(e, "server.key_file: ") &&
              e.find("does not belong to the certificate") != e.npos)
      << e;
  e = with([&](TlsSettings& t) {  // a wand of another CA, with its own key
    t.cert_file = other / "wand.crt";
    t.key_file = other / "wand.key";
  });
  EXPECT_TRUE(starts(e, "server.cert_file: ") && e.find("not signed by the CA") != e.npos) << e;
  e = with([&](TlsSettings& t) {
    t.cert_file = old / "wand.crt";
    t.key_file = old / "wand.key";
  });
  EXPECT_TRUE(starts(e, "server.cert_file: ") && e.find("expired on") != e.npos) << e;
  e = with([&](TlsSettings& t) {  // the receiver's certificate is for servers only
    t.cert_file = tmp.path / "a/receiver.crt";
    t.key_file = tmp.path / "a/receiver.key";
  });
  EXPECT_TRUE(starts(e, "server.cert_file: ") && e.find("rejected against the CA") != e.npos) << e;
}

}  // namespace
}  // namespace wandrec::net
