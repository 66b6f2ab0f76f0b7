// SPDX-License-Identifier: MIT
#include "daemon/net/take_publisher.hpp"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <vector>

#include "daemon/net/protocol.hpp"

namespace wandrec::net {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

std::string read_whole(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + p.string() + ": " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Regular files of a session directory (no links, no hidden names), by name.
std::vector<std::string> session_files(const fs::path& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.empty() || name[0] == '.' || !e.is_regular_file(ec) || e.is_symlink(ec)) continue;
    names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::string log_name(const MqttOptions& o) {
  std::string host = o.host;
  for (char& c : host) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '-';
    if (!ok) c = '_';
  }
  return host + "_" + std::to_string(o.port) + ".published";
}

}  // namespace

struct TakePublisher::State {
  TakePublisherConfig cfg;
  fs::path log_path;
  int log_fd = -1;
  std::map<std::string, std::string> published;  // topic -> sha256 hex (publisher thread)
  std::unique_ptr<MqttPublisher> pub;

  struct Due {
    std::optional<Clock::time_point> files;
    Clock::time_point summary;
  };
  mutable std::mutex mutex;
  std::condition_variable wake;
  std::map<std::pair<std::string, std::string>, Due> due;  // (client, session)
  bool stop = false;
  std::atomic<std::uint64_t> n_published{0}, n_takes{0}, n_failures{0};
  std::thread thread;
  Clock::time_point next_warning{};

  void open_log() {
    const fs::path dir = cfg.dir / ".mqtt";
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
    log_path = dir / log_name(cfg.mqtt);
    std::string text;
    if (fs::exists(log_path, ec)) text = read_whole(log_path);
    // A line cut by a crash is dropped (its message is sent again).
    const auto end = text.rfind('\n');
    const std::size_t keep = end == std::string::npos ? 0 : end + 1;
    log_fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (log_fd < 0)
      throw std::runtime_error("cannot open " + log_path.string() + ": " + std::strerror(errno));
    if (keep != text.size() && ::ftruncate(log_fd, static_cast<off_t>(keep)) != 0) {
      throw std::runtime_error("cannot truncate " + log_path.string() + ": " +
                               std::strerror(errno));
    }
    std::istringstream lines(text.substr(0, keep));
    std::string line;
    while (std::getline(lines, line)) {
      const auto space = line.find(' ');
      if (space != 64) continue;
      published[line.substr(space + 1)] = line.substr(0, space);
    }
  }

  void note_published(const std::string& topic, const std::string& hex) {
    const std::string line = hex + " " + topic + "\n";
    if (::write(log_fd, line.data(), line.size()) != static_cast<ssize_t>(line.size()) ||
        ::fdatasync(log_fd) != 0) {
      // The message is out; only a restart would send it again.
      spdlog::error("mqtt: cannot record {} in {}: {}", topic, log_path.string(),
                    std::strerror(errno));
    }
    published[topic] = hex;
    ++n_published;
  }

  void scan_store() {
    std::error_code ec;
    const auto now = Clock::now();
    for (const auto& c : fs::directory_iterator(cfg.dir, ec)) {
      const std::string client = c.path().filename().string();
      if (client.empty() || client[0] == '.' || !c.is_directory(ec) || c.is_symlink(ec)) continue;
      for (const auto& s : fs::directory_iterator(c.path(), ec)) {
        const std::string session = s.path().filename().string();
        if (session.empty() || session[0] == '.' || !s.is_directory(ec) || s.is_symlink(ec))
          continue;
        due[{client, session}] = Due{now, now};
      }
    }
  }

  std::string file_topic(const std::string& client, const std::string& session,
                         const std::string& name) const {
    return cfg.prefix + "/" + client + "/" + session + "/" + name;
  }

  // Publishes the session's files not acknowledged yet; throws MqttError.
  void publish_files(const std::string& client, const std::string& session) {
    const fs::path dir = cfg.dir / client / session;
    for (const std::string& name : session_files(dir)) {
      const std::string topic = file_topic(client, session, name);
      const std::string content = read_whole(dir / name);
      const std::string hex = to_hex(sha256(content));
      auto it = published.find(topic);
      if (it != published.end() && it->second == hex) continue;
      if (content.empty()) continue;  // an empty retained message would clear the topic
      pub->publish_retained(topic, content);
      note_published(topic, hex);
    }
  }

  std::string summary_json(const std::string& client, const std::string& session) const {
    const fs::path dir = cfg.dir / client / session;
    nlohmann::json files = nlohmann::json::array();
    std::optional<TakeFacts> facts;
    for (const std::string& name : session_files(dir)) {
      const std::string content = read_whole(dir / name);
      files.push_back({{"name", name},
                       {"size", content.size()},
                       {"sha256", to_hex(sha256(content))},
                       {"topic", file_topic(client, session, name)}});
      if (!facts && cfg.describe) facts = cfg.describe(name, content);
    }
    nlohmann::json j = {{"client", client}, {"session", session}, {"files", files}};
    j["name"] = facts ? nlohmann::json(facts->name) : nlohmann::json(nullptr);
    j["duration"] = facts ? nlohmann::json(facts->duration) : nlohmann::json(nullptr);
    j["keyframes"] = facts ? nlohmann::json(facts->keyframes) : nlohmann::json(nullptr);
    return j.dump();
  }

  void publish_summary(const std::string& client, const std::string& session) {
    const std::string topic = summary_topic(cfg.prefix, client, session);
    const std::string json = summary_json(client, session);
    const std::string hex = to_hex(sha256(json));
    auto it = published.find(topic);
    if (it != published.end() && it->second == hex) return;
    pub->publish_retained(topic, json);
    note_published(topic, hex);
    ++n_takes;
    spdlog::info("mqtt: published take {}/{} to {}:{}", client, session, cfg.mqtt.host,
                 cfg.mqtt.port);
  }

  void failed(const std::string& what, std::size_t pending) {
    ++n_failures;
    const auto now = Clock::now();
    if (now < next_warning) return;
    next_warning = now + std::chrono::seconds(30);
    spdlog::warn("mqtt: {} ({} take(s) pending; trying again every {} ms)", what, pending,
                 cfg.retry.count());
  }

  void run() {
    std::unique_lock lock(mutex);
    while (!stop) {
      const auto now = Clock::now();
      std::optional<Clock::time_point> next;
      std::optional<std::pair<std::string, std::string>> work;
      bool files = false;
      for (auto& [key, d] : due) {
        const Clock::time_point t = d.files ? *d.files : d.summary;
        if (t <= now) {
          work = key;
          files = d.files.has_value();
          break;
        }
        if (!next || t < *next) next = t;
      }
      if (!work) {
        if (next) {
          wake.wait_until(lock, *next);
        } else {
          wake.wait(lock);
        }
        continue;
      }
      const std::size_t pending = due.size();
      lock.unlock();
      bool ok = true;
      try {
        if (files) {
          publish_files(work->first, work->second);
        } else {
          publish_summary(work->first, work->second);
        }
      } catch (const std::exception& e) {
        ok = false;
        failed(e.what(), pending);
      }
      lock.lock();
      auto it = due.find(*work);
      if (it == due.end()) continue;
      if (!ok) {
        const auto later = Clock::now() + cfg.retry;
        if (files) it->second.files = later;
        it->second.summary = std::max(it->second.summary, later);
        if (!stop) wake.wait_until(lock, later, [&] { return stop; });
      } else if (files) {
        // a file stored meanwhile set files later than this pass began
        if (it->second.files && *it->second.files <= now) it->second.files.reset();
      } else if (it->second.summary <= now) {
        due.erase(it);
      }
    }
  }
};

TakePublisher::TakePublisher(TakePublisherConfig config) : state_(std::make_unique<State>()) {
  State& s = *state_;
  s.cfg = std::move(config);
  s.open_log();
  s.scan_store();
  s.pub = std::make_unique<MqttPublisher>(s.cfg.mqtt);
  s.thread = std::thread([&s] { s.run(); });
}

TakePublisher::~TakePublisher() {
  State& s = *state_;
  {
    std::lock_guard lock(s.mutex);
    s.stop = true;
  }
  s.wake.notify_all();
  s.thread.join();
  s.pub.reset();
  if (s.log_fd >= 0) ::close(s.log_fd);
}

void TakePublisher::stored(const std::string& client, const std::string& session,
                           const std::string&) {
  State& s = *state_;
  {
    std::lock_guard lock(s.mutex);
    const auto now = Clock::now();
    auto& d = s.due[{client, session}];
    d.files = now;
    d.summary = now + s.cfg.settle;
  }
  s.wake.notify_all();
}

TakePublisher::Stats TakePublisher::stats() const {
  const State& s = *state_;
  Stats st;
  st.published = s.n_published;
  st.takes = s.n_takes;
  st.failures = s.n_failures;
  {
    std::lock_guard lock(s.mutex);
    st.pending = s.due.size();
  }
  st.connected = s.pub && s.pub->connected();
  return st;
}

std::string TakePublisher::summary_topic(const std::string& prefix, const std::string& client,
                                         const std::string& session) {
  return prefix + "/" + client + "/" + session;
}

}  // namespace wandrec::net
