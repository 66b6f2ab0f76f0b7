// The executables start, answer --version/--help and reject bad arguments.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <string>

#include "wandrec/version.hpp"

namespace {
struct Run {
  int status;
  std::string out;
};
Run run(const std::string& cmd) {
  Run r{0, {}};
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  std::array<char, 4096> buf{};
  while (size_t n = fread(buf.data(), 1, buf.size(), p)) r.out.append(buf.data(), n);
  r.status = WEXITSTATUS(pclose(p));
  return r;
}
const std::string bin = WANDREC_BINARY_DIR;
}  // namespace

TEST(Cli, VersionNamesTheProjectVersion) {
  auto r = run(bin + "/tools/wandrec --version");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find(wandrec::kVersion), std::string::npos) << r.out;
  auto d = run(bin + "/daemon/wandrecd --version");
  EXPECT_EQ(d.status, 0);
  EXPECT_NE(d.out.find(wandrec::kVersion), std::string::npos) << d.out;
}

TEST(Cli, HelpListsOptions) {
  auto d = run(bin + "/daemon/wandrecd --help");
  EXPECT_EQ(d.status, 0);
  EXPECT_NE(d.out.find("--config"), std::string::npos) << d.out;
}

TEST(Cli, UnknownOptionFails) {
  EXPECT_NE(run(bin + "/tools/wandrec --no-such-flag").status, 0);
  EXPECT_NE(run(bin + "/daemon/wandrecd --no-such-flag").status, 0);
}
