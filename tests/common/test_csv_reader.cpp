// SPDX-License-Identifier: MIT
// CsvTable: the CSV rules every reader shares (line cap, echo cut, header
// lookup, numbers, line ends, empty input), each failure an InputError at
// the right file:line:column; InputError's own formatting.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "common/csv_reader.hpp"

using wandrec::CsvTable;
using wandrec::InputError;

namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

std::string parse_error(const std::string& text) {
  return error_of([&] { CsvTable::parse(text, "f.csv"); });
}

// The error of reading field `col` of every row as a number.
std::string number_error(const std::string& text, std::size_t col = 1) {
  return error_of([&] {
    const CsvTable t = CsvTable::parse(text, "f.csv");
    for (const auto& row : t.rows()) t.number(row, col);
  });
}

std::filesystem::path temp_file(const std::string& name, const std::string& content) {
  const auto p = std::filesystem::path(WANDREC_BINARY_DIR) / "test-tmp" /
                 ("csv-" + std::to_string(::getpid()) + "-" + name);
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary | std::ios::trunc) << content;
  return p;
}

}  // namespace

TEST(InputError, WhatNamesThePlaceAndKeepsTheParts) {
  const InputError e("a.csv", 3, 7, "bad");
  EXPECT_STREQ(e.what(), "a.csv:3:7: bad");
  EXPECT_EQ(e.file(), "a.csv");
  EXPECT_EQ(e.line(), 3u);
  EXPECT_EQ(e.column(), 7u);
  EXPECT_EQ(e.message(), "bad");
  EXPECT_STREQ(InputError("a.csv", 3, 0, "bad").what(), "a.csv:3: bad");
  EXPECT_STREQ(InputError("a.csv", "cannot open").what(), "a.csv: cannot open");
  EXPECT_STREQ(InputError("", 2, 1, "bad").what(), "2:1: bad");
  const std::runtime_error& base = e;  // caught as std::runtime_error by generic handlers
  EXPECT_STREQ(base.what(), "a.csv:3:7: bad");
}

TEST(CsvTable, HeaderLookupByNameAndTypedFields) {
  const CsvTable t = CsvTable::parse("# made by hand\n y , x\t,name\n1.5,-2e-3,a b\n+4,0,c\n", "f");
  ASSERT_EQ(t.rows().size(), 2u);
  EXPECT_EQ(t.header().line, 2u);
  const std::size_t x = t.require("x");
  EXPECT_EQ(x, 1u);
  EXPECT_EQ(t.find("y"), 0u);
  EXPECT_FALSE(t.find("z"));
  EXPECT_EQ(t.number(t.rows()[0], x), -2e-3);
  EXPECT_EQ(t.number(t.rows()[1], 0), 4.0);
  EXPECT_EQ(t.text(t.rows()[0], 2), "a b");
  EXPECT_EQ(t.rows()[1].line, 4u);
  EXPECT_EQ(t.rows()[0].fields[1].column, 5u);  // "1.5,-2e-3": the field starts at byte 5
}

TEST(CsvTable, MissingColumnIsAnErrorAtTheHeader) {
  const CsvTable t = CsvTable::parse("\nt,x,z\n0,1,2\n", "f.csv");
  EXPECT_EQ(error_of([&] { t.require("y"); }), "f.csv:2:1: header lacks required column 'y'");
  EXPECT_EQ(error_of([&] { t.require("y", "(need t,x,y,z)"); }),
            "f.csv:2:1: header lacks required column 'y' (need t,x,y,z)");
  EXPECT_EQ(error_of([&] { t.expect_header({"t", "x"}); }), "f.csv:2:1: expected the header 't,x'");
  EXPECT_EQ(error_of([&] { t.expect_header({"t", "x", "z"}); }), "no error");
  EXPECT_EQ(parse_error("t,x,t\n"), "f.csv:1:5: column 't' appears twice");
}

TEST(CsvTable, BadNumberNamesFileLineColumnAndColumnName) {
  try {
    const CsvTable t = CsvTable::parse("t,x\n0,1\n1,  2x\n", "f.csv");
    t.number(t.rows()[1], 1);
    FAIL() << "2x accepted";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "f.csv:3:5: column 'x': expected a finite number, got '2x'");
    EXPECT_EQ(e.file(), "f.csv");
    EXPECT_EQ(e.line(), 3u);
    EXPECT_EQ(e.column(), 5u);
  }
  for (const char* bad : {"nan", "inf", "-inf", "1e999", "+-1", "0x10", "1,5", "", "1 2", "+"}) {
    const std::string text = "t,x\n0," + std::string(bad) + "\n";
    const std::string err = number_error(text);
    if (std::string(bad) == "1,5") {
      EXPECT_EQ(err, "f.csv:2:5: expected 2 fields as in the header, got 3");
    } else {
      EXPECT_EQ(err,
                "f.csv:2:3: column 'x': expected a finite number, got '" + std::string(bad) + "'")
          << bad;
    }
  }
  EXPECT_EQ(number_error("t,x\n0,-0.5e+2\n0,+7\n0,1E3\n"), "no error");
}

TEST(CsvTable, FieldCountMustMatchTheHeader) {
  EXPECT_EQ(parse_error("t,x,y\n0,1,2\n1,1\n"),
            "f.csv:3:4: expected 3 fields as in the header, got 2");
  EXPECT_EQ(parse_error("t,x\n0,1,2,3\n"), "f.csv:2:5: expected 2 fields as in the header, got 4");
}

TEST(CsvTable, CarriageReturnLineEndsAreNotPartOfTheLastField) {
  const CsvTable t = CsvTable::parse("t,file\r\n0.5,a.png\r\n\r\n# c\r\n1,b.png\r\n", "f");
  ASSERT_EQ(t.rows().size(), 2u);
  EXPECT_EQ(t.name(1), "file");
  EXPECT_EQ(t.text(t.rows()[0], 1), "a.png");
  EXPECT_EQ(t.text(t.rows()[1], 1), "b.png");
  EXPECT_EQ(t.rows()[1].line, 5u);
  EXPECT_EQ(t.rows()[0].end_column, 10u);
  EXPECT_EQ(error_of([&] { t.expect_header({"t", "file"}); }), "no error");
  // a byte-order mark before the header is not part of the first name
  EXPECT_EQ(CsvTable::parse("\xEF\xBB\xBFt,x\n0,1\n", "f").find("t"), 0u);
}

TEST(CsvTable, EmptyInputIsAnError) {
  EXPECT_EQ(parse_error(""), "f.csv:1:1: empty file: expected a header line");
  EXPECT_EQ(parse_error("# only\n\n  \t\n"), "f.csv:3:1: empty file: expected a header line");
  const auto empty = temp_file("empty.csv", "");
  EXPECT_EQ(error_of([&] { CsvTable::read(empty); }),
            empty.string() + ":1:1: empty file: expected a header line");
  const CsvTable header_only = CsvTable::parse("t,x\n", "f.csv");
  EXPECT_TRUE(header_only.rows().empty());
  EXPECT_EQ(error_of([] { CsvTable::read("/nonexistent/x.csv"); }),
            "/nonexistent/x.csv: cannot open for reading");
}

TEST(CsvTable, LinesAreCappedAt64KiB) {
  const std::size_t cap = CsvTable::kMaxLineBytes;
  ASSERT_EQ(cap, 65536u);
  const std::string fits(cap, 'a');
  const std::string over(cap + 1, 'a');
  EXPECT_EQ(parse_error("x\n" + fits + "\n"), "no error");
  EXPECT_EQ(parse_error("x\n" + fits + "\r\n"), "no error");  // the line end does not count
  EXPECT_EQ(parse_error("x\n" + over + "\n"), "f.csv:2:65537: line longer than 65536 bytes");
  EXPECT_EQ(parse_error(over), "f.csv:1:65537: line longer than 65536 bytes");
  // A comment line is a line too.
  EXPECT_EQ(parse_error("x\n#" + fits + "\n1\n"), "f.csv:2:65537: line longer than 65536 bytes");

  // Read from a file: the line spans several read chunks.
  const auto ok = temp_file("fits.csv", "x\n" + fits + "\r\n" + fits);
  const CsvTable t = CsvTable::read(ok);
  ASSERT_EQ(t.rows().size(), 2u);
  EXPECT_EQ(t.text(t.rows()[1], 0).size(), cap);
  const auto big = temp_file("over.csv", "x\n1\n" + std::string(3 * cap, 'b') + "\n2\n");
  EXPECT_EQ(error_of([&] { CsvTable::read(big); }),
            big.string() + ":3:65537: line longer than 65536 bytes");
}

TEST(CsvTable, EchoedFieldsAreCutAt80Characters) {
  const std::string long_field(200, '7');
  const std::string err = number_error("t,x\n0," + long_field + "x\n");
  EXPECT_EQ(err, "f.csv:2:3: column 'x': expected a finite number, got '" + std::string(80, '7') +
                     "...'");
  EXPECT_EQ(wandrec::csv_echo(std::string(80, 'a')), std::string(80, 'a'));
  EXPECT_EQ(wandrec::csv_echo(std::string(81, 'a')), std::string(80, 'a') + "...");
  std::string e_acute;  // 100 two-byte characters: cut after 80 characters, 160 bytes
  for (int i = 0; i < 100; ++i) e_acute += "\xC3\xA9";
  EXPECT_EQ(wandrec::csv_echo(e_acute), e_acute.substr(0, 160) + "...");
  EXPECT_EQ(wandrec::csv_echo(""), "");
}

TEST(CsvTable, ErrorsAtAFieldNameTheColumn) {
  const CsvTable t = CsvTable::parse("t,button\n0,  Record\n", "e.csv");
  EXPECT_EQ(error_of([&] { t.fail(t.rows()[0], 1, "bad name"); }),
            "e.csv:2:5: column 'button': bad name");
}
