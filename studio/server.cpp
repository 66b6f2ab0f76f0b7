// SPDX-License-Identifier: MIT
// The studio's HTTP server and JSON API (server.hpp, docs/studio.md).
#include "studio/server.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "common/input_error.hpp"
#include "emit/emit.hpp"
#include "pipeline/io/csv.hpp"
#include "pipeline/io/params_io.hpp"
#include "pipeline/io/report.hpp"
#include "pipeline/process.hpp"
#include "studio/api_json.hpp"
#include "studio/push.hpp"

// Last: <httplib.h> brings glibc's <resolv.h>, whose macro _res breaks Eigen
// headers included after it.
#include <httplib.h>

namespace wandrec::studio {
namespace fs = std::filesystem;
using nlohmann::json;

bool is_loopback(const std::string& host) {
  return host == "localhost" || host == "::1" || host.starts_with("127.");
}

std::string make_token() {
  std::random_device rd;
  std::string t;
  static const char* hex = "0123456789abcdef";
  for (int i = 0; i < 32; ++i) t += hex[rd() % 16];
  return t;
}

namespace {

constexpr const char* kJavaScript = "application/javascript; charset=utf-8";
constexpr const char* kJson = "application/json; charset=utf-8";

// An error with its HTTP status, turned into {"error": message}.
struct HttpError : std::runtime_error {
  HttpError(int s, const std::string& what) : std::runtime_error(what), status(s) {}
  int status;
};

json parse_body(const httplib::Request& req) {
  try {
    json j = json::parse(req.body);
    if (!j.is_object()) throw HttpError(400, "request body: expected a JSON object");
    return j;
  } catch (const json::parse_error& e) {
    throw HttpError(400, std::string("request body: ") + e.what());
  }
}

std::string string_field(const json& body, const char* key) {
  if (!body.contains(key) || !body[key].is_string())
    throw HttpError(400, std::string("request body: \"") + key + "\" (a string) is missing");
  return body[key].get<std::string>();
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The report a take was last processed with: the studio's export, else the
// daemon's (or `wandrec process`'s) report beside the samples.
std::optional<json> take_report(const Take& t) {
  for (const fs::path& p : {t.export_dir / "report.json", t.dir / "report.json"}) {
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) continue;
    if (p == t.dir / "report.json" && t.samples.filename() != "samples.csv") continue;
    try {
      return json::parse(read_file(p));
    } catch (const json::exception&) {
      continue;  // a broken report only loses the initial parameters
    }
  }
  return std::nullopt;
}

}  // namespace

struct Server::Impl {
  Takes takes;
  ServerOptions opt;
  httplib::Server http;
  int bound_port = -1;
  std::mutex cache_mutex;
  std::map<std::string, std::shared_ptr<const pipeline::Recording>> cache;

  Impl(Takes t, ServerOptions o) : takes(std::move(t)), opt(std::move(o)) {}

  std::shared_ptr<const pipeline::Recording> samples(const Take& t) {
    {
      std::lock_guard lock(cache_mutex);
      if (auto it = cache.find(t.id); it != cache.end()) return it->second;
    }
    auto s = std::make_shared<const pipeline::Recording>(pipeline::read_recording_csv(t.samples));
    std::lock_guard lock(cache_mutex);
    return cache.emplace(t.id, s).first->second;
  }

  pipeline::Params initial_params(const Take& t) {
    if (auto report = take_report(t); report && report->contains("parameters")) {
      try {
        return params_from_json((*report)["parameters"]);
      } catch (const std::invalid_argument&) {
      }
    }
    return {};
  }

  pipeline::Params request_params(const json& body) {
    if (!body.contains("parameters")) return {};
    try {
      return params_from_json(body["parameters"]);
    } catch (const std::invalid_argument& e) {
      throw HttpError(400, e.what());
    }
  }

  // The Euler angles of a stage's optimised samples, for the answer.
  using Angles = std::vector<Eigen::Vector3d>;
  struct Run {
    pipeline::Result result;
    double ms = 0.0;
    std::shared_ptr<const pipeline::SmoothedTake> stage;  // the one it finished
    std::shared_ptr<const Angles> optimized_euler;        // the stage's, once worked out
  };
  // The smoothing stage of the last run: a run of the same take whose
  // parameters differ only in what keyframe selection reads (R_K, the
  // inflection test, the bounds: the sliders moved most) starts from it,
  // and its answer from the stage's Euler angles.
  struct Smoothed {
    std::string take;
    pipeline::Params params;
    std::shared_ptr<const pipeline::SmoothedTake> stage;
    std::shared_ptr<const Angles> optimized_euler;
  };
  std::mutex smoothed_mutex;
  Smoothed smoothed;

  Run process(const Take& t, const pipeline::Params& p) {
    const auto input = samples(t);
    const auto t0 = std::chrono::steady_clock::now();
    Run run;
    try {
      std::shared_ptr<const pipeline::SmoothedTake> stage;
      {
        std::lock_guard lock(smoothed_mutex);
        if (smoothed.stage && smoothed.take == t.id &&
            pipeline::same_smoothing(smoothed.params, p)) {
          stage = smoothed.stage;
          run.optimized_euler = smoothed.optimized_euler;
        }
      }
      if (!stage) {
        stage = std::make_shared<const pipeline::SmoothedTake>(pipeline::smooth_take(*input, p));
        std::lock_guard lock(smoothed_mutex);
        smoothed = {t.id, p, stage, nullptr};
      }
      run.result = pipeline::finish_take(*stage, p);
      run.stage = stage;
    } catch (const std::invalid_argument& e) {
      throw HttpError(422, t.id + ": " + e.what());
    }
    run.ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return run;
  }

  // The Euler angles of the run's optimised samples, worked out once per
  // stage and kept with it.
  std::shared_ptr<const Angles> optimized_euler(const Run& run) {
    if (run.optimized_euler) return run.optimized_euler;
    auto angles = std::make_shared<const Angles>(euler_deg(run.result.optimized));
    std::lock_guard lock(smoothed_mutex);
    if (smoothed.stage == run.stage) smoothed.optimized_euler = angles;
    return angles;
  }

  std::string rel(const fs::path& p) const {
    return p.lexically_relative(takes.root()).generic_string();
  }

  // --- handlers ------------------------------------------------------------
  std::string get_takes() {
    json list = json::array();
    for (const Take& t : takes.list()) {
      std::error_code ec;
      list.push_back({{"id", t.id},
                      {"samples", rel(t.samples)},
                      {"export_dir", rel(t.export_dir)},
                      {"session_id", t.session_id},
                      {"exported", fs::is_regular_file(t.export_dir / "report.json", ec)}});
    }
    return json{{"root", takes.root().string()}, {"takes", list}, {"push", !opt.push_host.empty()}}
        .dump();
  }

  std::string get_take(const std::string& id) {
    const Take& t = takes.find(id);
    const auto s = samples(t);
    json head{{"id", t.id}, {"parameters", pipeline::params_to_json(initial_params(t))}};
    if (auto report = take_report(t)) head["report"] = *report;
    std::string out = head.dump();
    out.pop_back();
    return out + ",\"samples\":" + samples_json(s->samples) + "}";
  }

  // The time of the last answer's parts (ms), for its Server-Timing header.
  struct Timing {
    double pipeline_ms = -1.0, encode_ms = -1.0;
  };

  std::string post_process(const json& body, Timing& timing) {
    const Take& t = takes.find(string_field(body, "take"));
    const pipeline::Params p = request_params(body);
    std::size_t buckets = 0;
    if (body.contains("buckets")) {
      const json& b = body["buckets"];
      if (!b.is_number_integer() || b.get<double>() < 0 || b.get<double>() > 1e6)
        throw HttpError(400, "\"buckets\": expected an integer from 0 to 1000000");
      buckets = b.get<std::size_t>();
    }
    const Run run = process(t, p);
    const auto t0 = std::chrono::steady_clock::now();
    std::string out = result_json(run.result, p, run.ms, buckets, optimized_euler(run).get());
    timing.pipeline_ms = run.ms;
    timing.encode_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return out;
  }

  std::string post_emit(const json& body) {
    const Take& t = takes.find(string_field(body, "take"));
    const pipeline::Params p = request_params(body);
    std::vector<emit::Format> formats;
    std::string name;
    double scale = 1.0;
    try {
      name = body.value("name", std::string("motion"));
      scale = body.value("scale", 1.0);
      if (!(scale > 0.0) || !std::isfinite(scale))
        throw std::invalid_argument("scale must be a number > 0");
      formats = emit::parse_formats(body.value("formats", std::string("mrs")));
      emit::validate_name(name);
    } catch (const std::invalid_argument& e) {
      throw HttpError(400, e.what());
    } catch (const json::exception& e) {
      throw HttpError(400, std::string("request body: ") + e.what());
    }
    const Run run = process(t, p);
    pipeline::write_outputs(run.result, p, t.export_dir);
    emit::EmitSettings settings;
    settings.playback.time_scale = scale;
    const emit::EmitInput ei = emit::input_from(run.result, name, rel(t.samples), settings);
    json files = json::array();
    for (const char* f : {"optimized.csv", "keyframes.csv", "reproduced.csv", "report.json"})
      files.push_back(rel(t.export_dir / f));
    json emitted = json::array();
    for (const fs::path& f : emit::emit_files(ei, formats, t.export_dir)) emitted.push_back(rel(f));
    return json{{"dir", rel(t.export_dir)},
                {"outputs", files},
                {"emitted", emitted},
                {"keyframes", run.result.metrics.keyframes}}
        .dump();
  }

  std::string post_push(const json& body) {
    if (opt.push_host.empty())
      throw HttpError(409, "no MR server: start the studio with --push HOST:PORT");
    const Take& t = takes.find(string_field(body, "take"));
    std::vector<fs::path> files;
    if (body.contains("files")) {
      if (!body["files"].is_array()) throw HttpError(400, "\"files\": expected an array of names");
      for (const json& f : body["files"]) {
        if (!f.is_string()) throw HttpError(400, "\"files\": expected an array of names");
        const fs::path p = takes.resolve(rel(t.export_dir / f.get<std::string>()));
        if (p.parent_path() != t.export_dir)
          throw OutsideRoot(f.get<std::string>() + ": not a file of " + rel(t.export_dir) +
                            ", refused");
        files.push_back(p);
      }
    } else {
      std::error_code ec;
      for (const auto& e : fs::directory_iterator(t.export_dir, ec)) {
        const std::string n = e.path().filename().string();
        if (e.is_regular_file() && n != "optimized.csv" && n != "keyframes.csv" &&
            n != "reproduced.csv" && n != "report.json")
          files.push_back(e.path());
      }
      std::sort(files.begin(), files.end());
    }
    for (const fs::path& f : files) {
      std::error_code ec;
      if (!fs::is_regular_file(f, ec))
        throw HttpError(404, rel(f) + ": no such file (export first)");
    }
    if (files.empty()) throw HttpError(404, rel(t.export_dir) + ": nothing exported to push");
    PushResult r;
    try {
      r = push_files(opt.push_host, opt.push_port, opt.push_tls, opt.push_client, t.session_id,
                     files, opt.push_timeout);
    } catch (const std::invalid_argument& e) {
      throw HttpError(400, e.what());
    }
    const bool ok = r.acked.size() == files.size();
    return json{{"ok", ok},
                {"server", opt.push_host + ":" + std::to_string(opt.push_port)},
                {"session_id", t.session_id},
                {"acked", r.acked},
                {"rejected", r.rejected},
                {"error", r.error}}
        .dump();
  }

  bool authorised(const httplib::Request& req) const {
    if (opt.token.empty()) return true;
    if (req.get_header_value("Authorization") == "Bearer " + opt.token) return true;
    return req.has_param("token") && req.get_param_value("token") == opt.token;
  }

  // Runs a handler, mapping exceptions to statuses with {"error": ...}.
  template <class F>
  void answer(const httplib::Request& req, httplib::Response& res, F&& f) {
    int status = 200;
    std::string body;
    try {
      if (!authorised(req))
        throw HttpError(401, "token required (printed by wandrec studio at start)");
      body = f();
    } catch (const HttpError& e) {
      status = e.status;
      body = json{{"error", e.what()}}.dump();
    } catch (const OutsideRoot& e) {
      status = 403;
      body = json{{"error", e.what()}}.dump();
    } catch (const NoSuchTake& e) {
      status = 404;
      body = json{{"error", e.what()}}.dump();
    } catch (const InputError& e) {
      status = 422;
      body = json{{"error", e.what()}}.dump();
    } catch (const std::exception& e) {
      status = 500;
      body = json{{"error", e.what()}}.dump();
    }
    res.status = status;
    res.set_content(body, kJson);
    res.set_header("Cache-Control", "no-store");
  }

  void routes() {
    http.set_payload_max_length(1 << 20);
    // Answers go out at once: without it, a reply written in two pieces
    // waits for the client's delayed acknowledgement (tens of ms).
    http.set_tcp_nodelay(true);
    http.Get("/api/takes", [this](const httplib::Request& req, httplib::Response& res) {
      answer(req, res, [&] { return get_takes(); });
    });
    http.Get("/api/take", [this](const httplib::Request& req, httplib::Response& res) {
      answer(req, res, [&] {
        if (!req.has_param("id")) throw HttpError(400, "query parameter id (the take) is missing");
        return get_take(req.get_param_value("id"));
      });
    });
    const auto post = [this](const char* path, std::string (Impl::*handler)(const json&)) {
      http.Post(path, [this, handler](const httplib::Request& req, httplib::Response& res) {
        answer(req, res, [&] { return (this->*handler)(parse_body(req)); });
      });
    };
    // The result with a Server-Timing header: the pipeline's time and the
    // encoding's (read by the page, shown by the browser's developer tools).
    http.Post("/api/process", [this](const httplib::Request& req, httplib::Response& res) {
      Timing timing;
      answer(req, res, [&] { return post_process(parse_body(req), timing); });
      if (timing.encode_ms >= 0.0) {
        char header[96];
        std::snprintf(header, sizeof header, "pipeline;dur=%.1f, encode;dur=%.1f",
                      timing.pipeline_ms, timing.encode_ms);
        res.set_header("Server-Timing", header);
      }
    });
    post("/api/emit", &Impl::post_emit);
    post("/api/push", &Impl::post_push);
    http.Get(R"(/api/.*)", [this](const httplib::Request& req, httplib::Response& res) {
      answer(req, res, [&]() -> std::string { throw HttpError(404, req.path + ": no such API"); });
    });
    if (!opt.web_dir.empty() && !http.set_mount_point("/", opt.web_dir.string()))
      throw std::runtime_error(opt.web_dir.string() + ": the page's directory does not exist");
    // With these exact types cpp-httplib does not compress on the fly (it
    // would brotli-compress "text/javascript" and "application/json" for a
    // browser, seconds per megabyte on a small board); loopback needs none.
    http.set_file_extension_and_mimetype_mapping("js", kJavaScript);
    http.set_file_extension_and_mimetype_mapping("mjs", kJavaScript);
  }
};

Server::Server(Takes takes, ServerOptions options)
    : impl_(std::make_unique<Impl>(std::move(takes), std::move(options))) {
  impl_->routes();
}

Server::~Server() {
  stop();
}

void Server::bind() {
  if (impl_->bound_port >= 0) return;
  const std::string where = impl_->opt.host + ":" + std::to_string(impl_->opt.port);
  if (impl_->opt.port == 0) {
    impl_->bound_port = impl_->http.bind_to_any_port(impl_->opt.host);
  } else if (impl_->http.bind_to_port(impl_->opt.host, impl_->opt.port)) {
    impl_->bound_port = impl_->opt.port;
  }
  if (impl_->bound_port <= 0) {
    impl_->bound_port = -1;
    throw std::runtime_error("cannot listen on " + where);
  }
}

int Server::port() const {
  return impl_->bound_port;
}

void Server::run() {
  bind();
  impl_->http.listen_after_bind();
}

void Server::stop() {
  impl_->http.stop();
}

}  // namespace wandrec::studio
