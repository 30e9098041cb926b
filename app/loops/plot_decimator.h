// The scopes' samples as fast as possible: a min/max decimation of the ticks. At 80x real time
// the loop steps 80,000 ticks per second; pushing each into the window's history cost its
// render thread most of a core (measured: 73 % of its time in SignalHistory::Push), which it
// then took from the loop. Per bucket of k ticks the scopes get two samples: each channel's
// minimum over the bucket at the bucket's first time, and its maximum at its last time, so every
// extreme shows (the scope draws min/max per pixel column anyway). k = 1: every tick as is.
// SimLoop sizes k from the rate of each batch of ticks, and doubles it while the ring to the
// window is more than half full (the window's first frames, a stall), so as not to drop any.
#pragma once

#include <algorithm>
#include <cmath>

#include "ui/exchange/snapshot.h"

namespace armlab::gui {

class PlotDecimator {
 public:
  // Buckets per wall second the window is sent at most (two samples each).
  static constexpr double kBucketsPerSecond = 2000.0;

  // Ticks per bucket for a loop that steps `ticks_per_second` ticks per wall second.
  static int TicksPerBucket(double ticks_per_second) {
    if (!(ticks_per_second > kBucketsPerSecond)) return 1;
    return static_cast<int>(std::min(1000.0, std::ceil(ticks_per_second / kBucketsPerSecond)));
  }

  // Takes effect from the next bucket.
  void SetTicksPerBucket(int k) { k_ = std::max(1, k); }
  int ticks_per_bucket() const { return k_; }

  // One tick's sample; `out(sample)` receives what is complete.
  template <class Out>
  void Add(const ui::PlotSample& s, Out&& out) {
    if (n_ > 0 && (s.run != min_.run || s.n != min_.n)) Flush(out);  // a bucket is one run's
    if (k_ <= 1 && n_ == 0) {
      out(s);
      return;
    }
    if (n_ == 0) {
      min_ = s;
      max_ = s;
      bucket_k_ = k_;
    } else {
      max_.t = s.t;
      for (int i = 0; i < s.n; ++i) {
        const auto u = static_cast<size_t>(i);
        min_.v[u] = std::min(min_.v[u], s.v[u]);
        max_.v[u] = std::max(max_.v[u], s.v[u]);
      }
    }
    if (++n_ >= bucket_k_) Flush(out);
  }

  // Sends the open bucket (one sample when it holds one tick).
  template <class Out>
  void Flush(Out&& out) {
    if (n_ == 0) return;
    out(min_);
    if (n_ > 1) out(max_);
    n_ = 0;
  }

 private:
  int k_ = 1, bucket_k_ = 1, n_ = 0;
  ui::PlotSample min_, max_;
};

}  // namespace armlab::gui
