// The centroid score on random frames whose answer is known: each view in sight matched to the
// point placed near it (not to decoys, merged points or points too far), recall and the error
// statistics against their definitions, and the bias and noise of drawn errors recovered.

#include "scenarios/centroid_score.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace mocap::scenarios {
namespace {

// What the scorer should find, summed by hand.
struct CentroidExpected {
  int64_t views = 0, matched = 0, whole = 0, points = 0;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double sum_sq = 0, partial_sq = 0;
};

// A frame of `cameras` x `markers` views on a grid 20 px apart (so that only the point placed for
// a view can be within 2 px of it); the points handed over cover `point_cameras` of the cameras.
void CentroidRandomFrame(int cameras, int point_cameras, int markers, std::mt19937_64* rng,
                         sim::GroundTruthFrame* truth, recon::ObservationFrame* points,
                         CentroidExpected* expected) {
  std::uniform_real_distribution<double> u(0, 1), error(-1.3, 1.3), jitter(-3, 3);
  truth->views.assign(cameras, std::vector<sim::MarkerView>(markers));
  points->cameras.assign(point_cameras, {});
  for (int c = 0; c < cameras; ++c) {
    for (int m = 0; m < markers; ++m) {
      sim::MarkerView& v = truth->views[c][m];
      v.pixel =
          Eigen::Vector2d{20.0 * (m % 10) + 30 + jitter(*rng), 20.0 * (m / 10) + 30 + jitter(*rng)};
      v.visible = u(*rng) < 0.85;
      v.merged = u(*rng) < 0.1;
      v.visible_fraction = u(*rng) < 0.7 ? 1.0f : 0.5f + 0.4f * static_cast<float>(u(*rng));
      const bool scored = v.visible && !v.merged;
      expected->views += scored;
      if (c >= point_cameras) continue;
      const double draw = u(*rng);
      if (draw < 0.15) continue;  // not detected
      recon::ImagePoint p;
      if (draw < 0.2) {
        p.pixel = v.pixel + Eigen::Vector2d(0.3, 0.2);
        p.merged = true;  // a merged blob beside it: not its centroid
      } else if (draw < 0.25) {
        p.pixel = v.pixel + Eigen::Vector2d(2.1, 0.0);  // just beyond the match radius
      } else {
        const Eigen::Vector2d e{error(*rng), error(*rng)};
        p.pixel = v.pixel + e;
        if (scored && e.norm() < 2.0) {
          ++expected->matched;
          if (v.visible_fraction < 1) {
            expected->partial_sq += e.squaredNorm();
          } else {
            ++expected->whole;
            expected->sum += e;
            expected->sum_sq += e.squaredNorm();
          }
        }
      }
      points->cameras[c].push_back(p);
    }
    if (c < point_cameras) {
      // A decoy far from every view (a reflection).
      points->cameras[c].push_back({Eigen::Vector2d(900, 900), false});
    }
  }
  for (const auto& camera : points->cameras)
    expected->points += static_cast<int64_t>(camera.size());
}

TEST(CentroidScore, MatchesEachViewToItsPointAndScoresThemAsDefined) {
  std::mt19937_64 rng(91);
  CentroidScorer scorer;
  CentroidExpected e;
  for (int f = 0; f < 30; ++f) {
    sim::GroundTruthFrame truth;
    recon::ObservationFrame points;
    // Sometimes fewer cameras' points than the truth's cameras: the rest's views go unmatched.
    CentroidRandomFrame(5, f % 3 == 0 ? 3 : 5, 27, &rng, &truth, &points, &e);
    scorer.Add(truth, points);
  }
  const CentroidMetrics m = scorer.Metrics();
  EXPECT_EQ(m.views, e.views);
  EXPECT_EQ(m.matched, e.matched);
  EXPECT_EQ(m.whole, e.whole);
  EXPECT_EQ(m.points, e.points);
  ASSERT_GT(e.whole, 100);
  ASSERT_GT(e.matched, e.whole);
  EXPECT_NEAR(m.recall, static_cast<double>(e.matched) / e.views, 1e-12);
  const double n = static_cast<double>(e.whole);
  EXPECT_NEAR(m.rmse_px, std::sqrt(e.sum_sq / n), 1e-12);
  EXPECT_NEAR(m.bias_px, (e.sum / n).norm(), 1e-12);
  EXPECT_NEAR(m.sigma_px, std::sqrt((e.sum_sq / n - (e.sum / n).squaredNorm()) / 2), 1e-12);
  EXPECT_NEAR(m.rmse_px_partly_hidden, std::sqrt(e.partial_sq / (e.matched - e.whole)), 1e-12);
  // The RMS splits into bias and noise: rmse^2 = bias^2 + 2 sigma^2.
  EXPECT_NEAR(m.rmse_px * m.rmse_px, m.bias_px * m.bias_px + 2 * m.sigma_px * m.sigma_px, 1e-12);
}

TEST(CentroidScore, RecoversTheBiasAndNoiseOfDrawnErrors) {
  std::mt19937_64 rng(92);
  const Eigen::Vector2d bias(0.06, -0.08);  // 0.1 px
  const double sigma = 0.05;
  std::normal_distribution<double> noise(0, sigma);
  CentroidScorer scorer;
  for (int f = 0; f < 200; ++f) {
    sim::GroundTruthFrame truth;
    recon::ObservationFrame points;
    truth.views.assign(4, std::vector<sim::MarkerView>(25));
    points.cameras.assign(4, {});
    for (int c = 0; c < 4; ++c) {
      for (int m = 0; m < 25; ++m) {
        sim::MarkerView& v = truth.views[c][m];
        v.visible = true;
        v.visible_fraction = 1;
        v.pixel = Eigen::Vector2d(25.0 * (m % 5) + 40, 25.0 * (m / 5) + 40);
        points.cameras[c].push_back(
            {v.pixel + bias + Eigen::Vector2d{noise(rng), noise(rng)}, false});
      }
    }
    scorer.Add(truth, points);
  }
  const CentroidMetrics m = scorer.Metrics();
  EXPECT_EQ(m.recall, 1.0);
  // 20000 views: the mean is known to 0.05 / sqrt(20000) px, the spread to 0.5 %.
  EXPECT_NEAR(m.bias_px, 0.1, 0.002);
  EXPECT_NEAR(m.sigma_px, sigma, 0.001);
  EXPECT_NEAR(m.rmse_px, std::sqrt(0.01 + 2 * sigma * sigma), 0.002);
  EXPECT_TRUE(std::isnan(m.rmse_px_partly_hidden));  // none partly hidden
}

TEST(CentroidScore, NothingMatchedIsNaNNotZero) {
  CentroidScorer empty;
  const CentroidMetrics none = empty.Metrics();
  EXPECT_EQ(none.views, 0);
  EXPECT_TRUE(std::isnan(none.recall));
  EXPECT_TRUE(std::isnan(none.rmse_px));
  EXPECT_TRUE(std::isnan(none.bias_px));
  EXPECT_TRUE(std::isnan(none.sigma_px));
  EXPECT_TRUE(std::isnan(none.rmse_px_partly_hidden));
  // Views in sight but no point near any: recall 0, the errors NaN.
  CentroidScorer missed;
  sim::GroundTruthFrame truth;
  truth.views.assign(2, std::vector<sim::MarkerView>(3));
  for (auto& camera : truth.views) {
    for (sim::MarkerView& v : camera) {
      v.visible = true;
      v.visible_fraction = 1;
    }
  }
  recon::ObservationFrame far;
  far.cameras.assign(2, {{Eigen::Vector2d(50, 50), false}});
  missed.Add(truth, far);
  const CentroidMetrics m = missed.Metrics();
  EXPECT_EQ(m.views, 6);
  EXPECT_EQ(m.points, 2);
  EXPECT_EQ(m.recall, 0.0);
  EXPECT_TRUE(std::isnan(m.rmse_px));
}

}  // namespace
}  // namespace mocap::scenarios
