// SPDX-License-Identifier: MIT
// libFuzzer target for the wand-link parser (built with -DWANDREC_FUZZ=ON and
// clang only). Feeds the input once whole and once in chunks whose sizes come
// from the input itself, and aborts if the two disagree or the counters
// break their invariants. Run: build/<dir>/tests/drivers/fuzz_wand_link -max_total_time=60
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <vector>

#include "drivers/serial/wand_link.hpp"

using namespace wandrec::drivers;

namespace {
void check(bool ok) {
  if (!ok) std::abort();
}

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
  check(a.size() == b.size());
  for (std::size_t j = 0; j < a.size(); ++j) check(same(a[j], b[j]));

  const auto& c = whole.counters();
  check(c.bytes == size);
  check(c.lines_ok == a.size());
  check(c.garbage_bytes <= size);
  // Every dropped or decoded line began with a '$' of the input.
  std::uint64_t dollars = 0;
  for (std::uint8_t byte : in) dollars += byte == '$';
  check(c.lines_ok + c.partial_lines + c.overlong_lines + c.bad_checksum + c.malformed +
            c.unknown_type <=
        dollars);
  return 0;
}
