// SPDX-License-Identifier: MIT
// How far one mosquitto goes (docs/deploy.md quotes the numbers). Starts
// Debian's mosquitto on a loopback port, as the tests do, and measures:
//  - BM_Qos0Fanout/N: one publisher sends batches of QoS 0 messages of
//    kPayload bytes to N subscribers; an iteration is one batch, published
//    and delivered to every subscriber. items/s: messages published;
//    delivered/s: messages received, summed over the subscribers.
//  - BM_RetainedQos1: one retained QoS 1 publish of 1 KiB, waiting for its
//    PUBACK, as `wandrec receive --mqtt` publishes a take's files.
//  - BM_LiveStream/N: a 60 Hz stream (the live pose stream) to N
//    subscribers; an iteration is one message, sent on the 60 Hz clock.
//    Every delivery's latency (send to arrival) is kept: p50_ms, p99_ms,
//    max_ms, and the ratios to the goals: p99_per_100ms (the 99th
//    percentile over 100 ms, past 1 the broker has gone too far) and
//    delivered_per_offered (deliveries over messages x subscribers, 1 when
//    nothing is lost).
// Every subscriber is a libmosquitto client of this process, all served by
// one thread through poll(): the clients' work shares the machine with the
// broker, so the numbers are lower bounds for a broker whose clients are
// other devices.
#include <benchmark/benchmark.h>
#include <mosquitto.h>
#include <poll.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "daemon/net/mqtt_publisher.hpp"
#include "tests/net/mosquitto_broker.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr std::size_t kPayload = 160;  // about one live pose message
constexpr int kBatch = 200;            // messages of one BM_Qos0Fanout iteration

std::int64_t now_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

// One broker for the whole run, in a scratch directory removed at exit.
class Broker {
 public:
  Broker()
      : dir_(std::filesystem::temp_directory_path() /
             ("bench-mqtt-broker-" + std::to_string(::getpid()))) {
    std::filesystem::create_directories(dir_);
    broker_ = std::make_unique<wandrec::net::test::MosquittoBroker>(dir_);
  }
  ~Broker() {
    broker_.reset();
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  std::uint16_t port() const { return broker_->port(); }

 private:
  std::filesystem::path dir_;
  std::unique_ptr<wandrec::net::test::MosquittoBroker> broker_;
};

Broker& broker() {
  static Broker b;
  return b;
}

struct Sink {
  std::vector<std::int64_t> latency_ns;
  std::uint64_t delivered = 0;
  int subscribed = 0;
  bool record = false;
};

// N subscribers of `topic`, served by the calling thread in spin().
class Subscribers {
 public:
  Subscribers(std::uint16_t port, int n, const char* topic) {
    mosquitto_lib_init();
    for (int i = 0; i < n; ++i) {
      mosquitto* m = mosquitto_new(nullptr, true, &sink_);
      if (!m) throw std::runtime_error("mosquitto_new failed");
      clients_.push_back(m);
      mosquitto_message_callback_set(m, &Subscribers::on_message);
      mosquitto_subscribe_callback_set(m, [](mosquitto*, void* self, int, int, const int*) {
        ++static_cast<Sink*>(self)->subscribed;
      });
      if (mosquitto_connect(m, "127.0.0.1", port, 60) != MOSQ_ERR_SUCCESS)
        throw std::runtime_error("subscriber " + std::to_string(i) + " cannot connect");
      mosquitto_subscribe(m, nullptr, topic, 0);
      if (i % 50 == 49) spin_for(5ms);  // let the CONNACKs in
    }
    const auto until = Clock::now() + 60s;
    while (sink_.subscribed < n && Clock::now() < until) spin_for(10ms);
    if (sink_.subscribed < n) throw std::runtime_error("not every subscriber subscribed");
  }
  ~Subscribers() {
    for (mosquitto* m : clients_) {
      mosquitto_disconnect(m);
      mosquitto_destroy(m);
    }
  }
  Subscribers(const Subscribers&) = delete;
  Subscribers& operator=(const Subscribers&) = delete;

  Sink& sink() { return sink_; }

  // Serves every client once (waiting at most 5 ms for traffic).
  void spin_once() {
    fds_.resize(clients_.size());
    for (std::size_t i = 0; i < clients_.size(); ++i) {
      fds_[i].fd = mosquitto_socket(clients_[i]);
      fds_[i].events =
          static_cast<short>(POLLIN | (mosquitto_want_write(clients_[i]) ? POLLOUT : 0));
      fds_[i].revents = 0;
    }
    ::poll(fds_.data(), fds_.size(), 5);
    for (std::size_t i = 0; i < clients_.size(); ++i) {
      if (fds_[i].revents & POLLIN) mosquitto_loop_read(clients_[i], 1);
      if (fds_[i].revents & POLLOUT) mosquitto_loop_write(clients_[i], 1);
    }
    if (Clock::now() > misc_) {
      for (mosquitto* m : clients_) mosquitto_loop_misc(m);
      misc_ = Clock::now() + 1s;
    }
  }
  void spin_for(std::chrono::microseconds span) {
    const auto until = Clock::now() + span;
    do spin_once();
    while (Clock::now() < until);
  }
  // Serves the clients until `delivered` reaches `target` or `limit` passed.
  bool spin_until_delivered(std::uint64_t target, std::chrono::milliseconds limit) {
    const auto until = Clock::now() + limit;
    while (sink_.delivered < target) {
      if (Clock::now() > until) return false;
      spin_once();
    }
    return true;
  }

 private:
  static void on_message(mosquitto*, void* self, const mosquitto_message* msg) {
    auto& s = *static_cast<Sink*>(self);
    ++s.delivered;
    if (!s.record || msg->payloadlen < 20) return;
    const std::string stamp(static_cast<const char*>(msg->payload), 20);
    s.latency_ns.push_back(now_ns() - std::strtoll(stamp.c_str(), nullptr, 10));
  }

  std::vector<mosquitto*> clients_;
  std::vector<pollfd> fds_;
  Sink sink_;
  Clock::time_point misc_ = Clock::now();
};

// A QoS 0 publisher on its own network thread; each message starts with its
// send time (20 decimal digits, ns).
class Publisher {
 public:
  explicit Publisher(std::uint16_t port) {
    mosquitto_lib_init();
    m_ = mosquitto_new(nullptr, true, this);
    if (!m_) throw std::runtime_error("mosquitto_new failed");
    mosquitto_publish_callback_set(
        m_, [](mosquitto*, void* self, int) { ++static_cast<Publisher*>(self)->written_; });
    if (mosquitto_connect(m_, "127.0.0.1", port, 60) != MOSQ_ERR_SUCCESS) {
      mosquitto_destroy(m_);
      throw std::runtime_error("publisher cannot connect");
    }
    mosquitto_loop_start(m_);
  }
  ~Publisher() {
    mosquitto_disconnect(m_);
    mosquitto_loop_stop(m_, false);
    mosquitto_destroy(m_);
  }
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  void send(const char* topic) {
    std::string p(kPayload, 'x');
    char stamp[21];
    std::snprintf(stamp, sizeof stamp, "%020lld", static_cast<long long>(now_ns()));
    std::memcpy(p.data(), stamp, 20);
    mosquitto_publish(m_, nullptr, topic, static_cast<int>(p.size()), p.data(), 0, false);
  }
  std::uint64_t written() const { return written_; }

 private:
  mosquitto* m_ = nullptr;
  std::atomic<std::uint64_t> written_{0};
};

double percentile_ms(std::vector<std::int64_t> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto i =
      std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())));
  return static_cast<double>(v[i]) * 1e-6;
}

// N subscribers of `topic` and a publisher; false (the benchmark skipped
// with the reason) when the broker does not take them all.
bool connect(benchmark::State& state, int n, const char* topic, std::unique_ptr<Subscribers>& subs,
             std::unique_ptr<Publisher>& pub) {
  try {
    // the publisher first: libmosquitto's network thread select()s, which
    // takes descriptors below FD_SETSIZE (1024) only, and every subscriber
    // holds three
    pub = std::make_unique<Publisher>(broker().port());
    subs = std::make_unique<Subscribers>(broker().port(), n, topic);
    return true;
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return false;
  }
}

void BM_Qos0Fanout(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::unique_ptr<Subscribers> clients;
  std::unique_ptr<Publisher> publisher;
  if (!connect(state, n, "bench/fanout", clients, publisher)) return;
  Subscribers& subs = *clients;
  Publisher& pub = *publisher;
  std::uint64_t target = 0;
  for (auto _ : state) {
    for (int i = 0; i < kBatch; ++i) pub.send("bench/fanout");
    target += static_cast<std::uint64_t>(kBatch) * static_cast<std::uint64_t>(n);
    if (!subs.spin_until_delivered(target, 10s)) {
      state.SkipWithError("a batch was not delivered to every subscriber within 10 s");
      break;
    }
  }
  state.SetItemsProcessed(state.iterations() * kBatch);
  state.counters["delivered/s"] =
      benchmark::Counter(static_cast<double>(subs.sink().delivered), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Qos0Fanout)->Arg(1)->Arg(10)->Arg(100)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_RetainedQos1(benchmark::State& state) {
  wandrec::net::MqttOptions o;
  o.host = "127.0.0.1";
  o.port = broker().port();
  wandrec::net::MqttPublisher pub(o);
  const std::string body(1024, 'r');
  int k = 0;
  for (auto _ : state) pub.publish_retained("bench/retained/" + std::to_string(k++ % 100), body);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RetainedQos1)->UseRealTime()->Unit(benchmark::kMicrosecond);

void BM_LiveStream(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::unique_ptr<Subscribers> clients;
  std::unique_ptr<Publisher> publisher;
  if (!connect(state, n, "bench/live", clients, publisher)) return;
  Subscribers& subs = *clients;
  Publisher& pub = *publisher;
  subs.sink().record = true;
  auto next = Clock::now();
  for (auto _ : state) {
    pub.send("bench/live");
    next += std::chrono::microseconds(16667);
    while (Clock::now() < next) subs.spin_once();
  }
  const std::uint64_t offered =
      static_cast<std::uint64_t>(state.iterations()) * static_cast<std::uint64_t>(n);
  subs.spin_until_delivered(offered, 2s);  // what is still on its way
  const auto& l = subs.sink().latency_ns;
  const double p99 = percentile_ms(l, 0.99);
  state.counters["p50_ms"] = percentile_ms(l, 0.5);
  state.counters["p99_ms"] = p99;
  state.counters["max_ms"] = percentile_ms(l, 1.0);
  state.counters["p99_per_100ms"] = p99 / 100.0;
  state.counters["delivered_per_offered"] =
      static_cast<double>(subs.sink().delivered) / static_cast<double>(offered);
}
// 180 messages: 3 s of the stream for each subscriber count
BENCHMARK(BM_LiveStream)
    ->Arg(1)
    ->Arg(10)
    ->Arg(50)
    ->Arg(100)
    ->Arg(200)
    ->Arg(500)
    ->Arg(1000)
    ->Arg(2000)
    ->Arg(4000)
    ->Iterations(180)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  // one descriptor per subscriber here, and mosquitto inherits the limit
  rlimit rl{};
  ::getrlimit(RLIMIT_NOFILE, &rl);
  rl.rlim_cur = rl.rlim_max;
  ::setrlimit(RLIMIT_NOFILE, &rl);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  broker();  // started before the first benchmark, stopped at exit
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
