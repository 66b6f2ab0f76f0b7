// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include "common/toml_reader.hpp"
#include "tests/support/config_errors.hpp"

using wandrec::parse_toml_text;
using wandrec::TomlReader;

using wandrec::test::config_error_of;

TEST(TomlReader, ReadsTypedValuesWithDefaults) {
  auto t = parse_toml_text("rd = 50\nrk = 90.5\nname = 'x'\n[cam]\nfx = 600\n", "t.toml");
  TomlReader r(t, "t.toml");
  EXPECT_EQ(r.get("rd", 1.0), 50.0);
  EXPECT_EQ(r.get("rk", 1.0), 90.5);
  EXPECT_EQ(r.get("name", "y"), "x");
  EXPECT_EQ(r.get("absent", 7), 7);
  auto cam = r.table("cam");
  ASSERT_TRUE(cam);
  EXPECT_EQ(cam->get("fx", 0.0), 600.0);
  EXPECT_NO_THROW(cam->finish());
  EXPECT_NO_THROW(r.finish());
}

TEST(TomlReader, UnknownKeyNamesFileLineAndFullKey) {
  auto t = parse_toml_text("a = 1\n[cam]\nfx = 600\nfz = 1\n", "w.toml");
  TomlReader r(t, "w.toml");
  r.get("a", 0);
  auto cam = r.table("cam");
  cam->get("fx", 0.0);
  EXPECT_EQ(config_error_of([&] { cam->finish(); }), "w.toml:4:1: cam.fz: unknown key");
}

TEST(TomlReader, WrongTypeNamesThePlace) {
  auto t = parse_toml_text("\nrd = 'fast'\n", "w.toml");
  TomlReader r(t, "w.toml");
  EXPECT_EQ(config_error_of([&] { r.get("rd", 1.0); }),
            "w.toml:2:6: rd: expected a number, got a string");
}

TEST(TomlReader, SyntaxErrorHasLineAndColumn) {
  auto msg = config_error_of([] { parse_toml_text("a = 1\nb = = 2\n", "s.toml"); });
  EXPECT_EQ(msg.rfind("s.toml:2:", 0), 0u) << msg;
}

TEST(TomlReader, NumberArrays) {
  auto t = parse_toml_text("k = [1, 2.5, 3]\nbad = [1, 'x']\n", "a.toml");
  TomlReader r(t, "a.toml");
  EXPECT_EQ(*r.numbers("k", 3), (std::vector<double>{1, 2.5, 3}));
  EXPECT_NE(config_error_of([&] { r.numbers("k", 2); }).find("expected 2 numbers, got 3"),
            std::string::npos);
  EXPECT_NE(config_error_of([&] { r.numbers("bad"); }).find("a.toml:2:11: bad: expected a number"),
            std::string::npos);
}
