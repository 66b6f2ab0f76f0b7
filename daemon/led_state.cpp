// SPDX-License-Identifier: MIT
#include "daemon/led_state.hpp"

namespace wandrec::daemon {

drivers::LedState led_state(RecorderState state, bool recorder_error) {
  if (recorder_error) return drivers::LedState::Error;
  switch (state) {
    case RecorderState::Idle: return drivers::LedState::Idle;
    case RecorderState::Recording: return drivers::LedState::Recording;
    case RecorderState::Processing: return drivers::LedState::Processing;
    case RecorderState::Uploading: return drivers::LedState::Uploading;
  }
  return drivers::LedState::Error;
}

}  // namespace wandrec::daemon
