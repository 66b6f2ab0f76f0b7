// SPDX-License-Identifier: MIT
// The back-end registry: which back ends are listed, how an unknown or
// missing one is reported, that each reads its own options table with
// file:line: key errors, and that replay sources share one clock.
#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>

#include "common/toml_reader.hpp"
#include "drivers/registry.hpp"
#include "drivers/replay/replay_backend.hpp"
#include "drivers/v4l2/v4l2_options.hpp"
#include "tests/support/config_errors.hpp"

using namespace wandrec::drivers;
namespace fs = std::filesystem;

namespace {

// Reads `text` (a [camera.<name>] or [buttons.<name>] table) with back end
// `b` as the daemon's config does.
template <class Product>
std::any read_with(const Backend<Product>& b, const std::string& text, const fs::path& base) {
  const auto t = wandrec::parse_toml_text(text, "r.toml");
  wandrec::TomlReader root(t, "r.toml");
  const auto dot = b.table.find('.');
  auto kind = root.table(b.table.substr(0, dot));
  auto own = kind->table(b.table.substr(dot + 1));
  return b.read_options(*own, OptionContext{base});
}

std::string what_of(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(Registry, ListsEveryBackEndOfEachKindInOrder) {
  const Registry& r = registry();
  EXPECT_EQ(backend_names(r.cameras, false),
            (std::vector<std::string>{"replay", "v4l2", "libcamera"}));
  EXPECT_EQ(backend_names(r.buttons, false),
            (std::vector<std::string>{"replay", "gpio", "serial"}));
  EXPECT_EQ(backend_names(r.status_leds, false), (std::vector<std::string>{"gpio"}));
  // Replay, V4L2 and the serial link need no optional library.
  EXPECT_TRUE(find_backend(r.cameras, "replay")->built_in());
  EXPECT_TRUE(find_backend(r.cameras, "v4l2")->built_in());
  EXPECT_TRUE(find_backend(r.buttons, "serial")->built_in());
  EXPECT_EQ(find_backend(r.cameras, "v4l2")->table, "camera.v4l2");
  EXPECT_EQ(find_backend(r.buttons, "serial")->table, "serial");
  EXPECT_EQ(find_backend(r.cameras, "usb"), nullptr);
}

TEST(Registry, BuiltInNamesLeaveOutBackEndsWithoutAFactory) {
  std::vector<CameraBackend> list(3);
  list[0].name = "a";
  list[1].name = "b";
  list[2].name = "c";
  list[0].make =
      list[2].make = [](const std::any&, SourceContext&) { return std::unique_ptr<FrameSource>(); };
  EXPECT_EQ(backend_names(list, false), (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(backend_names(list, true), (std::vector<std::string>{"a", "c"}));
}

TEST(Registry, UnknownNameIsAnErrorNamingKeyAndValue) {
  SourceContext ctx;
  EXPECT_EQ(what_of([&] { make_camera({"usb", {}}, ctx); }), "camera.source \"usb\" is unknown");
  EXPECT_EQ(what_of([&] {
              make_buttons({"knob", {}}, ctx);
            }),
            "buttons.source \"knob\" is unknown");
  EXPECT_EQ(make_status_led({}), nullptr);  // no [led] table: no LED
}

TEST(Registry, OptionParserErrorsNameFileLineAndKey) {
  const CameraBackend& v4l2 = *find_backend(registry().cameras, "v4l2");
  const auto o = read_with(v4l2, "[camera.v4l2]\nwidth = 320\nheight = 240\n", "/");
  EXPECT_EQ(std::any_cast<const V4l2Options&>(o).width, 320);
  EXPECT_EQ(v4l2.describe(o), "/dev/video0 320x240 @ 30 fps");
  EXPECT_EQ(
      wandrec::test::config_error_of([&] { read_with(v4l2, "[camera.v4l2]\nwidth = 4\n", "/"); }),
      "r.toml:2:9: camera.v4l2.width: must be 16..8192 (got 4)");
  const CameraBackend& replay = *find_backend(registry().cameras, "replay");
  EXPECT_EQ(wandrec::test::config_error_of(
                [&] { read_with(replay, "[camera.replay]\ndir = \"f\"\npace = \"slow\"\n", "/"); }),
            "r.toml:3:8: camera.replay.pace: expected \"realtime\" or \"fast\", got \"slow\"");
  EXPECT_EQ(wandrec::test::config_error_of(
                [&] { read_with(replay, "[camera.replay]\npace = \"fast\"\n", "/"); }),
            "r.toml:1:1: camera.replay: missing key \"dir\"");
}

TEST(Registry, ReplaySourcesShareOneClockAndFastPaceIsLossless) {
  const fs::path data = fs::path(WANDREC_SOURCE_DIR) / "data/replay";
  const CameraBackend& cam = *find_backend(registry().cameras, "replay");
  const ButtonBackend& btn = *find_backend(registry().buttons, "replay");
  const auto cam_opts =
      read_with(cam, "[camera.replay]\ndir = \"crescent\"\npace = \"fast\"\n", data);
  const auto btn_opts = read_with(btn, "[buttons.replay]\nfile = \"crescent/events.csv\"\n", data);
  EXPECT_EQ(std::any_cast<const ReplayCameraOptions&>(cam_opts).dir, data / "crescent");
  EXPECT_EQ(cam.describe(cam_opts), (data / "crescent").string() + " (fast)");
  SourceContext ctx;
  auto frames = make_camera({"replay", cam_opts}, ctx);
  ASSERT_NE(ctx.clock, nullptr);
  EXPECT_EQ(ctx.clock->pace(), ReplayPace::Fast);
  EXPECT_TRUE(ctx.lossless);
  const auto clock = ctx.clock;
  auto events = make_buttons({"replay", btn_opts}, ctx);
  EXPECT_EQ(ctx.clock, clock);  // the button source uses the camera's clock
  EXPECT_NE(frames->describe().find("crescent"), std::string::npos) << frames->describe();

  SourceContext realtime;  // buttons alone: a real-time clock, not lossless
  auto alone = make_buttons({"replay", btn_opts}, realtime);
  EXPECT_EQ(realtime.clock->pace(), ReplayPace::Realtime);
  EXPECT_FALSE(realtime.lossless);
}
