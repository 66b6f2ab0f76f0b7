// SPDX-License-Identifier: MIT
// WandLinkParser: valid lines of each type, every way a line can be bad, and
// arbitrary chunking of the stream.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "common/toml_reader.hpp"
#include "drivers/serial/wand_link.hpp"
#include "drivers/serial/wand_link_source.hpp"
#include "tests/support/config_errors.hpp"

using namespace wandrec::drivers;

namespace {
std::vector<WandLinkMessage> parse(WandLinkParser& p, const std::string& s, std::int64_t t = 7) {
  std::vector<WandLinkMessage> out;
  p.feed(s, t, out);
  return out;
}
}  // namespace

TEST(WandLink, ChecksumIsXorOfBody) {
  // Closed form: 'A' ^ 'B' = 0x41 ^ 0x42 = 0x03.
  EXPECT_EQ(wand_link_checksum("AB"), 0x03);
  EXPECT_EQ(wand_link_checksum(""), 0x00);
  // The classic NMEA example sentence and its published checksum 47.
  EXPECT_EQ(wand_link_checksum("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"),
            0x47);
  EXPECT_EQ(wand_link_line("AB"), "$AB*03\r\n");
}

TEST(WandLink, DocumentedExamplesParse) {
  // The examples of docs/serial.md, checksums computed outside this code.
  WandLinkParser p;
  auto m = parse(
      p, "$BTN,record,press*32\r\n$BTN,record,release*3C\r\n$HB,41*23\r\n$IMU,1,0,0,0*50\r\n");
  EXPECT_EQ(m.size(), 4u);
  EXPECT_EQ(p.counters().lines_ok, 4u);
  EXPECT_EQ(p.counters().bad_checksum, 0u);
}

TEST(WandLink, DecodesButtonImuHeartbeat) {
  WandLinkParser p;
  auto m = parse(p,
                 wand_link_line("BTN,record,press") + wand_link_line("BTN,mark,release") +
                     wand_link_line("IMU,0.5,0.5,-0.5,0.5") + wand_link_line("HB,41"),
                 123);
  ASSERT_EQ(m.size(), 4u);
  const auto& b = std::get<ButtonEvent>(m[0]);
  EXPECT_EQ(b.button, "record");
  EXPECT_EQ(b.action, ButtonAction::Press);
  EXPECT_EQ(b.timestamp_ns, 123);
  EXPECT_EQ(std::get<ButtonEvent>(m[1]).action, ButtonAction::Release);
  const auto& q = std::get<ImuOrientation>(m[2]);
  EXPECT_DOUBLE_EQ(q.qw, 0.5);
  EXPECT_DOUBLE_EQ(q.qz, 0.5);
  EXPECT_DOUBLE_EQ(q.qy, -0.5);
  EXPECT_EQ(std::get<Heartbeat>(m[3]).seq, 41u);
  EXPECT_EQ(p.counters().lines_ok, 4u);
  EXPECT_EQ(p.counters().garbage_bytes, 0u);
}

TEST(WandLink, ImuIsNormalisedAndRangeChecked) {
  WandLinkParser p;
  auto m = parse(p, wand_link_line("IMU,1.05,0,0,0") + wand_link_line("IMU,2,0,0,0") +
                        wand_link_line("IMU,nan,0,0,0") + wand_link_line("IMU,1,0,0"));
  ASSERT_EQ(m.size(), 1u);
  EXPECT_DOUBLE_EQ(std::get<ImuOrientation>(m[0]).qw, 1.0);
  EXPECT_EQ(p.counters().malformed, 3u);
}

TEST(WandLink, LowerCaseChecksumAccepted) {
  WandLinkParser p;
  std::string body = "BTN,cancel,press";
  char hex[3];
  std::snprintf(hex, sizeof hex, "%02x", wand_link_checksum(body));
  auto m = parse(p, "$" + body + "*" + hex + "\n");
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(std::get<ButtonEvent>(m[0]).button, "cancel");
}

TEST(WandLink, WrongOrMissingChecksumCounted) {
  WandLinkParser p;
  std::string good = wand_link_line("BTN,record,press");
  std::string wrong = good;
  wrong[wrong.size() - 3] = wrong[wrong.size() - 3] == '0' ? '1' : '0';  // flip a digit
  auto m = parse(p, wrong + "$BTN,record,press\r\n" + "$BTN,record,press*G1\r\n" +
                        "$BTN,record,press*4\r\n" + good);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(p.counters().bad_checksum, 4u);
  EXPECT_EQ(p.counters().lines_ok, 1u);
  EXPECT_NE(p.last_error().find("checksum"), std::string::npos);
}

TEST(WandLink, GarbagePartialAndOverlongLinesCounted) {
  WandLinkParser p;
  const std::string noise = "xyz\x01\xff";  // 5 bytes of garbage between lines
  const std::string partial = "$BTN,rec";   // cut by the next '$'
  const std::string overlong = "$" + std::string(200, 'A') + "\n";
  auto m = parse(p, noise + partial + wand_link_line("HB,1") + overlong + wand_link_line("HB,2"));
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(p.counters().garbage_bytes, 5u);
  EXPECT_EQ(p.counters().partial_lines, 1u);
  EXPECT_EQ(p.counters().overlong_lines, 1u);
  EXPECT_EQ(p.counters().heartbeat_gaps, 0u);
  EXPECT_EQ(p.counters().bytes, noise.size() + partial.size() + wand_link_line("HB,1").size() +
                                    overlong.size() + wand_link_line("HB,2").size());
}

TEST(WandLink, MalformedAndUnknownCounted) {
  WandLinkParser p;
  auto m = parse(p, wand_link_line("BTN,record,hold") + wand_link_line("BTN,,press") +
                        wand_link_line("BTN,Record,press") + wand_link_line("HB,-1") +
                        wand_link_line("HB,99999999999") + wand_link_line("HB,") +
                        wand_link_line("XYZ,1") + wand_link_line("BTN,re\x01,press"));
  EXPECT_TRUE(m.empty());
  EXPECT_EQ(p.counters().malformed, 7u);
  EXPECT_EQ(p.counters().unknown_type, 1u);
}

TEST(WandLink, AnyChunkingGivesTheSameMessages) {
  std::string stream;
  for (int i = 0; i < 20; ++i) {
    stream += wand_link_line("HB," + std::to_string(i));
    stream += "junk";
    stream += wand_link_line(i % 2 ? "BTN,mark,press" : "BTN,mark,release");
  }
  for (std::size_t chunk : {1u, 2u, 3u, 7u, 64u}) {
    WandLinkParser p;
    std::vector<WandLinkMessage> out;
    for (std::size_t i = 0; i < stream.size(); i += chunk) {
      p.feed(std::string_view(stream).substr(i, chunk), static_cast<std::int64_t>(i), out);
    }
    EXPECT_EQ(out.size(), 40u) << "chunk " << chunk;
    EXPECT_EQ(p.counters().garbage_bytes, 80u) << "chunk " << chunk;
    EXPECT_EQ(p.counters().heartbeat_gaps, 0u);
  }
}

TEST(WandLink, HeartbeatGapsAndRestart) {
  WandLinkParser p;
  parse(p, wand_link_line("HB,10") + wand_link_line("HB,11") + wand_link_line("HB,14"));
  EXPECT_EQ(p.counters().heartbeat_gaps, 2u);  // 12 and 13 missing
  parse(p, wand_link_line("HB,0"));            // wand rebooted: not a gap
  EXPECT_EQ(p.counters().heartbeat_gaps, 2u);
  parse(p, wand_link_line("HB,4294967295") + wand_link_line("HB,1"));  // wraps: 0 missing
  EXPECT_EQ(p.counters().heartbeat_gaps, 3u);
}

TEST(WandLink, ResetCountsUnfinishedLine) {
  WandLinkParser p;
  parse(p, "$HB,1*");
  p.reset();
  EXPECT_EQ(p.counters().partial_lines, 1u);
  auto m = parse(p, "2A\r\n" + wand_link_line("HB,5"));  // the rest of the cut line is garbage
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(p.counters().garbage_bytes, 2u);
}

TEST(SerialOptions, FromTomlReadsKeysAndRejectsBadOnes) {
  auto t = wandrec::parse_toml_text("[serial]\nport = \"/dev/ttyUSB1\"\nbaud = 57600\n", "t.toml");
  wandrec::TomlReader root(t, "t.toml");
  auto r = root.table("serial");
  ASSERT_TRUE(r);
  SerialOptions o = serial_options_from_toml(*r);
  EXPECT_EQ(o.port, "/dev/ttyUSB1");
  EXPECT_EQ(o.baud, 57600);
  EXPECT_EQ(o.silence_ms, 1500);

  auto bad = wandrec::parse_toml_text("[serial]\nbaud = 0\n", "b.toml");
  wandrec::TomlReader broot(bad, "b.toml");
  auto br = broot.table("serial");
  const std::string e = wandrec::test::config_error_of([&] { serial_options_from_toml(*br); });
  EXPECT_NE(e.find("b.toml:2:8: serial.baud"), std::string::npos) << e;
  auto typo = wandrec::parse_toml_text("[serial]\nbuad = 9600\n", "c.toml");
  wandrec::TomlReader troot(typo, "c.toml");
  auto tr = troot.table("serial");
  EXPECT_THROW(serial_options_from_toml(*tr), wandrec::InputError);
}

TEST(SerialOptions, ValidateNamesTheField) {
  SerialOptions o;
  o.reopen_max_ms = 1;
  try {
    o.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("reopen_max_ms"), std::string::npos);
  }
}
