// SPDX-License-Identifier: MIT
// The JSON output against its JSON Schema (docs/wandrec-motion.schema.json,
// draft 2020-12) in a real validator, python3-jsonschema: every test case
// as emitted, and the file of a `wandrec process --emit json` run, are
// valid; files broken in the ways a writer bug would break them are not.
#include <gtest/gtest.h>

#include <functional>
#include <nlohmann/json.hpp>

#include "cases.hpp"
#include "emit/emit.hpp"
#include "helpers.hpp"
#include "tests/support/skip.hpp"

namespace wandrec::emit::testing {
namespace {

const std::string kSchema = std::string(WANDREC_SOURCE_DIR) + "/docs/wandrec-motion.schema.json";

CommandResult validate(const std::vector<std::filesystem::path>& files) {
  std::string cmd =
      shell_quote(WANDREC_PYTHON3) + " " +
      shell_quote(std::string(WANDREC_SOURCE_DIR) + "/tests/emit/validate_schema.py") + " " +
      shell_quote(kSchema);
  for (const auto& f : files) cmd += " " + shell_quote(f.string());
  return run_command(cmd);
}

bool have_validator() {
  return std::string(WANDREC_PYTHON3).size() > 0 && validate({}).status == 0;
}

TEST(EmitSchema, EmittedJsonIsValid) {
  if (!have_validator()) WANDREC_SKIP_UNLESS_CI("python3 with jsonschema (python3-jsonschema)");
  const auto dir = scratch_dir("valid");
  std::vector<std::filesystem::path> files;
  std::size_t keyframes = 0, split = 0;
  for (auto in : all_cases()) {
    in.playback = {-1.5, 2.0, true};
    files.push_back(emit_files(in, {Format::Json}, dir).at(0));
    in.frame = Frame::World;
    in.name += "-world";
    files.push_back(emit_files(in, {Format::Json}, dir).at(0));
    keyframes += in.keyframes.size();
    for (const auto& k : in.keyframes) split += k.v_in.has_value();
  }
  EXPECT_GT(split, 0u);  // v_in present on some keyframes
  // The CLI's file, from a pipeline run.
  std::string csv = "t,x,y,z\n";
  for (int i = 0; i < 60; ++i) {
    csv += std::to_string(i / 30.0) + "," + std::to_string(40.0 * i / 30.0) + ",0," +
           std::to_string(0.5 * i) + "\n";
  }
  write_text(dir / "line.csv", csv);
  const auto r = run_command(wandrec::test::program_command("tools/wandrec") + " process --in " +
                             shell_quote((dir / "line.csv").string()) + " --out " +
                             shell_quote((dir / "cli").string()) + " --emit json --name line");
  ASSERT_EQ(r.status, 0) << r.out;
  files.push_back(dir / "cli" / "line.json");
  const auto v = validate(files);
  EXPECT_EQ(v.status, 0) << v.out;
  std::printf("schema: %zu files valid (%zu keyframes, %zu with v_in)\n", files.size(), keyframes,
              split);
}

TEST(EmitSchema, BrokenFilesAreInvalid) {
  if (!have_validator()) WANDREC_SKIP_UNLESS_CI("python3 with jsonschema (python3-jsonschema)");
  const auto dir = scratch_dir("invalid");
  const auto good = nlohmann::json::parse(render_json(bounce_case()));
  const std::vector<std::pair<std::string, std::function<void(nlohmann::json&)>>> breaks = {
      {"quaternion of three", [](auto& j) { j["keyframes"][1]["q"].erase(3); }},
      {"no curve", [](auto& j) { j.erase("curve"); }},
      {"scale 0", [](auto& j) { j["call"]["scale"] = 0; }},
      {"time as text", [](auto& j) { j["curve"]["samples"][2]["t"] = "0.02"; }},
      {"unknown reason", [](auto& j) { j["keyframes"][0]["reason"] = "manual"; }},
      {"no keyframes", [](auto& j) { j["keyframes"] = nlohmann::json::array(); }},
      {"extra member", [](auto& j) { j["keyframes"][0]["w"] = 1; }},
      {"path in name", [](auto& j) { j["name"] = "../x"; }},
      {"metres", [](auto& j) { j["units"]["length"] = "m"; }},
      {"no axes", [](auto& j) { j.erase("axes"); }},
      {"camera frame with z up", [](auto& j) { j["axes"]["z"] = "up"; }},
      {"unknown frame", [](auto& j) { j["axes"]["frame"] = "yup"; }},
  };
  for (std::size_t i = 0; i < breaks.size(); ++i) {
    auto j = good;
    breaks[i].second(j);
    const auto path = dir / ("broken" + std::to_string(i) + ".json");
    write_text(path, j.dump(1));
    const auto v = validate({path});
    EXPECT_EQ(v.status, 1) << breaks[i].first << ": " << v.out;
    EXPECT_NE(v.out.find("invalid"), std::string::npos) << breaks[i].first << ": " << v.out;
  }
  // The unbroken file passes the same way (the breaks are what fails).
  write_text(dir / "good.json", good.dump(1));
  EXPECT_EQ(validate({dir / "good.json"}).status, 0);
}

// The JSON, Lua, JS and mrs outputs state the frame they were given.
TEST(EmitSchema, EveryOutputStatesItsAxes) {
  for (Frame f : {Frame::Camera, Frame::World}) {
    auto in = bounce_case();
    in.frame = f;
    const bool world = f == Frame::World;
    const auto j = nlohmann::json::parse(render_json(in));
    EXPECT_EQ(j["axes"]["frame"], world ? "world" : "camera");
    EXPECT_EQ(j["axes"]["z"], world ? "up" : "forward");
    EXPECT_EQ(j["axes"]["y"], world ? "horizontal" : "down");
    EXPECT_EQ(j["units"]["length"], "mm");
    const std::string lua =
        world ? R"(M.axes = { frame = "world", x = "horizontal", y = "horizontal", z = "up")"
              : R"(M.axes = { frame = "camera", x = "right", y = "down", z = "forward")";
    EXPECT_NE(render_lua(in).find(lua), std::string::npos) << render_lua(in);
    const std::string js =
        world ? R"(M.axes = { frame: "world", x: "horizontal", y: "horizontal", z: "up")"
              : R"(M.axes = { frame: "camera", x: "right", y: "down", z: "forward")";
    EXPECT_NE(render_js(in).find(js), std::string::npos);
    EXPECT_NE(render_cjs(in).find(js), std::string::npos);
    const std::string mrs = world ? "# axes: world frame, x horizontal, y horizontal, z up"
                                  : "# axes: camera frame, x right, y down, z forward";
    EXPECT_NE(render_mrs(in).find(mrs), std::string::npos) << render_mrs(in);
  }
}

}  // namespace
}  // namespace wandrec::emit::testing
