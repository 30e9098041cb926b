// The scope's data structures: min/max over the block pyramid equals a brute-force scan; the
// ring keeps the newest samples; the SPSC ring hands items over in order and counts drops.
#include "ui/scope.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <thread>

#include "ui/exchange/snapshot.h"

namespace armlab::ui {
namespace {

TEST(SignalHistory, MinMaxMatchesBruteForce) {
  SignalHistory h(3, 1 << 12);
  std::mt19937 rng(7);
  std::normal_distribution<float> n(0.f, 1.f);
  std::vector<std::array<float, 3>> all;
  for (int k = 0; k < 10000; ++k) {  // wraps the 4096-sample ring twice
    std::array<float, 3> v = {n(rng), n(rng) * 10.f, static_cast<float>(k)};
    all.push_back(v);
    h.Push(k * 0.001, v.data());
  }
  EXPECT_EQ(h.end(), 10000u);
  EXPECT_EQ(h.begin(), 10000u - 4096u);
  std::uniform_int_distribution<size_t> pick(h.begin(), h.end() - 1);
  for (int trial = 0; trial < 2000; ++trial) {
    size_t i0 = pick(rng), i1 = pick(rng);
    if (i0 > i1) std::swap(i0, i1);
    ++i1;
    for (int ch = 0; ch < 3; ++ch) {
      float mn, mx;
      h.MinMax(ch, i0, i1, mn, mx);
      float bmn = all[i0][static_cast<size_t>(ch)], bmx = bmn;
      for (size_t i = i0; i < i1; ++i) {
        bmn = std::min(bmn, all[i][static_cast<size_t>(ch)]);
        bmx = std::max(bmx, all[i][static_cast<size_t>(ch)]);
      }
      ASSERT_EQ(mn, bmn) << "range " << i0 << ".." << i1 << " channel " << ch;
      ASSERT_EQ(mx, bmx) << "range " << i0 << ".." << i1 << " channel " << ch;
    }
  }
}

TEST(SignalHistory, PartialBlockAtTheEnd) {
  SignalHistory h(1, 1 << 10);
  for (int k = 0; k < 300; ++k) {  // 256 + 44: the last 256-block is partial
    const float v = k == 290 ? 99.f : static_cast<float>(k % 7);
    h.Push(k, &v);
  }
  float mn, mx;
  h.MinMax(0, 0, 300, mn, mx);
  EXPECT_EQ(mx, 99.f);
  EXPECT_EQ(mn, 0.f);
  h.MinMax(0, 256, 290, mn, mx);
  EXPECT_EQ(mx, 6.f);
}

// A branch of the timeline cuts the live history back and pushes the new continuation: the
// blocks the cut falls inside of forget the dropped samples' extremes.
TEST(SignalHistory, TruncateThenPushKeepsTheBlocksExact) {
  SignalHistory h(1, 1 << 10);
  std::vector<float> all;
  for (int k = 0; k < 600; ++k) {
    const float v = k >= 300 ? 1000.f + static_cast<float>(k) : static_cast<float>(k % 5);
    all.push_back(v);
    h.Push(k, &v);
  }
  h.Truncate(300);  // inside a 16-block (300 = 18 x 16 + 12) and a 256-block
  EXPECT_EQ(h.end(), 300u);
  all.resize(300);
  for (int k = 300; k < 700; ++k) {
    const float v = -static_cast<float>(k % 3);
    all.push_back(v);
    h.Push(k, &v);
  }
  for (size_t i0 : {0u, 256u, 288u, 290u}) {
    for (size_t i1 : {301u, 304u, 512u, 700u}) {
      float mn, mx;
      h.MinMax(0, i0, i1, mn, mx);
      EXPECT_EQ(mx, *std::max_element(all.begin() + long(i0), all.begin() + long(i1)))
          << i0 << ".." << i1;
      EXPECT_EQ(mn, *std::min_element(all.begin() + long(i0), all.begin() + long(i1)))
          << i0 << ".." << i1;
    }
  }
}

TEST(SignalHistory, LowerBoundAndClear) {
  SignalHistory h(1, 1 << 8);
  for (int k = 0; k < 1000; ++k) {
    const float v = 0.f;
    h.Push(k * 0.01, &v);
  }
  EXPECT_EQ(h.LowerBound(9.0), 900u);
  EXPECT_EQ(h.LowerBound(-1.0), h.begin());
  EXPECT_EQ(h.LowerBound(100.0), h.end());
  EXPECT_NEAR(h.Time(h.LowerBound(9.955)), 9.96, 1e-12);
  h.Clear();
  EXPECT_EQ(h.begin(), h.end());
}

TEST(NiceStep, OneTwoFive) {
  EXPECT_DOUBLE_EQ(NiceStep(10.0, 5), 2.0);
  EXPECT_DOUBLE_EQ(NiceStep(1.0, 4), 0.2);
  EXPECT_DOUBLE_EQ(NiceStep(60.0, 6), 10.0);
  EXPECT_NEAR(NiceStep(0.003, 3), 0.001, 1e-15);
  EXPECT_DOUBLE_EQ(NiceStep(0.0, 3), 1.0);
}

TEST(SpscRing, OrderAndDrops) {
  SpscRing<int, 8> r;
  for (int i = 0; i < 10; ++i) r.Push(i);
  EXPECT_EQ(r.dropped(), 2u);
  int v = -1;
  for (int i = 0; i < 8; ++i) {
    ASSERT_TRUE(r.Pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(r.Pop(v));
}

TEST(SpscRing, TwoThreads) {
  static SpscRing<int64_t, 256> r;
  constexpr int64_t kN = 50000;
  std::thread producer([] {
    for (int64_t i = 0; i < kN;) {
      if (r.Push(i)) {
        ++i;
      } else {
        std::this_thread::yield();
      }
    }
  });
  int64_t expect = 0, v = 0;
  while (expect < kN) {
    if (r.Pop(v)) {
      ASSERT_EQ(v, expect);
      ++expect;
    } else {
      std::this_thread::yield();
    }
  }
  producer.join();
}

}  // namespace
}  // namespace armlab::ui
