#include "core/quantile_sketch.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace mocap {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Buckets added beyond the one needed when a store grows: a range found a value at a time is
// not copied at every step.
constexpr int kGrowthSlack = 32;

}  // namespace

QuantileSketch::QuantileSketch(double relative_accuracy) : relative_accuracy_(relative_accuracy) {
  MOCAP_CHECK(relative_accuracy > 0 && relative_accuracy <= 0.5);
  gamma_ = (1 + relative_accuracy) / (1 - relative_accuracy);
  log_gamma_ = std::log(gamma_);
  min_index_ = IndexOf(kMinMagnitude);
  max_index_ = IndexOf(kMaxMagnitude);
}

int QuantileSketch::IndexOf(double magnitude) const {
  return static_cast<int>(std::ceil(std::log(magnitude) / log_gamma_));
}

double QuantileSketch::ValueOf(int index) const {
  return 2 * std::exp(index * log_gamma_) / (gamma_ + 1);
}

void QuantileSketch::Store::Add(int index, uint64_t n, int min_index, int max_index) {
  total += n;
  if (counts.empty()) {
    offset = index;
    counts.assign(1, 0);
  }
  const int end = offset + static_cast<int>(counts.size());
  if (index < offset || index >= end) {
    // A new array of exactly the span (a vector's own growth could double past the bound).
    const int new_offset = index < offset ? std::max(min_index, index - kGrowthSlack) : offset;
    const int new_end = index >= end ? std::min(max_index + 1, index + 1 + kGrowthSlack) : end;
    std::vector<uint64_t> grown(static_cast<size_t>(new_end - new_offset), 0);
    std::copy(counts.begin(), counts.end(), grown.begin() + (offset - new_offset));
    counts = std::move(grown);
    offset = new_offset;
  }
  counts[static_cast<size_t>(index - offset)] += n;
}

void QuantileSketch::Add(double value) {
  MOCAP_CHECK(std::isfinite(value));
  const double magnitude = std::abs(value);
  if (magnitude < kMinMagnitude) {
    ++zeros_;
  } else {
    const int index = std::min(IndexOf(magnitude), max_index_);
    (value > 0 ? positive_ : negative_).Add(index, 1, min_index_, max_index_);
  }
  min_ = count_ == 0 ? value : std::min(min_, value);
  max_ = count_ == 0 ? value : std::max(max_, value);
  ++count_;
  sum_ += value;
  sum_of_squares_ += value * value;
}

void QuantileSketch::Merge(const QuantileSketch& other) {
  MOCAP_CHECK(other.relative_accuracy_ == relative_accuracy_);
  if (other.count_ == 0) return;
  for (const auto& [mine, theirs] :
       {std::pair{&positive_, &other.positive_}, std::pair{&negative_, &other.negative_}}) {
    for (size_t k = 0; k < theirs->counts.size(); ++k) {
      if (theirs->counts[k] > 0)
        mine->Add(theirs->offset + static_cast<int>(k), theirs->counts[k], min_index_, max_index_);
    }
  }
  zeros_ += other.zeros_;
  min_ = count_ == 0 ? other.min_ : std::min(min_, other.min_);
  max_ = count_ == 0 ? other.max_ : std::max(max_, other.max_);
  count_ += other.count_;
  sum_ += other.sum_;
  sum_of_squares_ += other.sum_of_squares_;
}

double QuantileSketch::min() const { return count_ > 0 ? min_ : kNaN; }
double QuantileSketch::max() const { return count_ > 0 ? max_ : kNaN; }
double QuantileSketch::Mean() const { return count_ > 0 ? sum_ / static_cast<double>(count_) : 0; }
double QuantileSketch::Rms() const {
  return count_ > 0 ? std::sqrt(sum_of_squares_ / static_cast<double>(count_)) : 0;
}

double QuantileSketch::Quantile(double q) const {
  MOCAP_CHECK(q >= 0 && q <= 1);
  if (count_ == 0) return kNaN;
  return ValueAtRank(std::min(count_ - 1, static_cast<int64_t>(q * static_cast<double>(count_))));
}

double QuantileSketch::ValueAtRank(int64_t rank) const {
  if (count_ == 0) return kNaN;
  rank = std::clamp<int64_t>(rank, 0, count_ - 1);
  if (rank == 0) return min_;  // kept exactly
  if (rank == count_ - 1) return max_;
  uint64_t r = static_cast<uint64_t>(rank);
  double estimate = 0;
  // Ascending values: negatives from the largest magnitude down, zeros, positives upwards.
  if (r < negative_.total) {
    for (size_t k = negative_.counts.size(); k-- > 0;) {
      if (r < negative_.counts[k]) {
        estimate = -ValueOf(negative_.offset + static_cast<int>(k));
        break;
      }
      r -= negative_.counts[k];
    }
  } else if ((r -= negative_.total) >= zeros_) {
    r -= zeros_;
    for (size_t k = 0; k < positive_.counts.size(); ++k) {
      if (r < positive_.counts[k]) {
        estimate = ValueOf(positive_.offset + static_cast<int>(k));
        break;
      }
      r -= positive_.counts[k];
    }
  }
  // The true value lies in [min, max]: clamping only brings the estimate nearer (and makes a
  // sketch of one repeated value exact).
  return std::clamp(estimate, min_, max_);
}

size_t QuantileSketch::memory_bytes() const {
  return (positive_.counts.capacity() + negative_.counts.capacity()) * sizeof(uint64_t);
}

size_t QuantileSketch::max_memory_bytes() const {
  return 2 * static_cast<size_t>(max_index_ - min_index_ + 1) * sizeof(uint64_t);
}

}  // namespace mocap
