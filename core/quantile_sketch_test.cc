#include "core/quantile_sketch.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace mocap {
namespace {

// The rank-th smallest of `values` (0-based).
double ExactAtRank(std::vector<double> values, int64_t rank) {
  std::nth_element(values.begin(), values.begin() + rank, values.end());
  return values[static_cast<size_t>(rank)];
}

// Every percentile, and the ranks the project reports (median, p99), within the guarantee.
void ExpectWithinGuarantee(const std::vector<double>& values, const QuantileSketch& sketch,
                           const std::string& what) {
  const int64_t n = static_cast<int64_t>(values.size());
  ASSERT_EQ(sketch.count(), n) << what;
  // The log of a bucket boundary may round either way: a relative 1e-12 on top of the bound.
  const double bound = sketch.relative_accuracy() * (1 + 1e-12);
  for (int percent = 0; percent <= 100; ++percent) {
    const double q = percent / 100.0;
    const double exact = ExactAtRank(values, std::min(n - 1, static_cast<int64_t>(q * n)));
    const double estimate = sketch.Quantile(q);
    const double allowed = std::abs(exact) >= QuantileSketch::kMinMagnitude
                               ? bound * std::abs(exact)
                               : QuantileSketch::kMinMagnitude;
    EXPECT_LE(std::abs(estimate - exact), allowed)
        << what << ": q " << q << " exact " << exact << " estimate " << estimate;
  }
}

// What Rms() must equal bit for bit: the loop the scorers ran over all values.
double LoopRms(const std::vector<double>& values) {
  double s = 0;
  for (double x : values) s += x * x;
  return std::sqrt(s / values.size());
}

QuantileSketch SketchOf(const std::vector<double>& values,
                        double accuracy = QuantileSketch::kDefaultRelativeAccuracy) {
  QuantileSketch sketch(accuracy);
  for (double v : values) sketch.Add(v);
  return sketch;
}

TEST(QuantileSketch, NormalValuesOfBothSignsWithinTheRelativeAccuracy) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> normal(0.5, 1.0);
  std::vector<double> values(100000);
  for (double& v : values) v = normal(rng);
  ExpectWithinGuarantee(values, SketchOf(values), "normal");
  ExpectWithinGuarantee(values, SketchOf(values, 0.01), "normal at 1%");
}

TEST(QuantileSketch, LognormalErrorsWithinTheRelativeAccuracy) {
  std::mt19937_64 rng(2);
  std::lognormal_distribution<double> lognormal(std::log(0.4), 0.8);  // like marker errors in mm
  std::vector<double> values(200000);
  for (double& v : values) v = lognormal(rng);
  ExpectWithinGuarantee(values, SketchOf(values), "lognormal");
}

TEST(QuantileSketch, OutliersDoNotSpoilTheOtherQuantiles) {
  std::mt19937_64 rng(3);
  std::exponential_distribution<double> latency(10.0);  // ms
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> values(50000);
  for (double& v : values) v = u(rng) < 0.02 ? 1e4 * (1 + u(rng)) : 0.05 + latency(rng);
  ExpectWithinGuarantee(values, SketchOf(values), "outliers");
}

TEST(QuantileSketch, TheGuaranteeIsTight) {
  // A coarse sketch really is off by up to its accuracy (so the checks above could fail).
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(1, 2);
  std::vector<double> values(10000);
  for (double& v : values) v = u(rng);
  const QuantileSketch sketch = SketchOf(values, 0.05);
  double worst = 0;
  for (int percent = 1; percent < 100; ++percent) {
    const double exact = ExactAtRank(values, static_cast<int64_t>(percent / 100.0 * values.size()));
    worst = std::max(worst, std::abs(sketch.Quantile(percent / 100.0) - exact) / exact);
  }
  EXPECT_GT(worst, 0.02);
  EXPECT_LE(worst, 0.05 * (1 + 1e-12));
}

TEST(QuantileSketch, ConstantSingleAndEmpty) {
  const std::vector<double> constant(1000, 0.7321);
  const QuantileSketch c = SketchOf(constant);
  EXPECT_EQ(c.Quantile(0), 0.7321);  // exact: every estimate is clamped to [min, max]
  EXPECT_EQ(c.Quantile(0.5), 0.7321);
  EXPECT_EQ(c.Quantile(1), 0.7321);

  const QuantileSketch single = SketchOf({-3.25});
  EXPECT_EQ(single.count(), 1);
  EXPECT_EQ(single.Quantile(0.99), -3.25);
  EXPECT_EQ(single.Mean(), -3.25);

  const QuantileSketch empty;
  EXPECT_EQ(empty.count(), 0);
  EXPECT_TRUE(std::isnan(empty.Quantile(0.5)));
  EXPECT_TRUE(std::isnan(empty.min()));
  EXPECT_TRUE(std::isnan(empty.max()));
  EXPECT_EQ(empty.Mean(), 0);
  EXPECT_EQ(empty.Rms(), 0);
}

TEST(QuantileSketch, ZerosAndTinyValuesCountAsZero) {
  std::vector<double> values;
  for (int k = 0; k < 300; ++k) values.push_back(0.0);
  for (int k = 0; k < 300; ++k) values.push_back(1e-12 * k);
  for (int k = 0; k < 400; ++k) values.push_back(1.0 + k);
  const QuantileSketch sketch = SketchOf(values);
  EXPECT_EQ(sketch.Quantile(0), 0);
  EXPECT_LE(sketch.Quantile(0.59), QuantileSketch::kMinMagnitude);
  ExpectWithinGuarantee(values, sketch, "zeros");
}

TEST(QuantileSketch, ValuesBeyondTheRangeKeepExactExtremes) {
  const QuantileSketch sketch = SketchOf({1.0, 2.0, 5e12, 7e15});
  EXPECT_EQ(sketch.Quantile(1), 7e15);
  EXPECT_EQ(sketch.max(), 7e15);
  EXPECT_EQ(sketch.min(), 1.0);
  EXPECT_NEAR(sketch.Quantile(0.25), 2.0, 2.0 * sketch.relative_accuracy());
}

TEST(QuantileSketch, RanksFollowTheNearestRankConvention) {
  // Quantile(q) is rank floor(q n): the scorers' p99 (nth_element at 0.99 n) and the upper median.
  const QuantileSketch sketch = SketchOf({1, 2, 3, 4});
  EXPECT_NEAR(sketch.Quantile(0.5), 3, 3 * sketch.relative_accuracy());
  EXPECT_NEAR(sketch.ValueAtRank(1), 2, 2 * sketch.relative_accuracy());
  EXPECT_EQ(sketch.ValueAtRank(-5), 1);  // clamped to the ranks there are
  EXPECT_EQ(sketch.ValueAtRank(99), 4);
}

TEST(QuantileSketch, CountSumsAndExtremesAreExact) {
  std::mt19937_64 rng(5);
  std::lognormal_distribution<double> lognormal(0, 1.5);
  std::vector<double> values(30000);
  for (double& v : values) v = lognormal(rng);
  const QuantileSketch sketch = SketchOf(values);
  double sum = 0, sum_sq = 0;
  for (double v : values) {
    sum += v;
    sum_sq += v * v;
  }
  EXPECT_EQ(sketch.count(), 30000);
  EXPECT_EQ(sketch.sum(), sum);
  EXPECT_EQ(sketch.sum_of_squares(), sum_sq);
  EXPECT_EQ(sketch.Rms(), LoopRms(values));
  EXPECT_EQ(sketch.Mean(), sum / 30000);
  EXPECT_EQ(sketch.min(), *std::min_element(values.begin(), values.end()));
  EXPECT_EQ(sketch.max(), *std::max_element(values.begin(), values.end()));
}

TEST(QuantileSketch, MemoryStaysBoundedOverTenMillionValues) {
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> log10_value(-3, 3);
  QuantileSketch sketch;
  for (int k = 0; k < 100000; ++k) sketch.Add(std::pow(10.0, log10_value(rng)));
  const size_t after_100k = sketch.memory_bytes();
  for (int k = 0; k < 9900000; ++k) sketch.Add(std::pow(10.0, log10_value(rng)));
  EXPECT_EQ(sketch.count(), 10000000);
  EXPECT_EQ(sketch.memory_bytes(), after_100k);  // six decades: the range was covered already
  EXPECT_LT(after_100k, 30000u);                 // six decades at 0.2%: 3450 buckets
  // Values of every magnitude: still within the fixed bound.
  for (double v : {1e-300, 1e-9, 1e300, -1e300, -1e-5, 0.0}) sketch.Add(v);
  EXPECT_LE(sketch.memory_bytes(), sketch.max_memory_bytes());
  EXPECT_LT(sketch.max_memory_bytes(), 200000u);
}

TEST(QuantileSketch, MergedSketchesAreTheSketchOfAllValues) {
  std::mt19937_64 rng(7);
  std::lognormal_distribution<double> small(std::log(0.3), 0.5), large(std::log(20), 0.3);
  std::normal_distribution<double> signed_values(0, 2);
  std::vector<double> a(20000), b(15000);
  for (double& v : a) v = small(rng);
  for (size_t k = 0; k < b.size(); ++k) b[k] = k % 3 == 0 ? signed_values(rng) : large(rng);
  std::vector<double> all = a;
  all.insert(all.end(), b.begin(), b.end());
  QuantileSketch merged = SketchOf(a);
  merged.Merge(SketchOf(b));
  const QuantileSketch whole = SketchOf(all);
  EXPECT_EQ(merged.count(), whole.count());
  EXPECT_EQ(merged.min(), whole.min());
  EXPECT_EQ(merged.max(), whole.max());
  EXPECT_NEAR(merged.sum(), whole.sum(), 1e-9 * std::abs(whole.sum()) + 1e-9);
  for (int percent = 0; percent <= 100; ++percent)
    EXPECT_EQ(merged.Quantile(percent / 100.0), whole.Quantile(percent / 100.0));
  ExpectWithinGuarantee(all, merged, "merged");
  QuantileSketch into_empty;
  into_empty.Merge(merged);
  EXPECT_EQ(into_empty.Quantile(0.99), merged.Quantile(0.99));
  EXPECT_EQ(into_empty.min(), merged.min());
}

}  // namespace
}  // namespace mocap
