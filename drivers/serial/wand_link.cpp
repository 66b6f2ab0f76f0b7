// SPDX-License-Identifier: MIT
#include "drivers/serial/wand_link.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>

namespace wandrec::drivers {
namespace {

// A heartbeat sequence jump at least this large is a restart of the wand's
// counter (reboot), not lost heartbeats.
constexpr std::uint32_t kMaxHeartbeatGap = 1000;

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

std::string hex2(unsigned v) {
  std::array<char, 3> b{};
  std::snprintf(b.data(), b.size(), "%02X", v & 0xffu);
  return std::string(b.data(), 2);
}

std::vector<std::string_view> split(std::string_view s) {
  std::vector<std::string_view> parts;
  std::size_t start = 0;
  while (true) {
    std::size_t comma = s.find(',', start);
    if (comma == std::string_view::npos) {
      parts.push_back(s.substr(start));
      return parts;
    }
    parts.push_back(s.substr(start, comma - start));
    start = comma + 1;
  }
}

bool parse_double(std::string_view s, double& v) {
  if (s.empty()) return false;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && p == s.data() + s.size() && std::isfinite(v);
}

bool valid_button_name(std::string_view s) {
  if (s.empty() || s.size() > 16) return false;
  for (char c : s) {
    bool ok = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

}  // namespace

std::uint8_t wand_link_checksum(std::string_view body) {
  std::uint8_t x = 0;
  for (char c : body) x ^= static_cast<std::uint8_t>(c);
  return x;
}

std::string wand_link_line(std::string_view body) {
  return "$" + std::string(body) + "*" + hex2(wand_link_checksum(body)) + "\r\n";
}

void WandLinkParser::note(std::uint64_t& counter, std::string message) {
  ++counter;
  last_error_ = std::move(message);
}

void WandLinkParser::feed(std::string_view text, std::int64_t timestamp_ns,
                          std::vector<WandLinkMessage>& out) {
  feed(std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()), timestamp_ns,
       out);
}

void WandLinkParser::feed(std::span<const std::uint8_t> bytes, std::int64_t timestamp_ns,
                          std::vector<WandLinkMessage>& out) {
  for (std::uint8_t b : bytes) {
    const std::uint64_t offset = counters_.bytes++;
    const char c = static_cast<char>(b);
    if (c == '$') {
      if (state_ == State::InLine) {
        note(counters_.partial_lines,
             "partial line at byte " + std::to_string(line_start_) + ": new '$' before its end");
      }
      state_ = State::InLine;
      line_.clear();
      line_start_ = offset;
      continue;
    }
    const bool eol = c == '\r' || c == '\n';
    switch (state_) {
      case State::Idle:
        if (!eol) ++counters_.garbage_bytes;
        break;
      case State::Overlong:
        if (eol) state_ = State::Idle;
        break;
      case State::InLine:
        if (eol) {
          end_line(timestamp_ns, out);
          state_ = State::Idle;
        } else if (line_.size() + 1 >= kMaxLine) {
          note(counters_.overlong_lines, "line at byte " + std::to_string(line_start_) +
                                             " longer than " + std::to_string(kMaxLine) + " bytes");
          state_ = State::Overlong;
          line_.clear();
        } else {
          line_.push_back(c);
        }
        break;
    }
  }
}

void WandLinkParser::reset() {
  if (state_ == State::InLine) {
    note(counters_.partial_lines,
         "partial line at byte " + std::to_string(line_start_) + ": stream interrupted");
  }
  state_ = State::Idle;
  line_.clear();
  have_seq_ = false;
}

void WandLinkParser::end_line(std::int64_t timestamp_ns, std::vector<WandLinkMessage>& out) {
  const std::string at = " at byte " + std::to_string(line_start_);
  const std::size_t star = line_.rfind('*');
  if (star == std::string::npos || star + 3 != line_.size()) {
    note(counters_.bad_checksum, "missing or malformed '*XX' checksum" + at);
    return;
  }
  const int hi = hex_value(line_[star + 1]);
  const int lo = hex_value(line_[star + 2]);
  if (hi < 0 || lo < 0) {
    note(counters_.bad_checksum, "checksum is not two hex digits" + at);
    return;
  }
  const std::string_view body = std::string_view(line_).substr(0, star);
  const unsigned got = static_cast<unsigned>(hi * 16 + lo);
  const unsigned want = wand_link_checksum(body);
  if (got != want) {
    note(counters_.bad_checksum, "bad checksum: got " + hex2(got) + " want " + hex2(want) + at);
    return;
  }
  for (char c : body) {
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e) {
      note(counters_.malformed, "non-printable byte in line" + at);
      return;
    }
  }
  decode(body, timestamp_ns, out);
}

void WandLinkParser::decode(std::string_view body, std::int64_t timestamp_ns,
                            std::vector<WandLinkMessage>& out) {
  const std::string at = " at byte " + std::to_string(line_start_);
  const auto f = split(body);
  const std::string_view type = f[0];
  if (type == "BTN") {
    if (f.size() != 3 || !valid_button_name(f[1]) || (f[2] != "press" && f[2] != "release")) {
      note(counters_.malformed, "BTN wants <name>,press|release" + at);
      return;
    }
    ButtonEvent e;
    e.timestamp_ns = timestamp_ns;
    e.button = std::string(f[1]);
    e.action = f[2] == "press" ? ButtonAction::Press : ButtonAction::Release;
    out.emplace_back(std::move(e));
  } else if (type == "IMU") {
    std::array<double, 4> q{};
    bool ok = f.size() == 5;
    for (std::size_t i = 0; ok && i < 4; ++i) ok = parse_double(f[i + 1], q[i]);
    const double n = ok ? std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]) : 0.0;
    if (!ok || n < 0.9 || n > 1.1) {
      note(counters_.malformed, "IMU wants 4 finite numbers qw,qx,qy,qz of norm 1 +- 0.1" + at);
      return;
    }
    out.emplace_back(ImuOrientation{timestamp_ns, q[0] / n, q[1] / n, q[2] / n, q[3] / n});
  } else if (type == "HB") {
    std::uint32_t seq = 0;
    bool ok = f.size() == 2 && !f[1].empty();
    if (ok) {
      auto [p, ec] = std::from_chars(f[1].data(), f[1].data() + f[1].size(), seq);
      ok = ec == std::errc() && p == f[1].data() + f[1].size();
    }
    if (!ok) {
      note(counters_.malformed, "HB wants a decimal sequence number 0..4294967295" + at);
      return;
    }
    if (have_seq_) {
      const std::uint32_t missing = seq - last_seq_ - 1u;  // modulo 2^32
      if (missing != 0 && missing < kMaxHeartbeatGap) counters_.heartbeat_gaps += missing;
    }
    have_seq_ = true;
    last_seq_ = seq;
    out.emplace_back(Heartbeat{timestamp_ns, seq});
  } else {
    note(counters_.unknown_type, "unknown message type '" + std::string(type) + "'" + at);
    return;
  }
  ++counters_.lines_ok;
}

}  // namespace wandrec::drivers
