// SPDX-License-Identifier: MIT
// The PKI of the upload link: files and modes, names checked, nothing
// overwritten, certificates that chain to the CA with the right purposes.
#include <gtest/gtest.h>
#include <openssl/pem.h>
#include <openssl/x509v3.h>

#include <cstdio>

#include "daemon/net/pki.hpp"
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

}  // namespace
}  // namespace wandrec::net
