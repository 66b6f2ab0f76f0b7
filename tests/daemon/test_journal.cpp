// SPDX-License-Identifier: MIT
// Session journal: exact round trip, recovery after a truncated tail or a
// corrupt record, a write cut short by a full disk, and the CRC-32 against
// its published check value.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "common/input_error.hpp"
#include "daemon/crc32.hpp"
#include "daemon/journal.hpp"

namespace fs = std::filesystem;
using namespace wandrec::daemon;

namespace {
fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::path(WANDREC_BINARY_DIR) / "test-tmp" /
               ("journal-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::vector<JournalSample> make_samples(int n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-500.0, 500.0);
  std::vector<JournalSample> out;
  for (int i = 0; i < n; ++i) {
    JournalSample s;
    s.ts_ns = 1'000'000'000'000 + i * 33'333'333LL;
    s.p = Eigen::Vector3d(u(rng), u(rng), u(rng)) / 3.0;  // not exactly representable in decimal
    s.q = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
    out.push_back(s);
  }
  return out;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

void spit(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << s;
}
}  // namespace

TEST(Crc32, CheckValue) {
  EXPECT_EQ(crc32("123456789"), 0xCBF43926u);
  EXPECT_EQ(crc32(""), 0u);
}

TEST(Journal, RoundTripIsExact) {
  const auto dir = fresh_dir("roundtrip");
  const auto samples = make_samples(50);
  {
    JournalWriter w(dir / "journal.wjl", "s-1", 999);
    for (int i = 0; i < 50; ++i) {
      w.append(samples[i]);
      if (i == 10) w.append(JournalMark{samples[i].ts_ns, true});
      if (i == 30) w.append(JournalMark{samples[i].ts_ns, false});
      if (i % 3 == 0) w.sync();
    }
    w.append(JournalEnd{samples.back().ts_ns + 1, "stop"});
    EXPECT_EQ(w.records(), 1u + 50u + 2u + 1u);
  }
  const auto c = read_journal(dir / "journal.wjl");
  EXPECT_EQ(c.session_id, "s-1");
  EXPECT_EQ(c.start_ns, 999);
  ASSERT_EQ(c.samples.size(), 50u);
  for (int i = 0; i < 50; ++i) {
    EXPECT_EQ(c.samples[i].ts_ns, samples[i].ts_ns);
    EXPECT_EQ(c.samples[i].p, samples[i].p) << i;  // bit-exact
    EXPECT_EQ(c.samples[i].q.coeffs(), samples[i].q.coeffs()) << i;
  }
  ASSERT_EQ(c.marks.size(), 2u);
  EXPECT_TRUE(c.marks[0].open);
  EXPECT_FALSE(c.marks[1].open);
  EXPECT_EQ(c.marks[1].ts_ns, samples[30].ts_ns);
  ASSERT_TRUE(c.end.has_value());
  EXPECT_EQ(c.end->reason, "stop");
  EXPECT_TRUE(c.tail_error.empty());
  EXPECT_EQ(c.good_bytes, c.total_bytes);
}

TEST(Journal, RefusesToOverwrite) {
  const auto dir = fresh_dir("exists");
  spit(dir / "journal.wjl", "x");
  EXPECT_THROW(JournalWriter(dir / "journal.wjl", "s", 0), std::runtime_error);
  EXPECT_EQ(slurp(dir / "journal.wjl"), "x");
}

TEST(Journal, TruncatedTailKeepsEveryCompleteRecord) {
  const auto dir = fresh_dir("truncated");
  const auto samples = make_samples(20);
  {
    JournalWriter w(dir / "journal.wjl", "s-2", 5);
    for (const auto& s : samples) w.append(s);
  }
  const std::string full = slurp(dir / "journal.wjl");
  // Cut the last record in the middle: 19 samples survive.
  const std::size_t last_start = full.rfind('\n', full.size() - 2) + 1;
  for (std::size_t cut : {last_start + 1, last_start + 20, full.size() - 1}) {
    spit(dir / "journal.wjl", full.substr(0, cut));
    const auto c = read_journal(dir / "journal.wjl");
    ASSERT_EQ(c.samples.size(), 19u) << cut;
    EXPECT_EQ(c.samples.back().p, samples[18].p);
    EXPECT_EQ(c.good_bytes, last_start);
    EXPECT_EQ(c.total_bytes, cut);
    // file:line of the cut record: the header and 19 samples come before it.
    EXPECT_EQ(
        c.tail_error.rfind(
            (dir / "journal.wjl").string() + ":21: byte " + std::to_string(last_start) + ": ", 0),
        0u)
        << c.tail_error;
    EXPECT_NE(c.tail_error.find("incomplete"), std::string::npos) << c.tail_error;
    EXPECT_FALSE(c.end.has_value());
  }
}

TEST(Journal, OneFlippedBitLosesOnlyItsRecord) {
  const auto dir = fresh_dir("corrupt");
  const auto samples = make_samples(10);
  {
    JournalWriter w(dir / "journal.wjl", "s-3", 5);
    for (const auto& s : samples) w.append(s);
    w.append(JournalEnd{1, "stop"});
  }
  std::string data = slurp(dir / "journal.wjl");
  // Record 0 is the header; flip one bit inside sample 6 (record 7).
  std::size_t pos = 0;
  for (int i = 0; i < 7; ++i) pos = data.find('\n', pos) + 1;
  data[pos + 4] = static_cast<char>(data[pos + 4] ^ 0x01);
  spit(dir / "journal.wjl", data);
  const auto c = read_journal(dir / "journal.wjl");
  ASSERT_EQ(c.samples.size(), 9u);
  for (std::size_t i = 0; i < 9; ++i) {
    EXPECT_EQ(c.samples[i].p, samples[i < 6 ? i : i + 1].p) << i;
  }
  EXPECT_EQ(c.skipped_records, 1u);
  EXPECT_EQ(c.good_bytes, pos);
  // Line 8: the header, six good samples, then the flipped one.
  EXPECT_EQ(
      c.tail_error.rfind(
          (dir / "journal.wjl").string() + ":8: byte " + std::to_string(pos) + ": bad checksum", 0),
      0u)
      << c.tail_error;
  EXPECT_NE(c.tail_error.find("skipped 1 bad record, kept 11 records"), std::string::npos)
      << c.tail_error;
  ASSERT_TRUE(c.end.has_value());
  EXPECT_EQ(c.end->reason, "stop");
}

TEST(Journal, ARecordGluedToATornOneIsFound) {
  const auto dir = fresh_dir("glued");
  const std::string torn = journal_record("S 20 4 5 6 1 0 0 0").substr(0, 9);
  spit(dir / "j.wjl", journal_record("wandrec-journal 1 s-5 0") +
                          journal_record("S 10 1 2 3 1 0 0 0") + torn +
                          journal_record("S 30 7 8 9 1 0 0 0") + journal_record("E 40 stop"));
  const auto c = read_journal(dir / "j.wjl");
  ASSERT_EQ(c.samples.size(), 2u);
  EXPECT_EQ(c.samples[1].ts_ns, 30);
  EXPECT_EQ(c.samples[1].p, Eigen::Vector3d(7, 8, 9));
  EXPECT_EQ(c.skipped_records, 1u);
  ASSERT_TRUE(c.end.has_value());
}

// A full disk mid-record (RLIMIT_FSIZE: the write stops at the limit, the
// next one fails with EFBIG): the partial record is cut off, the writer
// goes on once there is room, and every record written is read back.
TEST(Journal, WriteFailingPartWayIsRolledBack) {
  const auto dir = fresh_dir("full");
  const auto samples = make_samples(12);
  struct Restore {
    rlimit old{};
    void (*handler)(int) = nullptr;
    Restore() {
      ::getrlimit(RLIMIT_FSIZE, &old);
      handler = std::signal(SIGXFSZ, SIG_IGN);
    }
    ~Restore() {
      ::setrlimit(RLIMIT_FSIZE, &old);
      std::signal(SIGXFSZ, handler);
    }
  } restore;
  JournalWriter w(dir / "journal.wjl", "s-6", 5);
  for (int i = 0; i < 4; ++i) w.append(samples[i]);
  const auto size = fs::file_size(dir / "journal.wjl");
  rlimit full = restore.old;
  full.rlim_cur = size + 10;  // room for part of one record
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &full), 0);
  for (int i = 4; i < 8; ++i) {
    EXPECT_THROW(w.append(samples[i]), std::runtime_error);
    EXPECT_EQ(fs::file_size(dir / "journal.wjl"), size) << "partial record left";
  }
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &restore.old), 0);
  for (int i = 8; i < 12; ++i) w.append(samples[i]);
  w.close();
  EXPECT_EQ(w.failed(), 4u);
  EXPECT_EQ(w.refused_samples(), 4u);
  const auto c = read_journal(dir / "journal.wjl");
  EXPECT_TRUE(c.tail_error.empty()) << c.tail_error;
  ASSERT_EQ(c.samples.size(), 8u);
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_EQ(c.samples[i].p, samples[i < 4 ? i : i + 4].p) << i;
  }
  // The refusals are in the file itself, once, before the next sample: a
  // crash of the writer does not lose them.
  EXPECT_EQ(c.refused_samples, 4u);
  const std::string text = slurp(dir / "journal.wjl");
  const std::size_t note = text.find(journal_record("L 4"));
  ASSERT_NE(note, std::string::npos) << text;
  EXPECT_EQ(note, size);
  EXPECT_EQ(text.find("\nL ", note + 1), std::string::npos) << "noted once";
}

// Every failure names the file, and line 1 when the header is what is wrong.
TEST(Journal, BadHeaderIsAnInputErrorNamingFileAndLine) {
  const auto dir = fresh_dir("header");
  auto error_of = [](const fs::path& p) -> std::pair<std::string, std::size_t> {
    try {
      read_journal(p);
    } catch (const wandrec::InputError& e) {
      return {e.file(), e.line()};
    }
    return {"no InputError", 0};
  };
  spit(dir / "a.wjl",
       journal_record("something else 1 x 0") + journal_record("S 10 1 2 3 1 0 0 0"));
  EXPECT_EQ(error_of(dir / "a.wjl"), std::pair((dir / "a.wjl").string(), std::size_t{1}));
  spit(dir / "b.wjl", "");
  EXPECT_EQ(error_of(dir / "b.wjl"), std::pair((dir / "b.wjl").string(), std::size_t{1}));
  spit(dir / "c.wjl", "not a record\n" + journal_record("wandrec-journal 1 s-4 0"));
  EXPECT_EQ(error_of(dir / "c.wjl"), std::pair((dir / "c.wjl").string(), std::size_t{1}));
  EXPECT_EQ(error_of(dir / "missing.wjl"),
            std::pair((dir / "missing.wjl").string(), std::size_t{0}));
}

TEST(Journal, MalformedRecordWithGoodChecksumIsSkipped) {
  const auto dir = fresh_dir("malformed");
  std::string data = journal_record("wandrec-journal 1 s-4 0") +
                     journal_record("S 10 1 2 3 1 0 0 0") + journal_record("S 20 1 2 x 1 0 0 0") +
                     journal_record("S 30 1 2 3 1 0 0 0");
  spit(dir / "j.wjl", data);
  const auto c = read_journal(dir / "j.wjl");
  ASSERT_EQ(c.samples.size(), 2u);
  EXPECT_EQ(c.samples[0].p, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(c.samples[1].ts_ns, 30);
  EXPECT_EQ(c.skipped_records, 1u);
  const std::size_t third = journal_record("wandrec-journal 1 s-4 0").size() +
                            journal_record("S 10 1 2 3 1 0 0 0").size();
  EXPECT_EQ(c.tail_error.rfind(
                (dir / "j.wjl").string() + ":3: byte " + std::to_string(third) + ": malformed", 0),
            0u)
      << c.tail_error;
}
