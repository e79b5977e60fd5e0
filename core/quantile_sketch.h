#pragma once
// Streaming quantiles in bounded memory (after DDSketch, Masson et al., VLDB 2019), for the
// medians and 99th percentiles of per-frame figures (errors, stage latencies) over sessions of
// any length.
//
// Guarantee: with relative accuracy a, the value Quantile() or ValueAtRank() returns is within
// a * |x| of x, the exact order statistic of that rank, for every x with
// kMinMagnitude <= |x| <= kMaxMagnitude. Values nearer zero than kMinMagnitude count as 0 (an
// absolute error below kMinMagnitude); larger ones than kMaxMagnitude share the top bucket
// (but min() and max() are exact, the first and last ranks return them, and every estimate is
// clamped to [min(), max()]). count, sum, sum of squares, min and max are exact: the sums are
// added in the order the values came, so Rms() is bit for bit what a loop over all values gives.
//
// How: magnitudes go into logarithmic buckets (gamma^(i-1), gamma^i], gamma = (1 + a) / (1 - a);
// a bucket's every value is within a of its representative 2 gamma^i / (gamma + 1). The buckets
// are counts in a dense array spanning only the indices seen, so memory is bounded by the data's
// dynamic range (about 14 KB for three decades at 0.2%) and never exceeds max_memory_bytes()
// (positive and negative values each ln(kMaxMagnitude / kMinMagnitude) / ln(gamma) + 1 counts
// at most: 83 KB each at 0.2%), however many values are added.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace mocap {

class QuantileSketch {
 public:
  static constexpr double kDefaultRelativeAccuracy = 0.002;  // 0.2%
  static constexpr double kMinMagnitude = 1e-9;              // below: counted as zero
  static constexpr double kMaxMagnitude = 1e9;               // above: the top bucket

  // relative_accuracy in (0, 0.5]; anything else is a programmer error (aborts).
  explicit QuantileSketch(double relative_accuracy = kDefaultRelativeAccuracy);

  // A finite value (NaN or infinity aborts: callers score finite figures).
  void Add(double value);
  // Adds every value `other` holds; both must have the same relative accuracy (aborts otherwise).
  void Merge(const QuantileSketch& other);

  int64_t count() const { return count_; }
  double sum() const { return sum_; }
  double sum_of_squares() const { return sum_of_squares_; }
  double min() const;   // NaN when empty
  double max() const;   // NaN when empty
  double Mean() const;  // 0 when empty
  double Rms() const;   // sqrt(sum of squares / count); 0 when empty

  // The q-quantile, q in [0, 1], as the nearest-rank order statistic of rank
  // min(count - 1, floor(q * count)) (0-based; the median of an even count is the upper one),
  // within the guarantee. NaN when empty.
  double Quantile(double q) const;
  // The estimate of the rank-th smallest value (0-based, clamped to [0, count - 1]); NaN when
  // empty.
  double ValueAtRank(int64_t rank) const;

  double relative_accuracy() const { return relative_accuracy_; }
  // Bytes held for the buckets (what grows with the data's range, never with its count).
  size_t memory_bytes() const;
  // The most memory_bytes() can be for this relative accuracy.
  size_t max_memory_bytes() const;

 private:
  // Counts of magnitudes by bucket index, dense over [offset, offset + counts.size()).
  struct Store {
    int offset = 0;
    std::vector<uint64_t> counts;
    uint64_t total = 0;
    void Add(int index, uint64_t n, int min_index, int max_index);
  };
  int IndexOf(double magnitude) const;
  double ValueOf(int index) const;  // the bucket's representative magnitude

  double relative_accuracy_;
  double gamma_, log_gamma_;
  int min_index_, max_index_;
  Store positive_, negative_;
  uint64_t zeros_ = 0;
  int64_t count_ = 0;
  double sum_ = 0, sum_of_squares_ = 0, min_ = 0, max_ = 0;
};

}  // namespace mocap
