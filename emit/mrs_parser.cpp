// SPDX-License-Identifier: MIT
// parse_mrs: the reference parser of the .mrs language (docs/mrscript.md).
// Line oriented: every statement is one line of whitespace-separated words
// and double-quoted strings; '#' starts a comment outside strings.
#include <charconv>
#include <cmath>
#include <optional>
#include <utility>
#include <vector>

#include "common/number_format.hpp"
#include "emit/mrscript.hpp"

namespace wandrec::emit {

namespace {

constexpr std::size_t kMaxKeyframes = 1000000;

struct Token {
  std::string text;
  std::size_t col = 0;  // 1-based
  bool is_string = false;
};

struct Line {
  std::size_t number = 0;   // 1-based
  std::size_t end_col = 1;  // column just past the last character
  std::vector<Token> tokens;
};

// One parse of one text: owns nothing but its position; the text must
// outlive it. Not shared between threads.
class Parser {
 public:
  Parser(std::string_view text, std::string source) : text_(text), source_(std::move(source)) {}

  MrsScript run();

 private:
  [[noreturn]] void fail(std::size_t line, std::size_t col, const std::string& msg) const {
    throw InputError(source_, line, col, msg);
  }
  [[noreturn]] void fail(const Line& l, const Token& t, const std::string& msg) const {
    fail(l.number, t.col, msg);
  }
  [[noreturn]] void fail_after(const Line& l, const std::string& msg) const {
    fail(l.number, l.end_col, msg);
  }

  // Next line holding at least one token; nullopt at the end of the text.
  std::optional<Line> next_statement();
  Line lex(std::string_view raw, std::size_t number) const;

  const Token& word(const Line& l, std::size_t i, const char* what) const;
  void expect_word(const Line& l, std::size_t i, std::string_view w) const;
  void expect_end(const Line& l, std::size_t n) const;
  double number(const Line& l, std::size_t i, const char* what) const;

  // The steps of run(), in the order of the text (docs/mrscript.md).
  void parse_version();
  void parse_method_open(MrsScript& s);
  void parse_method_body(MrsScript& s);
  void expect_end_of_text();

  // Line of the first occurrence of each statement of a method (0 = not yet).
  struct Seen {
    std::size_t units = 0, origin = 0, frame = 0, source = 0, call = 0, keyframes = 0,
                interpolation = 0;
  };
  void parse_statement(const Line& l, MrsScript& s, Seen& seen);
  void parse_method_close(const Line& l, const Seen& seen) const;
  void parse_units(const Line& l) const;
  void parse_origin(const Line& l, MrsScript& s) const;
  void parse_frame(const Line& l, MrsScript& s) const;
  void parse_source(const Line& l, MrsScript& s) const;
  void parse_call(const Line& l, MrsScript& s) const;
  void parse_keyframes(const Line& l, MrsScript& s);
  std::size_t keyframe_count(const Line& l) const;
  pipeline::Keyframe keyframe_row(const Line& row, std::size_t index) const;
  void parse_interpolation(const Line& l);

  std::string_view text_;
  std::string source_;
  std::size_t pos_ = 0;
  std::size_t line_no_ = 0;
};

Line Parser::lex(std::string_view raw, std::size_t number) const {
  if (!raw.empty() && raw.back() == '\r') raw.remove_suffix(1);
  Line l;
  l.number = number;
  l.end_col = raw.size() + 1;
  std::size_t i = 0;
  auto check_char = [&](std::size_t at) {
    const auto c = static_cast<unsigned char>(raw[at]);
    if ((c < 0x20 && c != '\t') || c == 0x7f) {
      fail(number, at + 1, "control character (byte " + std::to_string(c) + ") in the text");
    }
  };
  while (i < raw.size()) {
    const char c = raw[i];
    if (c == ' ' || c == '\t') {
      ++i;
      continue;
    }
    check_char(i);
    if (c == '#') break;
    Token t;
    t.col = i + 1;
    if (c == '"') {
      t.is_string = true;
      ++i;
      bool closed = false;
      while (i < raw.size()) {
        check_char(i);
        if (raw[i] == '"') {
          closed = true;
          ++i;
          break;
        }
        if (raw[i] == '\\') {
          if (i + 1 >= raw.size()) break;
          const char e = raw[i + 1];
          if (e == '"' || e == '\\') {
            t.text += e;
          } else if (e == 'n') {
            t.text += '\n';
          } else if (e == 't') {
            t.text += '\t';
          } else {
            fail(number, i + 1, std::string("unknown escape '\\") + e + "' in string");
          }
          i += 2;
          continue;
        }
        t.text += raw[i++];
      }
      if (!closed) fail(number, t.col, "string is not closed on this line");
      if (i < raw.size() && raw[i] != ' ' && raw[i] != '\t' && raw[i] != '#') {
        fail(number, i + 1, "expected a space after the string");
      }
    } else {
      while (i < raw.size() && raw[i] != ' ' && raw[i] != '\t' && raw[i] != '#') {
        check_char(i);
        if (raw[i] == '"') fail(number, i + 1, "quote inside a word");
        t.text += raw[i++];
      }
    }
    l.tokens.push_back(std::move(t));
  }
  return l;
}

std::optional<Line> Parser::next_statement() {
  while (pos_ < text_.size()) {
    const std::size_t nl = text_.find('\n', pos_);
    const std::size_t end = nl == std::string_view::npos ? text_.size() : nl;
    const std::string_view raw = text_.substr(pos_, end - pos_);
    pos_ = nl == std::string_view::npos ? text_.size() : nl + 1;
    Line l = lex(raw, ++line_no_);
    if (!l.tokens.empty()) return l;
  }
  return std::nullopt;
}

const Token& Parser::word(const Line& l, std::size_t i, const char* what) const {
  if (i >= l.tokens.size()) fail_after(l, std::string("expected ") + what);
  const Token& t = l.tokens[i];
  if (t.is_string) fail(l, t, std::string("expected ") + what + ", got a string");
  return t;
}

void Parser::expect_word(const Line& l, std::size_t i, std::string_view w) const {
  const Token& t = word(l, i, ("'" + std::string(w) + "'").c_str());
  if (t.text != w) fail(l, t, "expected '" + std::string(w) + "', got '" + t.text + "'");
}

void Parser::expect_end(const Line& l, std::size_t n) const {
  if (l.tokens.size() > n) {
    fail(l, l.tokens[n], "unexpected '" + l.tokens[n].text + "' at the end of the statement");
  }
}

double Parser::number(const Line& l, std::size_t i, const char* what) const {
  const Token& t = word(l, i, what);
  double v = 0.0;
  const char* b = t.text.data();
  const char* e = b + t.text.size();
  auto [ptr, ec] = std::from_chars(b, e, v);
  if (ec == std::errc::result_out_of_range) fail(l, t, "number '" + t.text + "' is out of range");
  if (ec != std::errc() || ptr != e || !std::isfinite(v)) {
    fail(l, t, std::string("expected ") + what + ", got '" + t.text + "'");
  }
  return v;
}

void Parser::parse_call(const Line& l, MrsScript& s) const {
  bool seen[3] = {false, false, false};
  std::size_t i = 1;
  if (l.tokens.size() == 1) fail_after(l, "expected 'start', 'scale' or 'repeat' after 'call'");
  while (i < l.tokens.size()) {
    const Token& key = word(l, i, "'start', 'scale' or 'repeat'");
    int which = key.text == "start" ? 0 : key.text == "scale" ? 1 : key.text == "repeat" ? 2 : -1;
    if (which < 0) fail(l, key, "unknown call setting '" + key.text + "' (start, scale, repeat)");
    if (seen[which]) fail(l, key, "'" + key.text + "' given twice");
    seen[which] = true;
    if (which == 0) {
      s.call.start = number(l, i + 1, "the start time (s)");
    } else if (which == 1) {
      s.call.time_scale = number(l, i + 1, "the time scale");
      if (!(s.call.time_scale > 0.0)) fail(l, l.tokens[i + 1], "time scale must be > 0");
    } else {
      const Token& r = word(l, i + 1, "'once' or 'loop'");
      if (r.text != "once" && r.text != "loop") {
        fail(l, r, "expected 'once' or 'loop', got '" + r.text + "'");
      }
      s.call.loop = r.text == "loop";
    }
    i += 2;
  }
}

std::optional<pipeline::KeyframeReason> parse_reason(std::string_view w) {
  for (pipeline::KeyframeReason r : pipeline::kKeyframeReasons) {
    if (w == pipeline::to_string(r)) return r;
  }
  return std::nullopt;
}

// "first, last, ..." for messages.
std::string reason_names() {
  std::string o;
  for (pipeline::KeyframeReason r : pipeline::kKeyframeReasons) {
    o += (o.empty() ? "" : ", ") + std::string(pipeline::to_string(r));
  }
  return o;
}

std::size_t Parser::keyframe_count(const Line& l) const {
  const Token& count_tok = word(l, 1, "the number of keyframes");
  std::size_t count = 0;
  const char* b = count_tok.text.data();
  const char* e = b + count_tok.text.size();
  auto [ptr, ec] = std::from_chars(b, e, count);
  if (ec != std::errc() || ptr != e || count == 0 || count > kMaxKeyframes) {
    fail(l, count_tok,
         "expected the number of keyframes (1.." + std::to_string(kMaxKeyframes) + "), got '" +
             count_tok.text + "'");
  }
  return count;
}

pipeline::Keyframe Parser::keyframe_row(const Line& row, std::size_t index) const {
  static const char* const kColumns[11] = {
      "time t (s)",         "position px (mm)",   "position py (mm)",   "position pz (mm)",
      "velocity vx (mm/s)", "velocity vy (mm/s)", "velocity vz (mm/s)", "orientation qw",
      "orientation qx",     "orientation qy",     "orientation qz"};
  double v[11];
  for (std::size_t i = 0; i < 11; ++i) v[i] = number(row, i, kColumns[i]);
  static const std::string reason_what = "the keyframe's reason (" + reason_names() + ")";
  const Token& reason_tok = word(row, 11, reason_what.c_str());
  const auto reason = parse_reason(reason_tok.text);
  if (!reason) {
    fail(row, reason_tok,
         "unknown keyframe reason '" + reason_tok.text + "' (" + reason_names() + ")");
  }
  std::optional<Eigen::Vector3d> v_in;
  if (row.tokens.size() > 12 && !row.tokens[12].is_string && row.tokens[12].text == "in") {
    static const char* const kIn[3] = {"incoming velocity vx (mm/s)", "incoming velocity vy (mm/s)",
                                       "incoming velocity vz (mm/s)"};
    Eigen::Vector3d w;
    for (std::size_t i = 0; i < 3; ++i)
      w[static_cast<Eigen::Index>(i)] = number(row, 13 + i, kIn[i]);
    v_in = w;
    expect_end(row, 16);
  } else {
    expect_end(row, 12);
  }
  pipeline::Keyframe k;
  k.s.t = v[0];
  k.s.p = Eigen::Vector3d(v[1], v[2], v[3]);
  k.s.v = Eigen::Vector3d(v[4], v[5], v[6]);
  k.s.q = Eigen::Quaterniond(v[7], v[8], v[9], v[10]);
  k.index = index;
  k.reason = *reason;
  k.v_in = v_in;
  return k;
}

void Parser::parse_keyframes(const Line& l, MrsScript& s) {
  const std::size_t count = keyframe_count(l);
  expect_word(l, 2, "{");
  expect_end(l, 3);
  while (true) {
    auto row = next_statement();
    if (!row) fail(line_no_ + 1, 1, "end of text inside the keyframes table (missing '}')");
    if (row->tokens.size() == 1 && !row->tokens[0].is_string && row->tokens[0].text == "}") {
      if (s.keyframes.size() != count) {
        fail(*row, row->tokens[0],
             "keyframes table has " + std::to_string(s.keyframes.size()) + " rows, declared " +
                 std::to_string(count));
      }
      return;
    }
    if (s.keyframes.size() == count) {
      fail(*row, row->tokens[0], "more keyframe rows than the declared " + std::to_string(count));
    }
    pipeline::Keyframe k = keyframe_row(*row, s.keyframes.size());
    if (!s.keyframes.empty() && !(k.s.t > s.keyframes.back().s.t)) {
      fail(*row, row->tokens[0],
           "keyframe time " + row->tokens[0].text + " is not after the previous one");
    }
    if (std::abs(k.s.q.norm() - 1.0) > 1e-6) {
      fail(*row, row->tokens[7],
           "orientation is not a unit quaternion (|q| must be 1 within 1e-6)");
    }
    s.keyframes.push_back(k);
  }
}

void Parser::parse_interpolation(const Line& l) {
  expect_word(l, 1, "{");
  expect_end(l, 2);
  bool position = false, orientation = false, outside = false;
  while (true) {
    auto row = next_statement();
    if (!row) fail(line_no_ + 1, 1, "end of text inside the interpolation part (missing '}')");
    const Token& key = word(*row, 0, "'position', 'orientation', 'outside' or '}'");
    if (key.text == "}") {
      expect_end(*row, 1);
      if (!position) fail(*row, key, "interpolation part has no 'position' entry");
      if (!orientation) fail(*row, key, "interpolation part has no 'orientation' entry");
      return;
    }
    bool* seen = nullptr;
    const char* value = nullptr;
    if (key.text == "position") {
      seen = &position;
      value = "bezier3";
    } else if (key.text == "orientation") {
      seen = &orientation;
      value = "slerp";
    } else if (key.text == "outside") {
      seen = &outside;
      value = "hold";
    } else {
      fail(*row, key,
           "unknown interpolation entry '" + key.text + "' (position, orientation, outside)");
    }
    if (*seen) fail(*row, key, "'" + key.text + "' given twice");
    *seen = true;
    const Token& v = word(*row, 1, value);
    if (v.text != value) {
      fail(*row, v,
           "unsupported " + key.text + " interpolation '" + v.text + "' (version 1 has '" + value +
               "')");
    }
    expect_end(*row, 2);
  }
}

void Parser::parse_version() {
  auto header = next_statement();
  if (!header) fail(1, 1, "empty script: expected 'mrscript 1'");
  expect_word(*header, 0, "mrscript");
  const Token& ver = word(*header, 1, "the language version");
  if (ver.text != "1")
    fail(*header, ver, "unsupported mrscript version '" + ver.text + "' (this reader knows 1)");
  expect_end(*header, 2);
}

void Parser::parse_method_open(MrsScript& s) {
  auto m = next_statement();
  if (!m) fail(line_no_ + 1, 1, "expected 'method NAME {'");
  expect_word(*m, 0, "method");
  const Token& name = word(*m, 1, "the method name");
  for (std::size_t i = 0; i < name.text.size(); ++i) {
    const char c = name.text[i];
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    if (!ok)
      fail(m->number, name.col + i, "method name may hold only letters, digits, '_' and '-'");
  }
  if (name.text.size() > 128) fail(*m, name, "method name is longer than 128 characters");
  s.method = name.text;
  expect_word(*m, 2, "{");
  expect_end(*m, 3);
}

void Parser::parse_units(const Line& l) const {
  const Token& len = word(l, 1, "the length unit 'mm'");
  if (len.text != "mm") fail(l, len, "unsupported length unit '" + len.text + "' (version 1: mm)");
  const Token& tim = word(l, 2, "the time unit 's'");
  if (tim.text != "s") fail(l, tim, "unsupported time unit '" + tim.text + "' (version 1: s)");
  expect_end(l, 3);
}

void Parser::parse_origin(const Line& l, MrsScript& s) const {
  s.origin = Eigen::Vector3d(number(l, 1, "origin x (mm)"), number(l, 2, "origin y (mm)"),
                             number(l, 3, "origin z (mm)"));
  expect_end(l, 4);
}

void Parser::parse_frame(const Line& l, MrsScript& s) const {
  const Token& f = word(l, 1, "'relative' or 'absolute'");
  if (f.text != "relative" && f.text != "absolute") {
    fail(l, f, "expected 'relative' or 'absolute', got '" + f.text + "'");
  }
  s.relative = f.text == "relative";
  expect_end(l, 2);
}

void Parser::parse_source(const Line& l, MrsScript& s) const {
  if (l.tokens.size() < 2) fail_after(l, "expected a quoted string after 'source'");
  if (!l.tokens[1].is_string) fail(l, l.tokens[1], "expected a quoted string after 'source'");
  s.source = l.tokens[1].text;
  expect_end(l, 2);
}

void Parser::parse_statement(const Line& l, MrsScript& s, Seen& seen) {
  const std::string& kw = l.tokens[0].text;
  // Line of the first occurrence of each statement (0 = not yet seen).
  auto once = [&](std::size_t& first) {
    if (first != 0) {
      fail(l, l.tokens[0],
           "duplicate '" + kw + "' statement (first at line " + std::to_string(first) + ")");
    }
    first = l.number;
  };
  if (kw == "units") {
    once(seen.units);
    parse_units(l);
  } else if (kw == "origin") {
    once(seen.origin);
    parse_origin(l, s);
  } else if (kw == "frame") {
    once(seen.frame);
    parse_frame(l, s);
  } else if (kw == "source") {
    once(seen.source);
    parse_source(l, s);
  } else if (kw == "call") {
    once(seen.call);
    parse_call(l, s);
  } else if (kw == "keyframes") {
    once(seen.keyframes);
    parse_keyframes(l, s);
  } else if (kw == "interpolation") {
    once(seen.interpolation);
    parse_interpolation(l);
  } else {
    fail(l, l.tokens[0],
         "unknown statement '" + kw +
             "' (units, origin, frame, source, call, keyframes, interpolation, '}')");
  }
}

void Parser::parse_method_close(const Line& l, const Seen& seen) const {
  expect_end(l, 1);
  const std::pair<std::size_t, const char*> required[] = {{seen.units, "units"},
                                                          {seen.origin, "origin"},
                                                          {seen.frame, "frame"},
                                                          {seen.keyframes, "keyframes"},
                                                          {seen.interpolation, "interpolation"}};
  for (const auto& [first, what] : required) {
    if (first == 0) fail(l, l.tokens[0], std::string("method has no '") + what + "' statement");
  }
}

void Parser::parse_method_body(MrsScript& s) {
  Seen seen;
  while (true) {
    auto l = next_statement();
    if (!l) fail(line_no_ + 1, 1, "end of text inside method '" + s.method + "' (missing '}')");
    const Token& kw = word(*l, 0, "a statement");
    if (kw.text == "}") {
      parse_method_close(*l, seen);
      return;
    }
    parse_statement(*l, s, seen);
  }
}

void Parser::expect_end_of_text() {
  if (auto extra = next_statement()) {
    fail(*extra, extra->tokens[0],
         "unexpected '" + extra->tokens[0].text + "' after the end of the method");
  }
}

MrsScript Parser::run() {
  MrsScript s;
  s.source_name = source_;
  parse_version();
  parse_method_open(s);
  parse_method_body(s);
  expect_end_of_text();
  return s;
}

}  // namespace

MrsScript parse_mrs(std::string_view text, std::string source_name) {
  return Parser(text, std::move(source_name)).run();
}

pipeline::CurvePoint evaluate_mrs(const MrsScript& script, double t) {
  if (!std::isfinite(t)) {
    throw std::invalid_argument("evaluate_mrs: time is not finite: " + describe_double(t));
  }
  return pipeline::evaluate(script.keyframes, t);
}

double mrs_method_time(const MrsScript& script, double now) {
  if (script.keyframes.empty()) return now;
  return method_time(script.call, script.keyframes.front().s.t, script.keyframes.back().s.t, now);
}

pipeline::CurvePoint play_mrs(const MrsScript& script, double now) {
  return evaluate_mrs(script, mrs_method_time(script, now));
}

}  // namespace wandrec::emit
