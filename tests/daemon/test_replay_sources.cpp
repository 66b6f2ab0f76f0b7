// SPDX-License-Identifier: MIT
// Replay frame and event sources: file checks with file:line:column, exact
// timestamps, pixel content, and the fast-pace merge order.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/input_error.hpp"
#include "drivers/replay/frame_list.hpp"
#include "drivers/replay/replay_event_source.hpp"
#include "drivers/replay/replay_frame_source.hpp"

namespace fs = std::filesystem;
using namespace wandrec::drivers;

namespace {
fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::path(WANDREC_BINARY_DIR) / "test-tmp" /
               ("replay-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void spit(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << s;
}

// n frames 32x24, frame i filled with grey value 10*i; t = 0.05 * i.
fs::path make_frames(const std::string& name, int n) {
  const auto dir = fresh_dir(name);
  std::string csv = "t,file\n";
  for (int i = 0; i < n; ++i) {
    cv::Mat m(24, 32, CV_8UC1, cv::Scalar(10 * i));
    m.at<std::uint8_t>(3, 5) = 255;
    const std::string file = "f" + std::to_string(i) + ".png";
    cv::imwrite((dir / file).string(), m);
    csv += std::to_string(0.05 * i) + "," + file + "\n";
  }
  spit(dir / "frames.csv", csv);
  return dir;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const wandrec::InputError& e) {
    return e.what();
  }
  return "(no error)";
}

// Records frames and events in arrival order.
struct Recorder : FrameSink, EventSink {
  std::mutex mu;
  std::vector<std::pair<char, std::int64_t>> items;  // 'f' / 'e', timestamp
  std::vector<int> grey;
  std::vector<int> marker;
  int frame_eos = 0;
  int event_eos = 0;
  void push_frame(const Frame& f) override {
    std::lock_guard l(mu);
    items.emplace_back('f', f.timestamp_ns);
    grey.push_back(f.data[static_cast<std::size_t>(10 * f.stride + 10)]);
    marker.push_back(f.data[static_cast<std::size_t>(3 * f.stride + 5)]);
    EXPECT_EQ(f.format, PixelFormat::Gray8);
    EXPECT_EQ(f.width, 32);
    EXPECT_EQ(f.height, 24);
  }
  void push_event(const ButtonEvent& e) override {
    std::lock_guard l(mu);
    items.emplace_back('e', e.timestamp_ns);
  }
  void end_of_stream(const std::string&) override {
    std::lock_guard l(mu);
    ++frame_eos;
  }
};

struct EventOnly : EventSink {
  std::vector<ButtonEvent> events;
  bool eos = false;
  void push_event(const ButtonEvent& e) override { events.push_back(e); }
  void end_of_stream(const std::string&) override { eos = true; }
};
}  // namespace

TEST(ReplayFrames, PlaysEveryFrameWithExactTimestamps) {
  const auto dir = make_frames("play", 6);
  auto clock = std::make_shared<ReplayClock>(ReplayPace::Realtime);
  ReplayFrameSource src({dir}, clock);
  EXPECT_EQ(src.frame_count(), 6u);
  EXPECT_DOUBLE_EQ(src.duration(), 0.25);
  Recorder rec;
  src.start(rec);
  for (int i = 0; i < 200 && rec.frame_eos == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  src.stop();
  ASSERT_EQ(rec.items.size(), 6u);
  EXPECT_EQ(rec.frame_eos, 1);
  const std::int64_t origin = clock->origin_ns();
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(rec.items[i].second, origin + ReplayClock::rel_ns(0.05 * i));
    EXPECT_EQ(rec.grey[i], 10 * i);
    EXPECT_EQ(rec.marker[i], 255);
  }
  EXPECT_EQ(src.stats().frames, 6u);
  EXPECT_EQ(src.stats().errors, 0u);
}

TEST(ReplayFrames, BadFramesCsvNamesLineAndColumn) {
  const auto dir = make_frames("bad", 3);
  auto clock = std::make_shared<ReplayClock>(ReplayPace::Fast);
  const auto csv = (dir / "frames.csv").string();
  spit(dir / "frames.csv", "t,file\n0.0,f0.png\n0.1x,f1.png\n");
  EXPECT_EQ(error_of([&] { ReplayFrameSource({dir}, clock); }),
            csv + ":3:1: column 't': expected a finite number, got '0.1x'");
  spit(dir / "frames.csv", "t,file\n0.0,f0.png\n0.0,f1.png\n");
  EXPECT_NE(error_of([&] {
              ReplayFrameSource({dir}, clock);
            }).find(csv + ":3:1: column 't': must increase strictly"),
            std::string::npos);
  spit(dir / "frames.csv", "t,file\n0.0,f0.png\n0.1,nope.png\n");
  EXPECT_NE(error_of([&] { ReplayFrameSource({dir}, clock); }).find(csv + ":3:5: column 'file': "),
            std::string::npos);
  spit(dir / "frames.csv", "time,file\n0.0,f0.png\n");
  EXPECT_EQ(error_of([&] { ReplayFrameSource({dir}, clock); }),
            csv + ":1:1: expected the header 't,file'");
  spit(dir / "frames.csv", "t,file\n0.0,f0.png,extra\n");
  EXPECT_EQ(error_of([&] { ReplayFrameSource({dir}, clock); }),
            csv + ":2:12: expected 2 fields as in the header, got 3");
  spit(dir / "frames.csv", "t,file\n");
  EXPECT_NE(error_of([&] { ReplayFrameSource({dir}, clock); }).find("no frames"),
            std::string::npos);
  EXPECT_NE(error_of([&] { ReplayFrameSource({dir / "absent"}, clock); }).find("cannot open"),
            std::string::npos);
}

// frames.csv as `wandrec render` writes it and as replay, track and
// calibrate read it: one reader, one rule set.
TEST(FrameList, WrittenListReadsBackAndTheRulesHold) {
  const auto dir = make_frames("list", 3);
  write_frame_list(dir, {{0.0, "f0.png"}, {0.1, "f1.png"}, {0.25, "f2.png"}});
  const auto list = read_frame_list(dir);
  ASSERT_EQ(list.size(), 3u);
  EXPECT_EQ(list[1].t, 0.1);
  EXPECT_EQ(list[2].t, 0.25);
  EXPECT_EQ(list[2].file, dir / "f2.png");

  const auto csv = (dir / "frames.csv").string();
  auto error = [&](const std::string& text) {
    spit(dir / "frames.csv", text);
    return error_of([&] { read_frame_list(dir); });
  };
  EXPECT_EQ(error("t,file\n-0.1,f0.png\n"), csv + ":2:1: column 't': must be >= 0");
  EXPECT_EQ(error("t,file\n0,\n"), csv + ":2:3: column 'file': empty");
  EXPECT_EQ(error("t,file\n0.2,f0.png\n0.1,f1.png\n"),
            csv + ":3:1: column 't': must increase strictly (previous row has t = 0.2)");
  EXPECT_EQ(error("file,t\n"), csv + ":1:1: expected the header 't,file'");
  EXPECT_EQ(error(""), csv + ":1:1: empty file: expected a header line");
  EXPECT_EQ(error("t,file\n0,f9.png\n"),
            csv + ":2:3: column 'file': " + (dir / "f9.png").string() + " does not exist");
  // CRLF line ends and blanks around fields are not part of the name.
  EXPECT_EQ(error("# rendered\r\nt,file\r\n0, f0.png \r\n0.5,f1.png\r\n"), "(no error)");
  EXPECT_EQ(read_frame_list(dir)[0].file, dir / "f0.png");
}

TEST(ReplayFrames, UndecodableImageIsSkippedAndCounted) {
  const auto dir = make_frames("undecodable", 4);
  spit(dir / "f2.png", "not a png");
  auto clock = std::make_shared<ReplayClock>(ReplayPace::Fast);
  ReplayFrameSource src({dir}, clock);
  Recorder rec;
  src.start(rec);
  for (int i = 0; i < 200 && rec.frame_eos == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  src.stop();
  EXPECT_EQ(rec.items.size(), 3u);
  EXPECT_EQ(src.stats().errors, 1u);
  EXPECT_NE(src.last_error().find("f2.png"), std::string::npos);
}

TEST(ReplayEvents, ParsesRows) {
  const auto dir = fresh_dir("events");
  spit(dir / "events.csv",
       "t,button,action\n# comment\n1.20,record,press\n1.25,record,release\n\n2.5,mark,press\r\n");
  const auto ev = read_events_csv(dir / "events.csv");
  ASSERT_EQ(ev.size(), 3u);
  EXPECT_DOUBLE_EQ(ev[0].t, 1.20);
  EXPECT_EQ(ev[0].button, "record");
  EXPECT_EQ(ev[0].action, ButtonAction::Press);
  EXPECT_EQ(ev[1].action, ButtonAction::Release);
  EXPECT_EQ(ev[2].button, "mark");
}

TEST(ReplayEvents, MalformedRowsNameLineAndColumn) {
  const auto dir = fresh_dir("events-bad");
  const auto f = dir / "events.csv";
  const std::string p = f.string();
  spit(f, "t,button,action\n1.0,record,push\n");
  EXPECT_EQ(error_of([&] { read_events_csv(f); }),
            p + ":2:12: column 'action': expected 'press' or 'release', got 'push'");
  spit(f, "t,button,action\n1.0,Record,press\n");
  EXPECT_EQ(error_of([&] { read_events_csv(f); }),
            p + ":2:5: column 'button': 'Record' may only hold a-z, 0-9, '_' and '-'");
  spit(f, "t,button,action\n1.0,record,press\n0.5,record,release\n");
  EXPECT_NE(error_of([&] { read_events_csv(f); }).find(p + ":3:1: column 't': must not decrease"),
            std::string::npos);
  spit(f, "t,button,action\n1.0,record\n");
  EXPECT_EQ(error_of([&] { read_events_csv(f); }),
            p + ":2:11: expected 3 fields as in the header, got 2");
  spit(f, "t,button,action\nnan,record,press\n");
  EXPECT_EQ(error_of([&] { read_events_csv(f); }),
            p + ":2:1: column 't': expected a finite number, got 'nan'");
  spit(f, "t,button,action\n-1,record,press\n");
  EXPECT_EQ(error_of([&] { read_events_csv(f); }), p + ":2:1: column 't': must be >= 0");
}

TEST(ReplayMerge, FastPaceDeliversInTimeOrder) {
  const auto dir = make_frames("merge", 12);  // frames at 0, 0.05, ..., 0.55
  spit(dir / "events.csv",
       "t,button,action\n0.0,record,press\n0.12,mark,press\n0.15,mark,press\n0.15,mark,press\n0.6,"
       "record,press\n");
  for (int round = 0; round < 3; ++round) {
    auto clock = std::make_shared<ReplayClock>(ReplayPace::Fast);
    ReplayFrameSource frames({dir}, clock);
    ReplayEventSource events(dir / "events.csv", clock);
    Recorder rec;
    frames.start(rec);
    events.start(rec);
    for (int i = 0; i < 500 && rec.frame_eos < 2; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    frames.stop();
    events.stop();
    ASSERT_EQ(rec.items.size(), 17u);
    std::string order;
    for (std::size_t i = 0; i < rec.items.size(); ++i) {
      order += rec.items[i].first;
      if (i > 0) {
        EXPECT_LE(rec.items[i - 1].second, rec.items[i].second) << i;
      }
    }
    // An event at the same time as a frame comes first.
    EXPECT_EQ(order, "efffeeefffffffffe") << round;
  }
}

TEST(ReplayEvents, WithoutFramesFastPaceDeliversAll) {
  const auto dir = fresh_dir("events-alone");
  spit(dir / "events.csv", "t,button,action\n5,record,press\n9,record,release\n");
  auto clock = std::make_shared<ReplayClock>(ReplayPace::Fast);
  ReplayEventSource events(dir / "events.csv", clock);
  EventOnly sink;
  events.start(sink);
  for (int i = 0; i < 200 && !sink.eos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  events.stop();
  ASSERT_EQ(sink.events.size(), 2u);
  EXPECT_EQ(sink.events[1].timestamp_ns - sink.events[0].timestamp_ns, 4'000'000'000);
}
