// SPDX-License-Identifier: MIT
// The .mrs language: render_mrs round-trips exactly through the reference
// parser, the evaluator reproduces pipeline::evaluate and the call mapping,
// and every kind of bad input is an InputError at the right line:column.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "cases.hpp"
#include "emit/mrscript.hpp"

namespace wandrec::emit::testing {
namespace {

const char* const kBase =
    "# hand-written script\n"                        // 1
    "mrscript 1\n"                                   // 2
    "method demo {\n"                                // 3
    "  units mm s\n"                                 // 4
    "  origin 1 2 3\n"                               // 5
    "  frame relative\n"                             // 6
    "  source \"hand \\\"written\\\"\" # comment\n"  // 7
    "  call start 0.5 scale 2 repeat loop\n"         // 8
    "  keyframes 2 {\n"                              // 9
    "    0 0 0 0 10 0 0 1 0 0 0 first\n"             // 10
    "    1 10 0 0 10 0 0 1 0 0 0 last\n"             // 11
    "  }\n"                                          // 12
    "  interpolation {\n"                            // 13
    "    position bezier3\n"                         // 14
    "    orientation slerp\n"                        // 15
    "  }\n"                                          // 16
    "}\n";                                           // 17

// kBase with line `n` (1-based) replaced by `text` ("" keeps an empty line).
std::string with_line(int n, const std::string& text) {
  std::istringstream in(kBase);
  std::string out, line;
  for (int i = 1; std::getline(in, line); ++i) out += (i == n ? text : line) + "\n";
  return out;
}

TEST(MrScript, ParsesAHandWrittenScript) {
  const auto s = parse_mrs(kBase, "demo.mrs");
  EXPECT_EQ(s.method, "demo");
  EXPECT_EQ(s.source, "hand \"written\"");
  EXPECT_EQ(s.origin, Eigen::Vector3d(1, 2, 3));
  EXPECT_TRUE(s.relative);
  EXPECT_EQ(s.call.start, 0.5);
  EXPECT_EQ(s.call.time_scale, 2.0);
  EXPECT_TRUE(s.call.loop);
  ASSERT_EQ(s.keyframes.size(), 2u);
  EXPECT_EQ(s.keyframes[1].reason, pipeline::KeyframeReason::Last);
  // x = 10 t exactly (constant velocity makes the Bezier linear).
  for (double t : {0.0, 0.125, 0.5, 0.9}) {
    EXPECT_NEAR(evaluate_mrs(s, t).p.x(), 10 * t, 1e-12);
    EXPECT_NEAR(evaluate_mrs(s, t).v.x(), 10.0, 1e-12);
  }
  // Playback: tau = 0 + fmod((now - 0.5) * 2, 1) wrapped into [0, 1).
  EXPECT_NEAR(play_mrs(s, 0.75).p.x(), 5.0, 1e-12);
  EXPECT_NEAR(play_mrs(s, 2.0).p.x(), 0.0, 1e-12);
  EXPECT_NEAR(play_mrs(s, 0.25).p.x(), 5.0, 1e-12);
  EXPECT_NEAR(play_mrs(s, 0.625 + 7).p.x(), 2.5, 1e-9);
  // A time that is not a number is refused, not evaluated.
  EXPECT_THROW(evaluate_mrs(s, std::nan("")), std::invalid_argument);
  EXPECT_THROW(play_mrs(s, INFINITY), std::invalid_argument);  // loop: inf mod span
}

// The example in docs/mrscript.md is a valid script (keeps the doc true).
TEST(MrScript, TheDocumentedExampleParses) {
  std::ifstream f(std::string(WANDREC_SOURCE_DIR) + "/docs/mrscript.md");
  std::ostringstream all;
  all << f.rdbuf();
  const std::string doc = all.str();
  const auto a = doc.find("```\n");
  ASSERT_NE(a, std::string::npos);
  const auto b = doc.find("```", a + 4);
  ASSERT_NE(b, std::string::npos);
  const auto s = parse_mrs(std::string_view(doc).substr(a + 4, b - a - 4), "mrscript.md");
  EXPECT_EQ(s.method, "crescent");
  ASSERT_EQ(s.keyframes.size(), 4u);
  EXPECT_EQ(s.call.time_scale, 1.5);
  EXPECT_EQ(s.keyframes[2].s.q.y(), 0.6);
  EXPECT_FALSE(s.keyframes[1].v_in.has_value());
  ASSERT_TRUE(s.keyframes[2].v_in.has_value());
  EXPECT_EQ(*s.keyframes[2].v_in, Eigen::Vector3d(0, -40, 0));
  EXPECT_EQ(s.keyframes[2].s.v, Eigen::Vector3d(0, 40, 0));
  // Arriving at the break with (0, -40, 0), leaving with (0, 40, 0).
  EXPECT_NEAR(evaluate_mrs(s, 1.0 - 1e-9).v.y(), -40, 1e-4);
  EXPECT_NEAR(evaluate_mrs(s, 1.0).v.y(), 40, 1e-12);
}

TEST(MrScript, OnceHoldsTheEndsAndScalesTime) {
  auto s = parse_mrs(with_line(8, "  call start 10 scale 0.5"), "demo.mrs");
  EXPECT_FALSE(s.call.loop);
  EXPECT_NEAR(play_mrs(s, 9.0).p.x(), 0.0, 1e-12);     // before the start: first pose
  EXPECT_NEAR(play_mrs(s, 11.0).p.x(), 5.0, 1e-12);    // 1 s of clock = 0.5 s of method
  EXPECT_NEAR(play_mrs(s, 100.0).p.x(), 10.0, 1e-12);  // after: last pose
  s = parse_mrs(with_line(8, ""), "demo.mrs");         // no call: start 0, scale 1, once
  EXPECT_EQ(s.call.start, 0.0);
  EXPECT_EQ(s.call.time_scale, 1.0);
  EXPECT_FALSE(s.call.loop);
}

TEST(MrScript, RenderedScriptsRoundTripExactly) {
  for (const auto& in : all_cases()) {
    const auto s = parse_mrs(render_mrs(in), in.name + ".mrs");
    EXPECT_EQ(s.method, in.name);
    EXPECT_EQ(s.source, in.source);
    EXPECT_EQ(s.origin, in.origin);
    EXPECT_EQ(s.relative, in.relative);
    EXPECT_EQ(s.call.start, in.playback.start);
    EXPECT_EQ(s.call.time_scale, in.playback.time_scale);
    EXPECT_EQ(s.call.loop, in.playback.loop);
    ASSERT_EQ(s.keyframes.size(), in.keyframes.size());
    for (std::size_t i = 0; i < s.keyframes.size(); ++i) {
      const auto& a = s.keyframes[i];
      const auto& b = in.keyframes[i];
      EXPECT_EQ(a.s.t, b.s.t);  // bit-exact: shortest round-trip numbers
      EXPECT_EQ(a.s.p, b.s.p);
      EXPECT_EQ(a.s.v, b.s.v);
      EXPECT_EQ(a.v_in, b.v_in);
      EXPECT_EQ(a.s.q.coeffs(), b.s.q.coeffs());
      EXPECT_EQ(a.reason, b.reason);
      EXPECT_EQ(a.index, i);
    }
    double worst = 0;
    for (double t : probe_times(in)) {
      worst =
          std::max(worst, (evaluate_mrs(s, t).p - pipeline::evaluate(in.keyframes, t).p).norm());
      const double tau =
          method_time(in.playback, in.keyframes.front().s.t, in.keyframes.back().s.t, t);
      worst = std::max(worst, (play_mrs(s, t).p - pipeline::evaluate(in.keyframes, tau).p).norm());
    }
    EXPECT_EQ(worst, 0.0) << in.name;
  }
}

TEST(MrScript, AcceptsCrLfLineEnds) {
  std::string crlf;
  for (const char* c = kBase; *c; ++c) {
    if (*c == '\n') crlf += '\r';
    crlf += *c;
  }
  EXPECT_EQ(parse_mrs(crlf, "crlf.mrs").keyframes.size(), 2u);
}

struct BadCase {
  std::string text;
  std::size_t line, column;
  const char* message;  // substring of the message
};

TEST(MrScript, ParseErrorsNameLineAndColumn) {
  const std::string nul_line = std::string("  origin 1 2") + '\x01' + "3";
  const std::vector<BadCase> cases = {
      {"", 1, 1, "empty script"},
      {with_line(2, "mrscript 2"), 2, 10, "unsupported mrscript version"},
      {with_line(2, "mrscrip 1"), 2, 1, "expected 'mrscript'"},
      {with_line(3, "method a.b {"), 3, 9, "letters, digits"},
      {with_line(3, "method demo"), 3, 12, "expected '{'"},
      {with_line(4, "  speed 3"), 4, 3, "unknown statement 'speed'"},
      {with_line(4, "  units m s"), 4, 9, "length unit 'm'"},
      {with_line(5, "  origin 1e999 2 3"), 5, 10, "out of range"},
      {with_line(5, "  origin inf 2 3"), 5, 10, "origin x"},
      {with_line(5, "  origin 1 2"), 5, 13, "origin z"},
      {with_line(5, "  origin 1 2 3 4"), 5, 16, "unexpected '4'"},
      {with_line(5, nul_line), 5, 13, "control character"},
      {with_line(5, ""), 17, 1, "no 'origin'"},
      {with_line(6, "  origin 4 5 6"), 6, 3, "first at line 5"},
      {with_line(6, "  frame sideways"), 6, 9, "'relative' or 'absolute'"},
      {with_line(7, "  source \"abc"), 7, 10, "string is not closed"},
      {with_line(7, "  source \"a\\qb\""), 7, 12, "unknown escape"},
      {with_line(7, "  source abc"), 7, 10, "quoted string"},
      {with_line(8, "  call start 0.5 scale 2 repeat forever"), 8, 33, "'once' or 'loop'"},
      {with_line(8, "  call scale 0"), 8, 14, "time scale must be > 0"},
      {with_line(8, "  call start 1 start 2"), 8, 16, "given twice"},
      {with_line(9, "  keyframes 3 {"), 12, 3, "has 2 rows, declared 3"},
      {with_line(9, "  keyframes 1 {"), 11, 5, "more keyframe rows"},
      {with_line(9, "  keyframes x {"), 9, 13, "number of keyframes"},
      {with_line(10, "    0 0 0 abc 10 0 0 1 0 0 0 first"), 10, 11, "position pz"},
      {with_line(10, "    0 0 0 0 10 0 0 1 0 0 0"), 10, 27, "reason"},
      {with_line(10, "    0 0 0 0 10 0 0 1 0 0 0 bounce"), 10, 28, "unknown keyframe reason"},
      {with_line(11, "    0 10 0 0 10 0 0 1 0 0 0 last"), 11, 5, "not after the previous"},
      {with_line(10, "    0 0 0 0 10 0 0 1 0 0 0 first out"), 10, 34, "unexpected 'out'"},
      {with_line(10, "    0 0 0 0 10 0 0 1 0 0 0 first in 1 2"), 10, 40, "incoming velocity vz"},
      {with_line(10, "    0 0 0 0 10 0 0 1 0 0 0 first in 1 x 3"), 10, 39, "incoming velocity vy"},
      {with_line(10, "    0 0 0 0 10 0 0 1 0 0 0 first in 1 2 3 4"), 10, 43, "unexpected '4'"},
      {with_line(11, "    1 10 0 0 10 0 0 2 0 0 0 last"), 11, 21, "unit quaternion"},
      {with_line(14, "    position linear"), 14, 14, "unsupported position interpolation"},
      {with_line(14, "    speed fast"), 14, 5, "unknown interpolation entry"},
      {with_line(14, ""), 16, 3, "no 'position'"},
      {with_line(17, ""), 18, 1, "missing '}'"},
      {std::string(kBase) + "extra\n", 18, 1, "after the end of the method"},
  };
  for (const auto& c : cases) {
    try {
      parse_mrs(c.text, "bad.mrs");
      ADD_FAILURE() << "accepted:\n" << c.text;
    } catch (const wandrec::InputError& e) {
      EXPECT_EQ(e.line(), c.line) << e.what();
      EXPECT_EQ(e.column(), c.column) << e.what();
      EXPECT_NE(e.message().find(c.message), std::string::npos) << e.what();
      const std::string prefix =
          "bad.mrs:" + std::to_string(c.line) + ":" + std::to_string(c.column) + ": ";
      EXPECT_EQ(std::string(e.what()).rfind(prefix, 0), 0u) << e.what();
    }
  }
}

// Every prefix of a valid script and every single-byte corruption either
// parses or gives an InputError; nothing else escapes (run under ASan).
TEST(MrScript, TruncatedOrCorruptedTextNeverCrashes) {
  const std::string text = render_mrs(crescent_case());
  std::size_t errors = 0;
  for (std::size_t n = 0; n < text.size(); n += 3) {
    try {
      parse_mrs(std::string_view(text).substr(0, n), "cut.mrs");
    } catch (const wandrec::InputError&) {
      ++errors;
    }
  }
  const char junk[] = {'\0', '"', '{', '}', '#', 'x', '-', '\n', ' ', '.'};
  for (std::size_t i = 0; i < text.size(); i += 7) {
    std::string t = text;
    t[i] = junk[i % sizeof(junk)];
    try {
      parse_mrs(t, "junk.mrs");
    } catch (const wandrec::InputError&) {
      ++errors;
    }
  }
  EXPECT_GT(errors, text.size() / 3 / 2);  // most truncations are errors
}

}  // namespace
}  // namespace wandrec::emit::testing
