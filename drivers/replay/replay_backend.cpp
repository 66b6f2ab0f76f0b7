// SPDX-License-Identifier: MIT
#include "drivers/replay/replay_backend.hpp"

#include "common/toml_reader.hpp"
#include "drivers/replay/replay_event_source.hpp"
#include "drivers/replay/replay_frame_source.hpp"

namespace wandrec::drivers {
namespace {

std::shared_ptr<ReplayClock> shared_clock(SourceContext& ctx, ReplayPace pace) {
  if (!ctx.clock) ctx.clock = std::make_shared<ReplayClock>(pace);
  return ctx.clock;
}

ReplayCameraOptions read_camera(TomlReader& r, const OptionContext& ctx) {
  ReplayCameraOptions o;
  o.dir = ctx.path(r, "dir");
  const std::string pace = r.get("pace", "realtime");
  if (pace == "realtime") {
    o.pace = ReplayPace::Realtime;
  } else if (pace == "fast") {
    o.pace = ReplayPace::Fast;
  } else {
    r.fail("pace", "expected \"realtime\" or \"fast\", got \"" + pace + "\"");
  }
  r.finish();
  return o;
}

}  // namespace

CameraBackend replay_camera_backend() {
  return typed_backend<FrameSource, ReplayCameraOptions>(
      "replay", "camera.replay", read_camera,
      [](const ReplayCameraOptions& o, SourceContext& ctx) -> std::unique_ptr<FrameSource> {
        if (o.pace == ReplayPace::Fast) ctx.lossless = true;
        return std::make_unique<ReplayFrameSource>(ReplayFrameOptions{o.dir},
                                                   shared_clock(ctx, o.pace));
      },
      [](const ReplayCameraOptions& o) {
        return o.dir.string() + (o.pace == ReplayPace::Fast ? " (fast)" : " (real time)");
      });
}

ButtonBackend replay_button_backend() {
  return typed_backend<EventSource, ReplayButtonOptions>(
      "replay", "buttons.replay",
      [](TomlReader& r, const OptionContext& ctx) {
        ReplayButtonOptions o{ctx.path(r, "file")};
        r.finish();
        return o;
      },
      [](const ReplayButtonOptions& o, SourceContext& ctx) -> std::unique_ptr<EventSource> {
        return std::make_unique<ReplayEventSource>(o.file, shared_clock(ctx, ReplayPace::Realtime));
      },
      [](const ReplayButtonOptions& o) { return o.file.string(); });
}

}  // namespace wandrec::drivers
