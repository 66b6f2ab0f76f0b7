// SPDX-License-Identifier: MIT
// Journal -> pipeline samples and marks -> smoothing sections, against
// samples and sections worked out by hand for a journal built here.
#include <gtest/gtest.h>

#include "daemon/take_samples.hpp"

using namespace wandrec::daemon;
namespace pipeline = wandrec::pipeline;

namespace {
constexpr std::int64_t kT0 = 7'000'000'000;  // first sample, CLOCK_MONOTONIC ns
constexpr std::int64_t kStep = 100'000'000;  // 10 Hz

// Samples i = 0..n-1 at kT0 + i * kStep, p = (i, 2i, -i) mm.
JournalContents journal_of(int n) {
  JournalContents j;
  j.start_ns = kT0 - 50'000'000;
  for (int i = 0; i < n; ++i) {
    JournalSample s;
    s.ts_ns = kT0 + i * kStep;
    s.p = Eigen::Vector3d(i, 2 * i, -i);
    s.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * i, Eigen::Vector3d::UnitZ()));
    j.samples.push_back(s);
  }
  return j;
}

std::int64_t at(double seconds) {
  return kT0 + static_cast<std::int64_t>(seconds * 1e9);
}
}  // namespace

TEST(SamplesFromJournal, TimesStartAtTheFirstSampleAndPosesAreKept) {
  const JournalContents j = journal_of(20);
  const pipeline::Samples s = samples_from_journal(j);
  ASSERT_EQ(s.size(), 20u);
  for (int i = 0; i < 20; ++i) {
    EXPECT_NEAR(s[i].t, 0.1 * i, 1e-12) << i;
    EXPECT_EQ(s[i].p, Eigen::Vector3d(i, 2 * i, -i)) << i;
    EXPECT_EQ(s[i].q.coeffs(), j.samples[i].q.coeffs()) << i;
  }
}

TEST(SamplesFromJournal, DropsSamplesAfterTheEndAndOutOfOrderOnes) {
  JournalContents j = journal_of(20);
  // A duplicate of sample 3 and one going back to sample 2's time.
  JournalSample dup = j.samples[3];
  dup.p.x() = 99;
  JournalSample back = j.samples[2];
  back.ts_ns = j.samples[4].ts_ns - kStep * 2;
  j.samples.insert(j.samples.begin() + 4, {dup, back});
  j.end = JournalEnd{kT0 + 14 * kStep, "stop"};  // samples 15.. come after the stop
  const pipeline::Samples s = samples_from_journal(j);
  ASSERT_EQ(s.size(), 15u);
  for (int i = 0; i < 15; ++i) {
    EXPECT_NEAR(s[i].t, 0.1 * i, 1e-12) << i;
    EXPECT_EQ(s[i].p.x(), i) << i;  // the duplicate (x = 99) is gone
  }
  EXPECT_TRUE(samples_from_journal(JournalContents{}).empty());
}

TEST(SectionsFromMarks, OpenClosePairsBecomeSections) {
  const JournalContents j = journal_of(50);  // 0 .. 4.9 s
  const pipeline::Samples s = samples_from_journal(j);
  const std::vector<JournalMark> marks = {
      {at(0.5), true},  {at(1.5), false},   // 11 samples: kept
      {at(2.0), false},                     // close without open: ignored
      {at(2.0), true},  {at(2.35), false},  // 4 samples < 5 + 2: dropped
      {at(3.0), true},                      // open to the end: 3.0 .. 4.9
  };
  const MarkedSections m = sections_from_marks(marks, kT0, s, 5);
  ASSERT_EQ(m.sections.size(), 2u);
  EXPECT_NEAR(m.sections[0].start, 0.5, 1e-12);
  EXPECT_NEAR(m.sections[0].end, 1.5, 1e-12);
  EXPECT_EQ(m.sections[0].degree, 5);
  EXPECT_NEAR(m.sections[1].start, 3.0, 1e-12);
  EXPECT_NEAR(m.sections[1].end, 4.9, 1e-12);
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_NE(m.warnings[0].find("has 4 samples, too few for degree 5"), std::string::npos)
      << m.warnings[0];
}

TEST(SectionsFromMarks, ClipsToTheTakeAndCountsWithTheDegree) {
  const JournalContents j = journal_of(30);  // 0 .. 2.9 s
  const pipeline::Samples s = samples_from_journal(j);
  // Opened before the first sample, closed after the last.
  const std::vector<JournalMark> marks = {{kT0 - 500'000'000, true}, {at(10.0), false}};
  MarkedSections m = sections_from_marks(marks, kT0, s, 3);
  ASSERT_EQ(m.sections.size(), 1u);
  EXPECT_EQ(m.sections[0].start, 0.0);
  EXPECT_NEAR(m.sections[0].end, 2.9, 1e-12);
  EXPECT_TRUE(m.warnings.empty());
  // 0.0 .. 0.4 s holds 5 samples: enough for degree 3, not for degree 4.
  const std::vector<JournalMark> short_marks = {{at(0.0), true}, {at(0.4), false}};
  EXPECT_EQ(sections_from_marks(short_marks, kT0, s, 3).sections.size(), 1u);
  m = sections_from_marks(short_marks, kT0, s, 4);
  EXPECT_TRUE(m.sections.empty());
  EXPECT_EQ(m.warnings.size(), 1u);
  EXPECT_TRUE(sections_from_marks({}, kT0, s, 3).sections.empty());
}
