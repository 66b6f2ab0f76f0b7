// SPDX-License-Identifier: MIT
#pragma once
// The wand-link line protocol (docs/serial.md): a microcontroller on the wand
// sends ASCII lines `$TYPE,field,...*XX\r\n` where XX is the XOR of every byte
// between `$` and `*` in two hex digits (NMEA 0183 style).
//
//   $BTN,record,press*XX     button press / release ("press" | "release")
//   $IMU,qw,qx,qy,qz*XX      orientation quaternion (unit, w first)
//   $HB,seq*XX               heartbeat, seq a decimal counter (0..2^32-1)
//
// WandLinkParser is a pure byte-stream parser: it owns no fd and no thread.
// Feed it any chunking of the stream with the host receive time; it returns
// the decoded messages and keeps counters of everything it had to throw
// away. Nothing the peer sends can make it throw or grow without bound.
// Not thread-safe: one owner feeds it.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "drivers/event_source.hpp"

namespace wandrec::drivers {

struct ImuOrientation {
  std::int64_t timestamp_ns = 0;  // host CLOCK_MONOTONIC receive time
  double qw = 1, qx = 0, qy = 0, qz = 0;
};

struct Heartbeat {
  std::int64_t timestamp_ns = 0;
  std::uint32_t seq = 0;
};

using WandLinkMessage = std::variant<ButtonEvent, ImuOrientation, Heartbeat>;

// Everything counted is also the reason a line was dropped; a line is
// counted in exactly one of lines_ok / partial_lines / overlong_lines /
// bad_checksum / malformed / unknown_type.
struct WandLinkCounters {
  std::uint64_t bytes = 0;           // all bytes fed
  std::uint64_t lines_ok = 0;        // decoded messages
  std::uint64_t garbage_bytes = 0;   // bytes outside any `$...` line
  std::uint64_t partial_lines = 0;   // cut short by a new `$` or by reset()
  std::uint64_t overlong_lines = 0;  // longer than kMaxLine without an end
  std::uint64_t bad_checksum = 0;    // missing, malformed or wrong `*XX`
  std::uint64_t malformed = 0;       // known type, bad fields
  std::uint64_t unknown_type = 0;    // checksum fine, type not BTN/IMU/HB
  std::uint64_t heartbeat_gaps = 0;  // heartbeats missing between two received ones
};

class WandLinkParser {
 public:
  // Longest accepted line, `$` to the last checksum digit.
  static constexpr std::size_t kMaxLine = 96;

  // Parses a chunk received at `timestamp_ns` and appends decoded messages
  // to `out`. A line's timestamp is the receive time of the chunk that
  // completed it.
  void feed(std::span<const std::uint8_t> bytes, std::int64_t timestamp_ns,
            std::vector<WandLinkMessage>& out);
  void feed(std::string_view text, std::int64_t timestamp_ns, std::vector<WandLinkMessage>& out);

  // The stream was interrupted (port closed/reopened): an unfinished line is
  // counted as partial and dropped; the heartbeat sequence restarts.
  void reset();

  const WandLinkCounters& counters() const { return counters_; }
  // The last problem seen, for the log ("bad checksum: got 3F want 41 at byte 1234").
  const std::string& last_error() const { return last_error_; }

 private:
  void end_line(std::int64_t timestamp_ns, std::vector<WandLinkMessage>& out);
  void decode(std::string_view body, std::int64_t timestamp_ns, std::vector<WandLinkMessage>& out);
  void note(std::uint64_t& counter, std::string message);

  enum class State { Idle, InLine, Overlong };
  State state_ = State::Idle;
  std::string line_;  // bytes after `$`, up to the terminator
  std::uint64_t line_start_ = 0;
  bool have_seq_ = false;
  std::uint32_t last_seq_ = 0;
  WandLinkCounters counters_;
  std::string last_error_;
};

// The checksum of a line body (bytes between `$` and `*`): XOR of all bytes.
std::uint8_t wand_link_checksum(std::string_view body);
// A complete line for `body` ("BTN,record,press" -> "$BTN,record,press*XX\r\n"),
// what the wand firmware sends; used by tests and the HIL peer.
std::string wand_link_line(std::string_view body);

}  // namespace wandrec::drivers
