// SPDX-License-Identifier: MIT
// The recorder's take state machine: toggle, cancel, long press, section marks.
#include <gtest/gtest.h>

#include "daemon/take_machine.hpp"

using namespace wandrec::daemon;
using wandrec::drivers::ButtonAction;
using wandrec::drivers::ButtonEvent;

namespace {
constexpr std::int64_t kMs = 1'000'000;
ButtonEvent press(const std::string& b, std::int64_t ms) {
  return {ms * kMs, b, ButtonAction::Press};
}
ButtonEvent release(const std::string& b, std::int64_t ms) {
  return {ms * kMs, b, ButtonAction::Release};
}
std::vector<TakeAction::Kind> kinds(const std::vector<TakeAction>& a) {
  std::vector<TakeAction::Kind> k;
  for (auto& x : a) k.push_back(x.kind);
  return k;
}
using K = TakeAction::Kind;
}  // namespace

TEST(TakeMachine, ShortPressesToggleAtPressTime) {
  TakeMachine m;
  auto a = m.on_event(press("record", 1000));
  ASSERT_EQ(kinds(a), std::vector<K>{K::StartTake});
  EXPECT_EQ(a[0].ts_ns, 1000 * kMs);
  EXPECT_TRUE(m.take_open());
  EXPECT_TRUE(m.on_event(release("record", 1100)).empty());
  EXPECT_FALSE(m.accepts(999 * kMs));
  EXPECT_TRUE(m.accepts(1500 * kMs));
  EXPECT_TRUE(m.on_event(press("record", 3000)).empty());  // pending until release
  EXPECT_FALSE(m.accepts(3000 * kMs));                     // the take ended at the press
  EXPECT_TRUE(m.accepts(2999 * kMs));
  a = m.on_event(release("record", 3200));
  ASSERT_EQ(kinds(a), std::vector<K>{K::StopTake});
  EXPECT_EQ(a[0].ts_ns, 3000 * kMs);
  EXPECT_FALSE(m.take_open());
}

TEST(TakeMachine, LongPressCancels) {
  TakeMachine m(ButtonMap{"record", "cancel", "mark", 800 * kMs});
  m.on_event(press("record", 0));
  m.on_event(press("record", 2000));
  auto a = m.on_event(release("record", 2800));  // exactly the limit counts as long
  EXPECT_EQ(kinds(a), std::vector<K>{K::CancelTake});
  // Held without a release: time passing decides.
  m.on_event(press("record", 5000));
  m.on_event(press("record", 6000));
  EXPECT_TRUE(m.on_time(6799 * kMs).empty());
  a = m.on_time(6800 * kMs);
  EXPECT_EQ(kinds(a), std::vector<K>{K::CancelTake});
  EXPECT_TRUE(m.on_event(release("record", 7000)).empty());  // late release: no new take
  EXPECT_FALSE(m.take_open());
}

TEST(TakeMachine, ZeroLongPressStopsOnPress) {
  TakeMachine m(ButtonMap{"record", "cancel", "mark", 0});
  m.on_event(press("record", 0));
  auto a = m.on_event(press("record", 10));
  EXPECT_EQ(kinds(a), std::vector<K>{K::StopTake});
  EXPECT_EQ(a[0].ts_ns, 10 * kMs);
}

TEST(TakeMachine, CancelButtonAndIgnoredEvents) {
  TakeMachine m;
  EXPECT_TRUE(m.on_event(press("cancel", 0)).empty());  // nothing open
  EXPECT_TRUE(m.on_event(press("mark", 0)).empty());
  EXPECT_TRUE(m.on_event(press("other", 0)).empty());
  EXPECT_TRUE(m.on_event(release("record", 0)).empty());
  m.on_event(press("record", 100));
  auto a = m.on_event(press("cancel", 500));
  EXPECT_EQ(kinds(a), std::vector<K>{K::CancelTake});
  EXPECT_EQ(a[0].ts_ns, 500 * kMs);
}

TEST(TakeMachine, MarksAlternateAndCloseAtStop) {
  TakeMachine m(ButtonMap{"rec", "x", "m", 0});
  m.on_event(press("rec", 0));
  EXPECT_EQ(kinds(m.on_event(press("m", 100))), std::vector<K>{K::MarkOpen});
  EXPECT_TRUE(m.section_open());
  EXPECT_EQ(kinds(m.on_event(press("m", 200))), std::vector<K>{K::MarkClose});
  EXPECT_EQ(kinds(m.on_event(press("m", 300))), std::vector<K>{K::MarkOpen});
  auto a = m.on_event(press("rec", 400));
  EXPECT_EQ(kinds(a), (std::vector<K>{K::MarkClose, K::StopTake}));
  EXPECT_EQ(a[0].ts_ns, 400 * kMs);
}

TEST(TakeMachine, ForcedStartStop) {
  TakeMachine m;
  EXPECT_TRUE(m.force_stop(5).empty());
  EXPECT_EQ(kinds(m.force_start(10)), std::vector<K>{K::StartTake});
  EXPECT_TRUE(m.force_start(11).empty());
  EXPECT_TRUE(m.on_event(press("record", 20 * kMs / kMs)).empty());  // stop pending at 20 ms
  auto a = m.force_stop(50 * kMs);
  ASSERT_EQ(kinds(a), std::vector<K>{K::StopTake});
  EXPECT_EQ(a[0].ts_ns, 20 * kMs);  // the pending stop's press time wins
}

TEST(RecorderState, ForegroundOrder) {
  EXPECT_STREQ(to_string(recorder_state(true, 1, 1)), "recording");
  EXPECT_STREQ(to_string(recorder_state(false, 1, 1)), "processing");
  EXPECT_STREQ(to_string(recorder_state(false, 0, 3)), "uploading");
  EXPECT_STREQ(to_string(recorder_state(false, 0, 0)), "idle");
}

// The take ends at the stop press: a mark pressed while that press is held
// lies after the end and is ignored.
TEST(TakeMachine, MarkWhileTheStopPressIsHeldIsIgnored) {
  TakeMachine m(ButtonMap{"record", "cancel", "mark", 800 * kMs});
  m.on_event(press("record", 0));
  EXPECT_TRUE(m.on_event(press("record", 1000)).empty());
  EXPECT_TRUE(m.on_event(press("mark", 1100)).empty());
  const auto a = m.on_event(release("record", 1200));
  ASSERT_EQ(kinds(a), std::vector<K>{K::StopTake});
  EXPECT_EQ(a[0].ts_ns, 1000 * kMs);
}
