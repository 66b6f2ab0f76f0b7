// SPDX-License-Identifier: MIT
// The daemon's config: the shipped file, defaults, and errors that name
// file:line:column and the full key.
#include <gtest/gtest.h>
#include <unistd.h>

#include "daemon/config.hpp"
#include "daemon/net/protocol.hpp"
#include "drivers/gpio/gpio_options.hpp"
#include "drivers/registry.hpp"
#include "drivers/replay/replay_backend.hpp"
#include "drivers/v4l2/v4l2_options.hpp"
#include "tests/support/config_errors.hpp"
#include "tests/support/skip.hpp"

using namespace wandrec::daemon;
namespace fs = std::filesystem;

namespace {
const std::string kMinimal = R"([camera]
source = "replay"
[camera.replay]
dir = "frames"
[tracker]
cube = "cube.toml"
camera = "/etc/cam.toml"
[buttons]
source = "replay"
[buttons.replay]
file = "events.csv"
)";

std::string error_of(const std::string& text) {
  return wandrec::test::config_error_of([&] { parse_config(text, "w.toml", "/base"); });
}
}  // namespace

TEST(DaemonConfig, ShippedFileIsValid) {
  const auto c = load_config(fs::path(WANDREC_SOURCE_DIR) / "config/wandrec.toml");
  EXPECT_EQ(c.spool_dir, "/var/lib/wandrec");
  EXPECT_EQ(c.control_group, "wandrec");
  EXPECT_EQ(c.camera_source.name, "v4l2");
  EXPECT_EQ(c.camera_source.options_as<wandrec::drivers::V4l2Options>().device, "/dev/video0");
  EXPECT_EQ(c.cube_file, fs::path(WANDREC_SOURCE_DIR) / "config/cube-50mm.toml");
  EXPECT_TRUE(fs::exists(c.cube_file));
  EXPECT_TRUE(fs::exists(c.camera_file));
  EXPECT_EQ(c.buttons_source.name, "gpio");
  EXPECT_EQ(c.buttons_source.options_as<std::vector<wandrec::drivers::GpioButtonOptions>>().size(),
            3u);
  EXPECT_EQ(c.pipeline.method, wandrec::pipeline::Method::Auto);
  EXPECT_DOUBLE_EQ(c.pipeline.rd_mm_s, 3000.0);
  EXPECT_DOUBLE_EQ(c.pipeline.tolerance_mm, 0.5);
  EXPECT_DOUBLE_EQ(c.pipeline.angle_tolerance_deg, 0.5);
  EXPECT_EQ(c.server.port, 7450);
  EXPECT_EQ(c.journal_sync.count(), 100);
}

TEST(DaemonConfig, DefaultsAndRelativePaths) {
  const auto c = parse_config(kMinimal, "w.toml", "/base");
  const auto& replay = c.camera_source.options_as<wandrec::drivers::ReplayCameraOptions>();
  EXPECT_EQ(replay.dir, "/base/frames");
  EXPECT_EQ(replay.pace, wandrec::drivers::ReplayPace::Realtime);
  EXPECT_EQ(c.cube_file, "/base/cube.toml");
  EXPECT_EQ(c.camera_file, "/etc/cam.toml");
  EXPECT_EQ(c.buttons_source.options_as<wandrec::drivers::ReplayButtonOptions>().file,
            "/base/events.csv");
  EXPECT_EQ(c.spool_dir, "/var/lib/wandrec");
  EXPECT_EQ(c.buttons.record, "record");
  EXPECT_EQ(c.buttons.long_press_ns, 800'000'000);
  EXPECT_TRUE(c.server.enabled);
  EXPECT_EQ(c.server.host, "127.0.0.1");
  EXPECT_EQ(c.server.port, 7450);
  ASSERT_EQ(c.formats.size(), 2u);
  EXPECT_EQ(c.formats[0], wandrec::emit::Format::Mrs);
  EXPECT_EQ(c.formats[1], wandrec::emit::Format::Gltf);
  // The pipeline's own defaults, the same as `wandrec process` without flags.
  EXPECT_DOUBLE_EQ(c.pipeline.rd_mm_s, wandrec::pipeline::Params{}.rd_mm_s);
  EXPECT_DOUBLE_EQ(c.pipeline.tolerance_mm, 0.5);
  EXPECT_TRUE(c.status_led.name.empty());
  EXPECT_EQ(c.playback.start, 0.0);
  EXPECT_EQ(c.playback.time_scale, 1.0);
  EXPECT_FALSE(c.playback.loop);
}

TEST(DaemonConfig, EmitCallSettings) {
  const auto c = parse_config(
      kMinimal + "[emit]\ncall_start = -2.25\ncall_scale = 3\ncall_repeat = \"loop\"\n", "w.toml",
      "/base");
  EXPECT_EQ(c.playback.start, -2.25);
  EXPECT_EQ(c.playback.time_scale, 3.0);
  EXPECT_TRUE(c.playback.loop);
  EXPECT_FALSE(
      parse_config(kMinimal + "[emit]\ncall_repeat = \"once\"\n", "w.toml", "/base").playback.loop);
}

// The output choices of `wandrec process` (--frame, --gltf-sampling,
// --gltf-mesh, --bvh-rate) as [emit] keys, and their defaults.
TEST(DaemonConfig, EmitOutputChoices) {
  const auto d = parse_config(kMinimal, "w.toml", "/base");
  EXPECT_FALSE(d.frame.has_value());  // from the camera file
  EXPECT_TRUE(d.gltf_sampling.cubic());
  EXPECT_TRUE(d.gltf_mesh);
  EXPECT_EQ(d.bvh_rate_hz, 60.0);
  const auto c = parse_config(kMinimal +
                                  "[emit]\nframe = \"world\"\ngltf_sampling = \"linear:120\"\n"
                                  "gltf_mesh = false\nbvh_rate = 30\n",
                              "w.toml", "/base");
  ASSERT_TRUE(c.frame.has_value());
  EXPECT_EQ(*c.frame, wandrec::emit::Frame::World);
  EXPECT_EQ(c.gltf_sampling.rate_hz, 120.0);
  EXPECT_FALSE(c.gltf_mesh);
  EXPECT_EQ(c.bvh_rate_hz, 30.0);
  EXPECT_EQ(*parse_config(kMinimal + "[emit]\nframe = \"camera\"\n", "w.toml", "/base").frame,
            wandrec::emit::Frame::Camera);
  // The key against the camera file: absent follows it, a contradiction
  // names the config file and the key.
  EXPECT_EQ(emit_frame(d, true), wandrec::emit::Frame::World);
  EXPECT_EQ(emit_frame(d, false), wandrec::emit::Frame::Camera);
  EXPECT_EQ(emit_frame(c, true), wandrec::emit::Frame::World);
  try {
    (void)emit_frame(c, false);
    ADD_FAILURE() << "frame = world accepted with a camera frame camera file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("w.toml: emit.frame: \"world\" but the camera file"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("has no [world_from_camera]"), std::string::npos);
  }
}

TEST(DaemonConfig, ServerTlsFilesResolveAndPlaintextStaysOnLoopback) {
  const auto d = parse_config(kMinimal, "w.toml", "/base");
  EXPECT_EQ(d.server.tls.ca_file, "/etc/wandrec/pki/ca.crt");
  EXPECT_EQ(d.server.tls.cert_file, "/etc/wandrec/pki/wand.crt");
  EXPECT_EQ(d.server.tls.key_file, "/etc/wandrec/pki/wand.key");
  EXPECT_FALSE(d.server.tls.insecure_plaintext);
  const auto c = parse_config(kMinimal +
                                  "[server]\nca_file = \"pki/ca.crt\"\n"
                                  "cert_file = \"pki/w.crt\"\nkey_file = \"/k/w.key\"\n",
                              "w.toml", "/base");
  EXPECT_EQ(c.server.tls.ca_file, "/base/pki/ca.crt");
  EXPECT_EQ(c.server.tls.cert_file, "/base/pki/w.crt");
  EXPECT_EQ(c.server.tls.key_file, "/k/w.key");
  EXPECT_TRUE(parse_config(kMinimal + "[server]\ninsecure_plaintext = true\n", "w.toml", "/base")
                  .server.tls.insecure_plaintext);
  EXPECT_EQ(error_of(kMinimal + "[server]\nhost = \"192.0.2.7\"\ninsecure_plaintext = true\n"),
            "w.toml:14:22: server.insecure_plaintext: is allowed only for a loopback host, not "
            "\"192.0.2.7\"");
}

TEST(DaemonConfig, ServerClientNamesThePlaintextWandAndDefaultsToTheHostName) {
  char host[256] = {};
  ASSERT_EQ(::gethostname(host, sizeof host - 1), 0);
  const std::string expected = wandrec::net::check_session_id(host) ? "wand" : host;
  EXPECT_EQ(parse_config(kMinimal, "w.toml", "/base").server.client, expected);
  EXPECT_EQ(parse_config(kMinimal + "[server]\nport = 7451\n", "w.toml", "/base").server.client,
            expected);
  EXPECT_EQ(
      parse_config(kMinimal + "[server]\nclient = \"wand-07\"\n", "w.toml", "/base").server.client,
      "wand-07");
  const std::vector<std::string> bad_names = {"\"a/b\"", "\"\"",
                                              "\"" + std::string(65, 'a') + "\""};
  for (const std::string& bad : bad_names) {
    const std::string e = error_of(kMinimal + "[server]\nclient = " + bad + "\n");
    EXPECT_EQ(e.rfind("w.toml:13:10: server.client: ", 0), 0u) << e;
  }
}

TEST(DaemonConfig, MqttTableTurnsTheLiveStreamOnAndBadValuesNameTheKey) {
  EXPECT_FALSE(parse_config(kMinimal, "w.toml", "/base").mqtt.has_value());
  const auto c =
      parse_config(kMinimal +
                       "[mqtt]\nhost = \"broker.lan\"\nport = 8883\nclient = \"wand-07\"\n"
                       "rate_hz = 30\nca_file = \"pki/mqtt-ca.crt\"\n"
                       "username = \"wand-07\"\npassword_file = \"/etc/p\"\n",
                   "w.toml", "/base");
  ASSERT_TRUE(c.mqtt.has_value());
  EXPECT_EQ(c.mqtt->broker.host, "broker.lan");
  EXPECT_EQ(c.mqtt->broker.port, 8883);
  EXPECT_EQ(c.mqtt->client, "wand-07");
  EXPECT_EQ(c.mqtt->rate_hz, 30);
  EXPECT_EQ(c.mqtt->broker.ca_file, "/base/pki/mqtt-ca.crt");
  EXPECT_EQ(c.mqtt->broker.username, "wand-07");
  EXPECT_EQ(c.mqtt->password_file, "/etc/p");
  const auto d = parse_config(kMinimal + "[mqtt]\nhost = \"127.0.0.1\"\n", "w.toml", "/base");
  EXPECT_EQ(d.mqtt->broker.port, 1883);
  EXPECT_EQ(d.mqtt->rate_hz, 60);
  EXPECT_TRUE(d.mqtt->broker.ca_file.empty());
  EXPECT_FALSE(d.mqtt->client.empty());  // the host name
  EXPECT_NE(error_of(kMinimal + "[mqtt]\nport = 1883\n").find("mqtt.host: is required"),
            std::string::npos);
  EXPECT_EQ(error_of(kMinimal + "[mqtt]\nhost = \"b\"\nrate_hz = 61\n"),
            "w.toml:14:11: mqtt.rate_hz: must be in [1, 60] (got 61.000000)");
  EXPECT_NE(error_of(kMinimal + "[mqtt]\nhost = \"b\"\nclient = \"a/b\"\n")
                .find("w.toml:14:10: mqtt.client"),
            std::string::npos);
  EXPECT_NE(error_of(kMinimal + "[mqtt]\nhost = \"b\"\ncert_file = \"c\"\n").find("mqtt.cert_file"),
            std::string::npos);
  EXPECT_NE(error_of(kMinimal + "[mqtt]\nhost = \"b\"\npassword_file = \"p\"\n")
                .find("mqtt.password_file: needs username"),
            std::string::npos);
  EXPECT_NE(error_of(kMinimal + "[mqtt]\nhost = \"b\"\nqos = 1\n").find("mqtt.qos: unknown key"),
            std::string::npos);
}

TEST(DaemonConfig, TrackerRegionSearchDefaultsOnAndIsChecked) {
  const auto c = parse_config(kMinimal, "w.toml", "/base");
  EXPECT_TRUE(c.detector.roi);
  EXPECT_EQ(c.detector.roi_full_frame_every, 30);
  EXPECT_DOUBLE_EQ(c.detector.roi_tag_px, 24.0);
  const auto off = parse_config(
      kMinimal + "[tracker.detector]\nroi = false\nroi_full_frame_every = 1\nroi_tag_px = 40\n",
      "w.toml", "/base");
  EXPECT_FALSE(off.detector.roi);
  EXPECT_EQ(off.detector.roi_full_frame_every, 1);
  EXPECT_DOUBLE_EQ(off.detector.roi_tag_px, 40.0);
  EXPECT_EQ(error_of(kMinimal + "[tracker.detector]\nroi_full_frame_every = 0\n"),
            "w.toml:13:24: tracker.detector.roi_full_frame_every: must be 1..100000 frames");
  EXPECT_EQ(error_of(kMinimal + "[tracker.detector]\nroi_tag_px = 4.0\n"),
            "w.toml:13:14: tracker.detector.roi_tag_px: must be 8..200 px");
  EXPECT_EQ(error_of(kMinimal + "[tracker.detector]\nroi = 1\n")
                .rfind("w.toml:13:7: tracker.detector.roi", 0),
            0u);
}

TEST(DaemonConfig, MotionPriorDefaultsOnAndIsABoolean) {
  EXPECT_TRUE(parse_config(kMinimal, "w.toml", "/base").detector.motion_prior);
  EXPECT_FALSE(
      parse_config(kMinimal + "[tracker.detector]\nmotion_prior = false\n", "w.toml", "/base")
          .detector.motion_prior);
  EXPECT_EQ(error_of(kMinimal + "[tracker.detector]\nmotion_prior = \"yes\"\n")
                .rfind("w.toml:13:16: tracker.detector.motion_prior", 0),
            0u)
      << error_of(kMinimal + "[tracker.detector]\nmotion_prior = \"yes\"\n");
}

TEST(DaemonConfig, UnknownKeysNameFileLineAndKey) {
  EXPECT_EQ(error_of(kMinimal + "[extra]\n"), "w.toml:12:2: extra: unknown key");
  const std::string typo = std::string(kMinimal).insert(kMinimal.find("[tracker]"), "paec = 1\n");
  EXPECT_EQ(error_of(typo).rfind("w.toml:5:1: camera.replay.paec", 0), 0u) << error_of(typo);
}

TEST(DaemonConfig, BadValuesNameFileLineAndKey) {
  EXPECT_EQ(error_of("[daemon]\njournal_sync_ms = 500\n" + kMinimal),
            "w.toml:2:19: daemon.journal_sync_ms: must be in [1, 100] (got 500)");
  EXPECT_EQ(error_of(kMinimal + "[server]\nport = 0\n"),
            "w.toml:13:8: server.port: must be in [1, 65535] (got 0)");
  EXPECT_EQ(error_of(kMinimal + "[server]\nport = \"80\"\n").rfind("w.toml:13:8: server.port", 0),
            0u);
  const std::string usb = std::string(kMinimal).replace(kMinimal.find("\"replay\""), 8, "\"usb\"");
  EXPECT_EQ(error_of(usb),
            "w.toml:2:10: camera.source: unknown value \"usb\" (known: replay, v4l2, libcamera)");
  const std::string pace = kMinimal + "";
  EXPECT_NE(error_of(std::string(kMinimal).insert(kMinimal.find("[tracker]"), "pace = \"slow\"\n"))
                .find("w.toml:5:8: camera.replay.pace: expected \"realtime\" or \"fast\""),
            std::string::npos);
  EXPECT_NE(
      error_of(kMinimal + "[emit]\nformats = \"mrs,pdf\"\n").find("w.toml:13:11: emit.formats"),
      std::string::npos);
  EXPECT_NE(error_of(kMinimal + "[emit]\nname = \"../x\"\n").find("w.toml:13:8: emit.name"),
            std::string::npos);
  EXPECT_EQ(error_of(kMinimal + "[emit]\ncall_scale = 0\n"),
            "w.toml:13:14: emit.call_scale: must be finite and > 0 (got 0)");
  EXPECT_EQ(error_of(kMinimal + "[emit]\ncall_scale = -inf\n"),
            "w.toml:13:14: emit.call_scale: must be finite and > 0 (got -inf)");
  EXPECT_EQ(error_of(kMinimal + "[emit]\nname = \"t\"\ncall_start = nan\n"),
            "w.toml:14:14: emit.call_start: must be a finite number of seconds");
  EXPECT_EQ(error_of(kMinimal + "[emit]\ncall_repeat = \"twice\"\n"),
            "w.toml:13:15: emit.call_repeat: must be \"once\" or \"loop\" (got \"twice\")");
  EXPECT_EQ(error_of(kMinimal + "[emit]\ncall_repeat = true\n")
                .rfind("w.toml:13:15: emit.call_repeat", 0),
            0u);
  EXPECT_EQ(error_of(kMinimal + "[emit]\nframe = \"yup\"\n"),
            "w.toml:13:9: emit.frame: unknown frame 'yup' (valid: camera, world)");
  EXPECT_EQ(error_of(kMinimal + "[emit]\ngltf_sampling = \"linear:0\"\n")
                .rfind("w.toml:13:17: emit.gltf_sampling: ", 0),
            0u);
  EXPECT_EQ(error_of(kMinimal + "[emit]\ngltf_sampling = \"bezier\"\n")
                .rfind("w.toml:13:17: emit.gltf_sampling: ", 0),
            0u);
  EXPECT_EQ(
      error_of(kMinimal + "[emit]\ngltf_mesh = \"on\"\n").rfind("w.toml:13:13: emit.gltf_mesh", 0),
      0u);
  EXPECT_EQ(error_of(kMinimal + "[emit]\nbvh_rate = 0\n"),
            "w.toml:13:12: emit.bvh_rate: must be in 1..10000 Hz (got 0)");
  EXPECT_EQ(error_of(kMinimal + "[emit]\nbvh_rate = nan\n"),
            "w.toml:13:12: emit.bvh_rate: must be in 1..10000 Hz (got nan)");
  EXPECT_NE(error_of(kMinimal + "[pipeline]\nrd = -1.0\n").find("w.toml:13:6: pipeline.rd"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(kMinimal).insert(kMinimal.find("[buttons.replay]"),
                                                  "mark = \"record\"\n"))
                .find("buttons: record, cancel and mark must be different buttons"),
            std::string::npos);
  EXPECT_NE(error_of(kMinimal + "[daemon]\nlog_level = \"loud\"\n").find("daemon.log_level"),
            std::string::npos);
}

TEST(DaemonConfig, MissingTablesAndSyntax) {
  EXPECT_EQ(error_of("[camera]\nsource = \"replay\"\n"),
            "w.toml:1:1: camera: camera.source = \"replay\" needs a [camera.replay] table");
  const std::string serial =
      std::string(kMinimal).replace(kMinimal.rfind("\"replay\""), 8, "\"serial\"");
  EXPECT_EQ(error_of(serial),
            "w.toml:8:1: buttons: buttons.source = \"serial\" needs a [serial] table");
  EXPECT_NE(error_of("x = [\n").find("w.toml:"), std::string::npos);
  const std::string no_tracker = std::string(kMinimal).erase(
      kMinimal.find("[tracker]"), kMinimal.find("[buttons]") - kMinimal.find("[tracker]"));
  EXPECT_NE(error_of(no_tracker).find("missing table [tracker]"), std::string::npos);
  EXPECT_THROW(load_config("/nonexistent/wandrec.toml"), wandrec::InputError);
}

TEST(DaemonConfig, TablesOfOtherSourcesAreCheckedAndLedIsRead) {
  // A [camera.v4l2] table is read even while the replay source is chosen.
  EXPECT_EQ(error_of(kMinimal + "[camera.v4l2]\nfps = 5000\n"),
            "w.toml:13:7: camera.v4l2.fps: must be 0..1000 (got 5000)");
  if (!wandrec::drivers::find_backend(wandrec::drivers::registry().status_leds, "gpio")
           ->built_in()) {
    WANDREC_SKIP_UNLESS_CI(std::string("built without GPIO (libgpiod)"));
  }
  const auto c = parse_config(kMinimal + "[led]\nline = 27\n", "w.toml", "/base");
  EXPECT_EQ(c.status_led.name, "gpio");
  EXPECT_EQ(c.status_led.options_as<wandrec::drivers::GpioLedOptions>().line, 27);
}
