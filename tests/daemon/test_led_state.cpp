// SPDX-License-Identifier: MIT
// The status LED's pattern for each daemon state, and the error override.
#include <gtest/gtest.h>

#include "daemon/led_state.hpp"

using namespace wandrec::daemon;
using wandrec::drivers::LedState;

TEST(LedState, EachForegroundStateHasItsPatternAndAnErrorWins) {
  const std::vector<std::pair<RecorderState, LedState>> want = {
      {RecorderState::Idle, LedState::Idle},
      {RecorderState::Recording, LedState::Recording},
      {RecorderState::Processing, LedState::Processing},
      {RecorderState::Uploading, LedState::Uploading},
  };
  for (const auto& [state, led] : want) {
    EXPECT_EQ(led_state(state, false), led) << to_string(state);
    EXPECT_EQ(led_state(state, true), LedState::Error) << to_string(state);
  }
  // From what the daemon sees: a take open beats background work.
  EXPECT_EQ(led_state(recorder_state(true, 2, 5), false), LedState::Recording);
  EXPECT_EQ(led_state(recorder_state(false, 0, 5), false), LedState::Uploading);
}
