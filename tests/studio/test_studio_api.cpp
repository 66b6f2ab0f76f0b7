// SPDX-License-Identifier: MIT
// The studio's JSON API through real HTTP requests to a running server on
// loopback: takes, samples, process (numbers equal to pipeline::process with
// the same parameters), emit, push (to a real receiver), path confinement,
// the token.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <algorithm>
#include <asio.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "common/csv_reader.hpp"
#include "daemon/net/pki.hpp"
#include "daemon/net/receiver.hpp"
#include "pipeline/io/csv.hpp"
#include "pipeline/io/params_io.hpp"
#include "pipeline/orientation.hpp"
#include "pipeline/process.hpp"
#include "studio/api_json.hpp"
#include "studio/server.hpp"
#include "studio/takes.hpp"

// Last: <httplib.h> brings glibc's <resolv.h>, whose macro _res breaks Eigen.
#include <httplib.h>

namespace wandrec::studio {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

// A hand-held-like motion at 120 Hz: three sinusoid axes, noise, a few
// outliers, a turning orientation.
pipeline::Samples motion(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.6);
  pipeline::Samples s(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double t = i / 120.0;
    pipeline::Sample& x = s[static_cast<std::size_t>(i)];
    x.t = 10.0 + t;  // not starting at 0: results are relative to the first sample
    x.p = Eigen::Vector3d(120 * std::sin(1.3 * t), 80 * std::cos(0.9 * t), 40 * std::sin(2.1 * t)) +
          Eigen::Vector3d(noise(rng), noise(rng), noise(rng)) + Eigen::Vector3d(300, -50, 900);
    if (i % 157 == 100) x.p.x() += 90.0;  // an outlier
    x.q = pipeline::quaternion_from_euler(Eigen::Vector3d(0.3 * std::sin(t), 0.2 * t, 0.1));
  }
  return s;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct TempDir {
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "wandrec-studio-test-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp");
    path = fs::canonical(pattern);
  }
  ~TempDir() { fs::remove_all(path); }
  fs::path path;
};

// A spool with one session, a loose pose CSV, a secret beside the spool and
// a link from inside the spool to it.
struct Spool {
  TempDir tmp;
  fs::path root = tmp.path / "spool";
  pipeline::Samples samples;  // as the server reads them back from the file
  Spool() {
    fs::create_directories(root / "sessions/20261215-101010-abcd/out");
    pipeline::write_samples_csv(root / "sessions/20261215-101010-abcd/samples.csv",
                                motion(1200, 7));
    samples = pipeline::read_samples_csv(root / "sessions/20261215-101010-abcd/samples.csv");
    pipeline::write_samples_csv(root / "loose.csv", motion(300, 8));
    // pipeline outputs and exports are not takes
    pipeline::write_samples_csv(root / "sessions/20261215-101010-abcd/optimized.csv", samples);
    fs::create_directories(root / "loose.studio");
    pipeline::write_samples_csv(root / "loose.studio/reproduced.csv", samples);
    std::ofstream(tmp.path / "secret.csv") << "t,x,y,z\n0,1,2,3\n1,4,5,6\n# SECRET\n";
    fs::create_directories(tmp.path / "outside");
    pipeline::write_samples_csv(tmp.path / "outside/samples.csv", samples);
    fs::create_directory_symlink(tmp.path / "outside", root / "link");
    std::ofstream(root / "notes.txt") << "not a take\n";
  }
  std::string session() const { return "sessions/20261215-101010-abcd"; }
};

// Percent-encodes a query value.
std::string q(const std::string& v) {
  std::string out;
  for (unsigned char c : v) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out += static_cast<char>(c);
    } else {
      char buf[4];
      std::snprintf(buf, sizeof buf, "%%%02X", c);
      out += buf;
    }
  }
  return out;
}

ServerOptions on_loopback(ServerOptions o) {
  o.host = "127.0.0.1";
  o.port = 0;
  if (o.web_dir.empty()) o.web_dir = WANDREC_STUDIO_BUILD_WEB_DIR;
  return o;
}

int bound_port(Server& s) {
  s.bind();
  return s.port();
}

// A running studio server on 127.0.0.1 (any free port) for one test.
struct Running {
  Server server;
  std::thread thread;
  httplib::Client client;
  Running(const fs::path& path, ServerOptions o)
      : server(Takes(path), on_loopback(std::move(o))), client("127.0.0.1", bound_port(server)) {
    thread = std::thread([this] { server.run(); });
    client.set_read_timeout(60, 0);
    for (int i = 0; i < 200 && !client.Get("/api/takes"); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ~Running() {
    server.stop();
    thread.join();
  }
  json post(const std::string& path, const json& body, int want = 200) {
    auto r = client.Post(path, body.dump(), "application/json");
    EXPECT_TRUE(r) << path;
    if (!r) return {};
    EXPECT_EQ(r->status, want) << path << ": " << r->body;
    return json::parse(r->body);
  }
  json get(const std::string& path, int want = 200) {
    auto r = client.Get(path);
    EXPECT_TRUE(r) << path;
    if (!r) return {};
    EXPECT_EQ(r->status, want) << path << ": " << r->body;
    return json::parse(r->body);
  }
};

pipeline::Params tuned() {
  pipeline::Params p;
  p.rd_mm_s = 2000;
  p.rk_deg = 35;
  p.sections = {{0.0, 4.0, 5}, {4.0, 9.99, 7}};
  p.tolerance_mm = 0.8;
  p.inflection_tolerance_deg = 0.5;
  p.angle_tolerance_deg = 2.0;
  return p;
}

TEST(StudioTakes, ListsSessionsAndPoseCsvsButNotOutputsOrLinksOutside) {
  Spool s;
  Takes takes(s.root);
  std::vector<std::string> ids;
  for (const Take& t : takes.list()) ids.push_back(t.id);
  EXPECT_EQ(ids, (std::vector<std::string>{"loose.csv", s.session()}));
  const Take& session = takes.find(s.session());
  EXPECT_EQ(session.samples, s.root / s.session() / "samples.csv");
  EXPECT_EQ(session.export_dir, s.root / s.session() / "studio");
  EXPECT_EQ(session.session_id, "20261215-101010-abcd");
  EXPECT_EQ(takes.find("loose.csv").export_dir, s.root / "loose.studio");
}

TEST(StudioTakes, APoseCsvIsKnownByItsHeaderUnderTheCsvRules) {
  std::string pattern = (fs::temp_directory_path() / "wandrec-pose-XXXXXX").string();
  ASSERT_NE(::mkdtemp(pattern.data()), nullptr);
  const fs::path dir = pattern;
  auto is_pose = [&](const std::string& text) {
    std::ofstream(dir / "f.csv", std::ios::binary) << text;
    return is_pose_csv(dir / "f.csv");
  };
  EXPECT_TRUE(is_pose("t,x,y,z\n0,1,2,3\n"));
  EXPECT_TRUE(is_pose("# from the bench\n\n  \r\n qw, t ,x,y,z,qx\r\n"));
  EXPECT_TRUE(is_pose("\xEF\xBB\xBFt,x,y,z\n"));  // a byte-order mark
  EXPECT_FALSE(is_pose("t,x,y\n0,1,2\n"));
  EXPECT_FALSE(is_pose("t,x,y,z,x\n"));  // a column named twice
  EXPECT_FALSE(is_pose(std::string(CsvTable::kMaxLineBytes + 1, 't') + "\n"));
  EXPECT_FALSE(is_pose(""));
  EXPECT_FALSE(is_pose_csv(dir / "missing.csv"));
  fs::remove_all(dir);
}

TEST(StudioTakes, ASessionDirectoryOrAFileIsOneTake) {
  Spool s;
  Takes dir(s.root / s.session());
  ASSERT_EQ(dir.list().size(), 1u);
  EXPECT_EQ(dir.list()[0].id, ".");
  Takes file(s.root / "loose.csv");
  ASSERT_EQ(file.list().size(), 1u);
  EXPECT_EQ(file.list()[0].id, "loose.csv");
  EXPECT_EQ(file.root(), s.root);
  EXPECT_THROW(Takes(s.root / "notes.txt"), std::runtime_error);
  EXPECT_THROW(Takes(s.root / "missing"), std::runtime_error);
}

TEST(StudioTakes, ResolveRefusesEverythingOutsideTheRoot) {
  Spool s;
  Takes takes(s.root);
  EXPECT_THROW(takes.resolve("../secret.csv"), OutsideRoot);
  EXPECT_THROW(takes.resolve("sessions/../../secret.csv"), OutsideRoot);
  EXPECT_THROW(takes.resolve((s.tmp.path / "secret.csv").string()), OutsideRoot);
  EXPECT_THROW(takes.resolve("link/samples.csv"), OutsideRoot);
  EXPECT_THROW(takes.resolve(std::string("loose.csv\0x", 11)), OutsideRoot);
  EXPECT_EQ(takes.resolve("loose.csv"), s.root / "loose.csv");
  EXPECT_THROW(takes.find("notes.txt"), NoSuchTake);
}

TEST(StudioApi, TakesAndSamplesOverHttp) {
  Spool s;
  Running srv(s.root, {});
  const json takes = srv.get("/api/takes");
  ASSERT_EQ(takes["takes"].size(), 2u);
  EXPECT_EQ(takes["takes"][1]["id"], s.session());
  EXPECT_EQ(takes["push"], false);
  const json take = srv.get("/api/take?id=" + q(s.session()));
  const json& c = take["samples"];
  ASSERT_EQ(c["t"].size(), s.samples.size());
  for (std::size_t i = 0; i < s.samples.size(); i += 37) {
    EXPECT_NEAR(c["t"][i].get<double>(), s.samples[i].t - s.samples[0].t, 1e-6);
    EXPECT_NEAR(c["x"][i].get<double>(), s.samples[i].p.x(), 1e-4);
    EXPECT_NEAR(c["z"][i].get<double>(), s.samples[i].p.z(), 1e-4);
    EXPECT_NEAR(c["qy"][i].get<double>(), s.samples[i].q.y(), 1e-7);
  }
  // No report yet: the pipeline's defaults.
  EXPECT_EQ(take["parameters"], pipeline::params_to_json(pipeline::Params{}));
}

TEST(StudioApi, ProcessGivesTheNumbersOfPipelineProcess) {
  Spool s;
  Running srv(s.root, {});
  const pipeline::Params p = tuned();
  const json r = srv.post("/api/process",
                          {{"take", s.session()}, {"parameters", pipeline::params_to_json(p)}});
  const pipeline::Result want = pipeline::process(s.samples, p);
  ASSERT_GT(want.keyframes.size(), 10u);
  ASSERT_GT(want.outlier_indices.size(), 3u);

  EXPECT_EQ(r["metrics"]["keyframes"], want.metrics.keyframes);
  EXPECT_EQ(r["metrics"]["outliers_removed"], want.metrics.outliers_removed);
  EXPECT_EQ(r["metrics"]["kept_points"], want.metrics.kept_points);
  EXPECT_EQ(r["metrics"]["error_vs_optimized_mm"]["rms"].get<double>(),
            want.metrics.vs_optimized.position_mm.rms);
  EXPECT_EQ(r["metrics"]["error_vs_input_mm"]["max"].get<double>(),
            want.metrics.vs_input.position_mm.max);
  EXPECT_EQ(r["metrics"]["orientation_error_vs_input_deg"]["rms"].get<double>(),
            want.metrics.vs_input.orientation_deg.rms);
  EXPECT_EQ(r["outliers"].get<std::vector<std::size_t>>(), want.outlier_indices);
  EXPECT_EQ(r["parameters"], pipeline::params_to_json(p));

  // Keyframes exactly.
  const json& k = r["keyframes"];
  ASSERT_EQ(k["t"].size(), want.keyframes.size());
  for (std::size_t i = 0; i < want.keyframes.size(); ++i) {
    const pipeline::Keyframe& w = want.keyframes[i];
    EXPECT_EQ(k["t"][i].get<double>(), w.s.t);
    EXPECT_EQ(k["x"][i].get<double>(), w.s.p.x());
    EXPECT_EQ(k["vy"][i].get<double>(), w.s.v.y());
    EXPECT_EQ(k["qz"][i].get<double>(), w.s.q.z());
    EXPECT_EQ(k["index"][i].get<std::size_t>(), w.index);
    EXPECT_EQ(k["reason"][i].get<std::string>(), pipeline::to_string(w.reason));
  }
  // Dense columns to their written precision.
  ASSERT_EQ(r["reproduced"]["t"].size(), want.reproduced.size());
  ASSERT_EQ(r["optimized"]["t"].size(), want.optimized.size());
  for (std::size_t i = 0; i < want.reproduced.size(); ++i) {
    ASSERT_NEAR(r["reproduced"]["y"][i].get<double>(), want.reproduced[i].p.y(), 5e-5) << i;
    ASSERT_NEAR(r["reproduced"]["vz"][i].get<double>(), want.reproduced[i].v.z(), 5e-4) << i;
  }
  for (std::size_t i = 0; i < want.optimized.size(); ++i) {
    ASSERT_NEAR(r["optimized"]["x"][i].get<double>(), want.optimized[i].p.x(), 5e-5) << i;
    const Eigen::Vector3d e = pipeline::euler_from_quaternion(want.optimized[i].q) * 180 / M_PI;
    ASSERT_NEAR(r["optimized"]["ry"][i].get<double>(), e.y(), 5e-5) << i;
  }
  // The fitted sections, clipped to the data.
  ASSERT_EQ(r["sections"].size(), 2u);
  EXPECT_EQ(r["sections"][1]["start"].get<double>(), want.sections[1].section.start);
  EXPECT_EQ(r["sections"][1]["samples"].get<std::size_t>(), want.sections[1].count);
  EXPECT_GE(r["pipeline_ms"].get<double>(), 0.0);
}

// The dense columns' numbers: rounded to their decimals, without trailing
// zeros, -0 as 0, large values too; the text parses back to the rounded value.
TEST(StudioJson, DenseNumbersAreRoundedToTheirDecimals) {
  const std::vector<double> x = {1.5, -2.25,       12345.678949, -3.99996, -0.00004, 0.0,     -0.0,
                                 7.0, 1e13 + 0.25, -123.45674,   0.00016,  2.5e-5,   99.99996};
  pipeline::Samples s(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    s[i].t = 0.1 * static_cast<double>(i) + 1e-7;
    s[i].p = Eigen::Vector3d(x[i], -x[i], 0.0);
    s[i].q = Eigen::Quaterniond(std::sqrt(0.5), 0.0, 0.0, -std::sqrt(0.5));
  }
  const std::string text = samples_json(s);
  const std::string want_x =
      "\"x\":[1.5,-2.25,12345.6789,-4,0,0,0,7,10000000000000.25,-123.4567,0.0002,0,100]";
  EXPECT_NE(text.find(want_x), std::string::npos) << text;
  EXPECT_NE(text.find("\"t\":[0,0.1,0.2,0.3,"), std::string::npos) << text;
  EXPECT_NE(text.find("\"qw\":[0.7071068,"), std::string::npos) << text;
  EXPECT_NE(text.find("\"qz\":[-0.7071068,"), std::string::npos) << text;
  const json j = json::parse(text);
  for (std::size_t i = 0; i < x.size(); ++i) {
    EXPECT_NEAR(j["x"][i].get<double>(), x[i], 0.5e-4 + 1e-12) << i;
    EXPECT_NEAR(j["y"][i].get<double>(), -x[i], 0.5e-4 + 1e-12) << i;
    EXPECT_NEAR(j["t"][i].get<double>(), s[i].t, 0.5e-6 + 1e-12) << i;
  }
}

// The display decimation against a brute-force reading of its contract.
TEST(StudioDisplay, KeepsTheEndsEveryBucketsExtremesAndTheKeptSamples) {
  const std::size_t n = 10007, buckets = 100;
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<std::vector<double>> c(3, std::vector<double>(n));
  for (std::size_t i = 0; i < n; ++i) {
    c[0][i] = std::sin(i * 0.003) * 100 + noise(rng);
    c[1][i] = std::cos(i * 0.0011) * 50;
    c[2][i] = i % 7 == 3 ? std::numeric_limits<double>::quiet_NaN() : 0.01 * i;
  }
  // Spikes on the last sample of one bucket and the first of the next.
  const std::size_t b41_end = 42 * n / buckets - 1;
  c[1][b41_end] = 900.0;
  c[1][b41_end + 1] = -900.0;
  const std::vector<std::size_t> keep = {5, 4321, 9999, n + 10};
  const std::vector<std::size_t> rows = display_indices(c, n, buckets, keep);

  ASSERT_FALSE(rows.empty());
  EXPECT_EQ(rows.front(), 0u);
  EXPECT_EQ(rows.back(), n - 1);
  EXPECT_TRUE(std::adjacent_find(rows.begin(), rows.end(), std::greater_equal<>()) == rows.end())
      << "sorted, each once";
  for (std::size_t k : {5u, 4321u, 9999u})
    EXPECT_TRUE(std::binary_search(rows.begin(), rows.end(), k)) << k;
  EXPECT_TRUE(std::binary_search(rows.begin(), rows.end(), b41_end));
  EXPECT_TRUE(std::binary_search(rows.begin(), rows.end(), b41_end + 1));
  // Each bucket's minimum and maximum of each column, drawn from the rows alone.
  for (std::size_t b = 0; b < buckets; ++b) {
    const std::size_t lo = b * n / buckets, hi = (b + 1) * n / buckets;
    EXPECT_TRUE(std::binary_search(rows.begin(), rows.end(), lo)) << "bucket " << b;
    for (std::size_t a = 0; a < c.size(); ++a) {
      double want_lo = INFINITY, want_hi = -INFINITY, got_lo = INFINITY, got_hi = -INFINITY;
      for (std::size_t i = lo; i < hi; ++i) {
        if (std::isnan(c[a][i])) continue;
        want_lo = std::min(want_lo, c[a][i]);
        want_hi = std::max(want_hi, c[a][i]);
      }
      for (auto it = std::lower_bound(rows.begin(), rows.end(), lo); it != rows.end() && *it < hi;
           ++it) {
        if (std::isnan(c[a][*it])) continue;
        got_lo = std::min(got_lo, c[a][*it]);
        got_hi = std::max(got_hi, c[a][*it]);
      }
      EXPECT_EQ(got_lo, want_lo) << "bucket " << b << " column " << a;
      EXPECT_EQ(got_hi, want_hi) << "bucket " << b << " column " << a;
    }
  }
  // At most the bucket's first sample and two per column, plus the kept ones.
  EXPECT_LE(rows.size(), buckets * (1 + 2 * c.size()) + keep.size() + 2);
  EXPECT_LT(rows.size(), n / 10);

  // Short layers, or no buckets: every sample.
  EXPECT_EQ(display_indices(c, n, 0).size(), n);
  EXPECT_EQ(display_indices(c, n, n / 2).size(), n);
  EXPECT_THROW(display_indices({std::vector<double>(5)}, 300, 10), std::invalid_argument);
}

// The decimated answer of /api/process against the full one.
TEST(StudioApi, ProcessForDisplaySendsTheRowsThatDrawTheLayers) {
  Spool s;
  Running srv(s.root, {});
  const pipeline::Params p = tuned();
  const json params = pipeline::params_to_json(p);
  const json full = srv.post("/api/process", {{"take", s.session()}, {"parameters", params}});
  const json view =
      srv.post("/api/process", {{"take", s.session()}, {"parameters", params}, {"buckets", 60}});
  const pipeline::Result want = pipeline::process(s.samples, p);
  const std::size_t n = want.reproduced.size(), m = want.optimized.size();
  ASSERT_EQ(n, 1200u);
  EXPECT_FALSE(full["reproduced"].contains("index"));
  EXPECT_EQ(full["reproduced"]["count"], n);
  EXPECT_EQ(full["optimized"]["count"], m);
  // Keyframes, metrics and sections whole.
  EXPECT_EQ(view["keyframes"], full["keyframes"]);
  EXPECT_EQ(view["metrics"], full["metrics"]);
  EXPECT_EQ(view["sections"], full["sections"]);

  const json& rep = view["reproduced"];
  const json& opt = view["optimized"];
  EXPECT_EQ(rep["count"], n);
  EXPECT_EQ(opt["count"], m);
  const auto ri = rep["index"].get<std::vector<std::size_t>>();
  const auto oi = opt["index"].get<std::vector<std::size_t>>();
  ASSERT_GE(ri.size(), 60u);
  EXPECT_LT(ri.size(), n / 2) << "decimated";
  EXPECT_EQ(ri.front(), 0u);
  EXPECT_EQ(ri.back(), n - 1);
  // The same input samples in both layers: the optimised rows are the
  // reproduced ones that are no outlier.
  const std::set<std::size_t> outliers(want.outlier_indices.begin(), want.outlier_indices.end());
  std::vector<std::size_t> kept_of(n, n);
  for (std::size_t i = 0, j = 0; i < n; ++i)
    if (!outliers.count(i)) kept_of[i] = j++;
  std::vector<std::size_t> expect_oi;
  for (std::size_t i : ri)
    if (!outliers.count(i)) expect_oi.push_back(kept_of[i]);
  EXPECT_EQ(oi, expect_oi);
  for (std::size_t o : want.outlier_indices)
    EXPECT_TRUE(std::binary_search(ri.begin(), ri.end(), o)) << "outlier " << o;
  for (const pipeline::Keyframe& k : want.keyframes)
    EXPECT_TRUE(std::binary_search(oi.begin(), oi.end(), k.index)) << "keyframe " << k.index;
  for (const pipeline::SectionFit& f : want.sections) {
    EXPECT_TRUE(std::binary_search(oi.begin(), oi.end(), f.first));
    EXPECT_TRUE(std::binary_search(oi.begin(), oi.end(), f.first + f.count - 1));
  }
  // Every row is the full answer's row at its index; the extremes are there.
  for (const char* f : {"t", "x", "vy", "rz"}) {
    ASSERT_EQ(rep[f].size(), ri.size());
    ASSERT_EQ(opt[f].size(), oi.size());
    double rmax = -INFINITY, full_rmax = -INFINITY, omin = INFINITY, full_omin = INFINITY;
    for (std::size_t r = 0; r < ri.size(); ++r) {
      EXPECT_EQ(rep[f][r], full["reproduced"][f][ri[r]]) << f << " row " << r;
      rmax = std::max(rmax, rep[f][r].get<double>());
    }
    for (std::size_t r = 0; r < oi.size(); ++r) {
      EXPECT_EQ(opt[f][r], full["optimized"][f][oi[r]]) << f << " row " << r;
      omin = std::min(omin, opt[f][r].get<double>());
    }
    for (const json& v : full["reproduced"][f]) full_rmax = std::max(full_rmax, v.get<double>());
    for (const json& v : full["optimized"][f]) full_omin = std::min(full_omin, v.get<double>());
    EXPECT_EQ(rmax, full_rmax) << f;
    EXPECT_EQ(omin, full_omin) << f;
  }
  // Buckets enough for every sample: the layers go whole.
  const json whole =
      srv.post("/api/process", {{"take", s.session()}, {"parameters", params}, {"buckets", 600}});
  EXPECT_FALSE(whole["reproduced"].contains("index"));
  EXPECT_EQ(whole["reproduced"]["t"].size(), n);
}

// Runs in a row, as slider moves make them: R_K alone (the server starts
// from the last run's smoothing), then the section length (smoothed
// again), then both.
TEST(StudioApi, ChangingOneParameterChangesTheResultLikeThePipeline) {
  Spool s;
  Running srv(s.root, {});
  const pipeline::Samples in = pipeline::read_samples_csv(s.root / "loose.csv");
  std::set<std::pair<std::size_t, double>> seen;
  for (const auto& [rk, length] : std::vector<std::pair<double, double>>{
           {10, 0}, {45, 0}, {45, 0.4}, {120, 0.4}, {120, 0}, {10, 0.4}}) {
    const json r = srv.post(
        "/api/process", {{"take", "loose.csv"},
                         {"parameters", {{"rk", rk}, {"rd", 2000}, {"section_length", length}}}});
    pipeline::Params q;
    q.rk_deg = rk;
    q.rd_mm_s = 2000;
    q.section_length_s = length;
    const pipeline::Result direct = pipeline::process(in, q);
    const std::size_t k = r["metrics"]["keyframes"].get<std::size_t>();
    const double rms = r["metrics"]["error_vs_input_mm"]["rms"].get<double>();
    EXPECT_EQ(k, direct.keyframes.size()) << rk << " " << length;
    EXPECT_NEAR(rms, direct.metrics.vs_input.position_mm.rms, 1e-6) << rk << " " << length;
    // The optimised layer, its angles too, as a fresh answer gives it: the
    // server keeps the angles with the smoothing it starts from.
    EXPECT_EQ(r["optimized"], json::parse(studio::result_json(direct, q, 0.0))["optimized"])
        << rk << " " << length;
    seen.insert({k, std::round(rms * 1e4)});
  }
  EXPECT_EQ(seen.size(), 6u);  // every run differs
  // Another take with the same parameters is smoothed on its own.
  const json other = srv.post(
      "/api/process",
      {{"take", s.session()}, {"parameters", {{"rk", 10}, {"rd", 2000}, {"section_length", 0.4}}}});
  pipeline::Params q;
  q.rk_deg = 10;
  q.rd_mm_s = 2000;
  q.section_length_s = 0.4;
  EXPECT_EQ(other["metrics"]["keyframes"].get<std::size_t>(),
            pipeline::process(s.samples, q).keyframes.size());
  EXPECT_EQ(other["metrics"]["input_points"].get<std::size_t>(), s.samples.size());
}

TEST(StudioApi, BadRequestsGetClearErrors) {
  Spool s;
  Running srv(s.root, {});
  EXPECT_NE(
      srv.post("/api/process", {{"take", "loose.csv"}, {"parameters", {{"rk", "x"}}}}, 400)["error"]
          .get<std::string>()
          .find("rk"),
      std::string::npos);
  EXPECT_NE(
      srv.post("/api/process", {{"take", "loose.csv"}, {"parameters", {{"r_k", 3}}}}, 400)["error"]
          .get<std::string>()
          .find("unknown parameter r_k"),
      std::string::npos);
  srv.post("/api/process", {{"take", "loose.csv"}, {"parameters", {{"rd", -1}}}}, 400);
  srv.post("/api/process", {{"parameters", json::object()}}, 400);
  srv.post("/api/process", {{"take", "notes.txt"}}, 404);
  // Sections the data cannot hold: the pipeline's message, 422.
  const json e = srv.post("/api/process",
                          {{"take", "loose.csv"},
                           {"parameters",
                            {{"sections",
                              {{{"start", 0}, {"end", 1}, {"degree", 5}},
                               {{"start", 0.5}, {"end", 2}, {"degree", 5}}}}}}},
                          422);
  EXPECT_NE(e["error"].get<std::string>().find("overlap"), std::string::npos) << e;
  auto r = srv.client.Post("/api/process", "{not json", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  for (const json& b : {json("many"), json(-1), json(2.5), json(1e9)}) {
    const json eb = srv.post("/api/process", {{"take", "loose.csv"}, {"buckets", b}}, 400);
    EXPECT_NE(eb["error"].get<std::string>().find("\"buckets\""), std::string::npos) << eb;
  }
  srv.get("/api/take", 400);
  srv.get("/api/nothing", 404);
}

TEST(StudioApi, PathsOutsideTheServedDirectoryAreRefused) {
  Spool s;
  Running srv(s.root, {});
  for (const std::string& bad :
       std::vector<std::string>{"../secret.csv", "sessions/../../secret.csv",
                                (s.tmp.path / "secret.csv").string(), "link", "link/samples.csv"}) {
    const json e = srv.post("/api/process", {{"take", bad}}, 403);
    EXPECT_NE(e["error"].get<std::string>().find("refused"), std::string::npos) << bad << e;
    srv.get("/api/take?id=" + q(bad), 403);
    srv.post("/api/emit", {{"take", bad}}, 403);
  }
  // The static files: no way out of the page's directory either.
  for (const char* raw : {"/../secret.csv", "/%2e%2e/secret.csv", "/..%2fsecret.csv",
                          "/vendor/../../secret.csv", "/%2e%2e/%2e%2e/%2e%2e/etc/passwd"}) {
    auto r = srv.client.Get(raw);
    ASSERT_TRUE(r) << raw;
    EXPECT_NE(r->status, 200) << raw;
    EXPECT_EQ(r->body.find("SECRET"), std::string::npos) << raw;
    EXPECT_EQ(r->body.find("root:"), std::string::npos) << raw;
  }
}

TEST(StudioApi, ServesThePageAndItsVendoredLibraries) {
  Spool s;
  Running srv(s.root, {});
  auto index = srv.client.Get("/");
  ASSERT_TRUE(index);
  EXPECT_EQ(index->status, 200);
  EXPECT_NE(index->body.find("wandrec studio"), std::string::npos);
  for (const char* js : {"/studio.js", "/vendor/three/build/three.module.js",
                         "/vendor/three/examples/jsm/controls/OrbitControls.js",
                         "/vendor/uplot/dist/uPlot.esm.js"}) {
    // As a browser asks: served as is (no on-the-fly compression).
    auto r = srv.client.Get(js, {{"Accept-Encoding", "gzip, deflate, br"}});
    ASSERT_TRUE(r) << js;
    EXPECT_EQ(r->status, 200) << js;
    EXPECT_EQ(r->get_header_value("Content-Type"), "application/javascript; charset=utf-8") << js;
    EXPECT_EQ(r->get_header_value("Content-Encoding"), "") << js;
  }
}

TEST(StudioApi, ATokenGuardsTheApi) {
  Spool s;
  ServerOptions o;
  o.token = "0123456789abcdef0123456789abcdef";
  Running srv(s.root, o);
  srv.get("/api/takes", 401);
  srv.post("/api/process", {{"take", "loose.csv"}}, 401);
  srv.get("/api/takes?token=wrong", 401);
  srv.get("/api/takes?token=" + o.token, 200);
  auto r = srv.client.Get("/api/takes", {{"Authorization", "Bearer " + o.token}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  auto page = srv.client.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);  // the page itself holds no data
  EXPECT_TRUE(is_loopback("127.0.0.1"));
  EXPECT_TRUE(is_loopback("::1"));
  EXPECT_FALSE(is_loopback("0.0.0.0"));
  EXPECT_EQ(make_token().size(), 32u);
  EXPECT_NE(make_token(), make_token());
}

TEST(StudioApi, EmitWritesTheOutputsAndFormatsIntoTheTake) {
  Spool s;
  Running srv(s.root, {});
  const pipeline::Params p = tuned();
  const json r = srv.post("/api/emit", {{"take", s.session()},
                                        {"parameters", pipeline::params_to_json(p)},
                                        {"formats", "mrs,gltf"},
                                        {"name", "swing"},
                                        {"scale", 1.5}});
  const fs::path dir = s.root / s.session() / "studio";
  EXPECT_EQ(r["dir"], s.session() + "/studio");
  EXPECT_EQ(r["emitted"],
            json::array({s.session() + "/studio/swing.mrs", s.session() + "/studio/swing.gltf"}));
  const pipeline::Result want = pipeline::process(s.samples, p);
  EXPECT_EQ(r["keyframes"], want.keyframes.size());
  EXPECT_EQ(slurp(dir / "reproduced.csv"), pipeline::format_samples_csv(want.reproduced));
  EXPECT_EQ(slurp(dir / "keyframes.csv"), pipeline::format_keyframes_csv(want.keyframes));
  EXPECT_NE(slurp(dir / "swing.mrs").find("scale 1.5"), std::string::npos);
  // The exported report's parameters become the take's starting point.
  EXPECT_EQ(srv.get("/api/take?id=" + q(s.session()))["parameters"], pipeline::params_to_json(p));
  EXPECT_EQ(srv.get("/api/takes")["takes"][1]["exported"], true);
  srv.post("/api/emit", {{"take", s.session()}, {"formats", "mrs,doc"}}, 400);
  srv.post("/api/emit", {{"take", s.session()}, {"name", "../x"}}, 400);
}

TEST(StudioApi, PushSendsTheExportThroughTheUploaderToAReceiver) {
  Spool s;
  TempDir received;
  TempDir keys;
  net::pki::init(keys.path);
  const fs::path wand = net::pki::enroll(keys.path, "studio-test");
  asio::io_context io;
  net::ReceiverConfig rc;
  rc.dir = received.path;
  rc.tls = {keys.path / "ca.crt", keys.path / "receiver.crt", keys.path / "receiver.key", false};
  net::Receiver receiver(io, rc);
  receiver.start();
  std::thread io_thread([&] { io.run(); });

  {
    Running plain(s.root, {});
    plain.post("/api/push", {{"take", s.session()}}, 409);
  }
  ServerOptions o;
  o.push_host = "127.0.0.1";
  o.push_port = receiver.port();
  o.push_tls = {wand / "ca.crt", wand / "wand.crt", wand / "wand.key", false};
  Running srv(s.root, o);
  EXPECT_EQ(srv.get("/api/takes")["push"], true);
  srv.post("/api/push", {{"take", s.session()}}, 404);  // nothing exported yet
  srv.post("/api/emit", {{"take", s.session()}, {"formats", "mrs,json"}});
  const json r = srv.post("/api/push", {{"take", s.session()}});
  EXPECT_EQ(r["ok"], true) << r;
  EXPECT_EQ(r["acked"].size(), 2u) << r;
  const fs::path exported = s.root / s.session() / "studio";
  for (const char* f : {"motion.mrs", "motion.json"}) {
    EXPECT_EQ(slurp(received.path / "studio-test" / "20261215-101010-abcd" / f),
              slurp(exported / f))
        << f;
  }
  srv.post("/api/push", {{"take", s.session()}, {"files", {"../samples.csv"}}}, 403);

  receiver.stop();
  io.stop();
  io_thread.join();
}

TEST(StudioApi, APlaintextPushNamesItsClientInAHello) {
  Spool s;
  TempDir received;
  asio::io_context io;
  net::ReceiverConfig rc;
  rc.dir = received.path;
  rc.tls.insecure_plaintext = true;
  net::Receiver receiver(io, rc);
  receiver.start();
  std::thread io_thread([&] { io.run(); });

  ServerOptions o;
  o.push_host = "127.0.0.1";
  o.push_port = receiver.port();
  o.push_tls.insecure_plaintext = true;
  o.push_client = "studio-plain";
  Running srv(s.root, o);
  srv.post("/api/emit", {{"take", s.session()}, {"formats", "mrs"}});
  const json r = srv.post("/api/push", {{"take", s.session()}});
  EXPECT_EQ(r["ok"], true) << r;
  // Filed under the name of the HELLO, not the receiver's plaintext default.
  EXPECT_EQ(slurp(received.path / "studio-plain" / "20261215-101010-abcd" / "motion.mrs"),
            slurp(s.root / s.session() / "studio" / "motion.mrs"));
  EXPECT_FALSE(fs::exists(received.path / net::kPlaintextClient));

  receiver.stop();
  io.stop();
  io_thread.join();
}

}  // namespace
}  // namespace wandrec::studio
