// SPDX-License-Identifier: MIT
// Fuzz target: the serial wand-link parser (drivers/serial/wand_link.hpp).
// Feeds the input once whole and once in chunks whose sizes come from the
// input itself, and aborts if the two disagree or the counters break their
// invariants.
#include "drivers/serial/wand_link.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "tests/fuzz/fuzz_check.hpp"

using namespace wandrec::drivers;

namespace {
bool same(const WandLinkMessage& a, const WandLinkMessage& b) {
  if (a.index() != b.index()) return false;
  if (auto* x = std::get_if<ButtonEvent>(&a)) {
    const auto& y = std::get<ButtonEvent>(b);
    return x->button == y.button && x->action == y.action;
  }
  if (auto* x = std::get_if<ImuOrientation>(&a)) {
    const auto& y = std::get<ImuOrientation>(b);
    return x->qw == y.qw && x->qx == y.qx && x->qy == y.qy && x->qz == y.qz;
  }
  return std::get<Heartbeat>(a).seq == std::get<Heartbeat>(b).seq;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> in(data, size);
  WandLinkParser whole;
  std::vector<WandLinkMessage> a;
  whole.feed(in, 0, a);

  WandLinkParser chunked;
  std::vector<WandLinkMessage> b;
  std::size_t i = 0, k = 0;
  while (i < size) {
    const std::size_t n = 1 + (size ? data[k++ % size] % 17 : 0);
    const std::size_t take = n < size - i ? n : size - i;
    chunked.feed(in.subspan(i, take), static_cast<std::int64_t>(i), b);
    i += take;
  }
  FUZZ_CHECK(a.size() == b.size());
  for (std::size_t j = 0; j < a.size(); ++j) FUZZ_CHECK(same(a[j], b[j]));

  const auto& c = whole.counters();
  FUZZ_CHECK(c.bytes == size);
  FUZZ_CHECK(c.lines_ok == a.size());
  FUZZ_CHECK(c.garbage_bytes <= size);
  // Every dropped or decoded line began with a '$' of the input.
  std::uint64_t dollars = 0;
  for (std::uint8_t byte : in) dollars += byte == '$';
  FUZZ_CHECK(c.lines_ok + c.partial_lines + c.overlong_lines + c.bad_checksum + c.malformed +
                 c.unknown_type <=
             dollars);
  return 0;
}
