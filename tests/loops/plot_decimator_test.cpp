// The scopes' min/max decimation as fast as possible (app/loops/plot_decimator.h): every
// extreme of every channel reaches the window, at the bucket's first and last times.
#include "app/loops/plot_decimator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace {

using armlab::gui::PlotDecimator;
namespace ui = armlab::ui;

ui::PlotSample Sample(uint64_t run, double t, float a, float b) {
  ui::PlotSample s;
  s.run = run;
  s.t = t;
  s.n = 2;
  s.v[0] = a;
  s.v[1] = b;
  return s;
}

TEST(PlotDecimator, OneTickPerBucketPassesEverySampleThrough) {
  PlotDecimator d;
  std::vector<ui::PlotSample> out;
  const auto push = [&](const ui::PlotSample& s) { out.push_back(s); };
  for (int i = 0; i < 5; ++i) d.Add(Sample(1, 0.001 * i, static_cast<float>(i), -1.f * i), push);
  d.Flush(push);
  ASSERT_EQ(out.size(), 5u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_DOUBLE_EQ(out[static_cast<size_t>(i)].t, 0.001 * i);
    EXPECT_EQ(out[static_cast<size_t>(i)].v[1], -1.f * i);
  }
}

TEST(PlotDecimator, BucketsKeepEachChannelsMinimumAndMaximum) {
  PlotDecimator d;
  d.SetTicksPerBucket(4);
  std::vector<ui::PlotSample> out;
  const auto push = [&](const ui::PlotSample& s) { out.push_back(s); };
  // Channel 0 spikes up at tick 1 and down at tick 6; channel 1 falls steadily.
  const float a[10] = {0, 9, 0, 0, 0, 0, -7, 0, 1, 2};
  for (int i = 0; i < 10; ++i) d.Add(Sample(1, 0.001 * i, a[i], 100.f - i), push);
  EXPECT_EQ(out.size(), 4u);  // two full buckets, the third open
  d.Flush(push);
  ASSERT_EQ(out.size(), 6u);
  // Bucket [0, 3]: min at t0, max at t3.
  EXPECT_DOUBLE_EQ(out[0].t, 0.000);
  EXPECT_DOUBLE_EQ(out[1].t, 0.003);
  EXPECT_EQ(out[0].v[0], 0.f);
  EXPECT_EQ(out[1].v[0], 9.f);
  EXPECT_EQ(out[0].v[1], 97.f);
  EXPECT_EQ(out[1].v[1], 100.f);
  // Bucket [4, 7] holds the downward spike.
  EXPECT_EQ(out[2].v[0], -7.f);
  EXPECT_EQ(out[3].v[0], 0.f);
  // The open bucket [8, 9], flushed.
  EXPECT_DOUBLE_EQ(out[4].t, 0.008);
  EXPECT_DOUBLE_EQ(out[5].t, 0.009);
  EXPECT_EQ(out[4].v[0], 1.f);
  EXPECT_EQ(out[5].v[0], 2.f);
}

TEST(PlotDecimator, ABucketNeverSpansTwoRuns) {
  PlotDecimator d;
  d.SetTicksPerBucket(8);
  std::vector<ui::PlotSample> out;
  const auto push = [&](const ui::PlotSample& s) { out.push_back(s); };
  for (int i = 0; i < 3; ++i) d.Add(Sample(1, 0.001 * i, 5.f, 5.f), push);
  d.Add(Sample(2, 0.0, 1.f, 1.f), push);  // a new run (reset, loop): the old bucket goes first
  d.Flush(push);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].run, 1u);
  EXPECT_EQ(out[1].run, 1u);
  EXPECT_EQ(out[2].run, 2u);
  EXPECT_DOUBLE_EQ(out[2].t, 0.0);
}

TEST(PlotDecimator, TicksPerBucketKeepsTheWindowsSampleRateBounded) {
  EXPECT_EQ(PlotDecimator::TicksPerBucket(1000.0), 1);  // 1x at 1 kHz: every tick
  EXPECT_EQ(PlotDecimator::TicksPerBucket(0.0), 1);
  EXPECT_EQ(PlotDecimator::TicksPerBucket(NAN), 1);
  EXPECT_EQ(PlotDecimator::TicksPerBucket(80000.0), 40);  // 80x: 2000 buckets per second
  EXPECT_EQ(PlotDecimator::TicksPerBucket(80001.0), 41);
  EXPECT_EQ(PlotDecimator::TicksPerBucket(1e12), 1000);
}

}  // namespace
