// The reconstruction score on frames of the ring rig whose answer is known: points off their
// markers by drawn distances give that RMSE, the oracle triangulates the true images, ghosts,
// swaps (within and across subjects), missing markers and filled gaps of each length are counted
// as defined, and a figure over nothing is NaN.

#include "scenarios/reconstruction_score.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "sim/studio.h"

namespace mocap::scenarios {
namespace {

constexpr double kReconFps = 100;

// One frame of markers near the volume's centre, each seen by every camera (exact images, plus
// `noise_px`), tracked measured where the truth is.
struct ReconFrame {
  sim::GroundTruthFrame truth;
  recon::ObservationFrame detections;
  recon::TrackedFrame tracked;
};

Eigen::Vector3d ReconDirection(std::mt19937_64* rng) {
  std::normal_distribution<double> n(0, 1);
  return Eigen::Vector3d{n(*rng), n(*rng), n(*rng)}.normalized();
}

ReconFrame ReconRandomFrame(const recon::Rig& rig, int markers, double noise_px,
                            std::mt19937_64* rng) {
  std::uniform_real_distribution<double> place(-0.5, 0.5);
  std::normal_distribution<double> noise(0, noise_px);
  ReconFrame f;
  for (int i = 0; i < markers; ++i)
    f.truth.marker_world.push_back(Eigen::Vector3d{place(*rng), place(*rng), 1 + place(*rng)});
  f.truth.views.assign(rig.cameras.size(), std::vector<sim::MarkerView>(markers));
  f.detections.cameras.assign(rig.cameras.size(), {});
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    for (int i = 0; i < markers; ++i) {
      sim::MarkerView& v = f.truth.views[c][i];
      const auto px = rig.cameras[c].Project(f.truth.marker_world[i]);
      v.in_view = v.visible = px.has_value();
      v.visible_fraction = 1;
      if (!px) continue;
      v.pixel = *px;
      f.detections.cameras[c].push_back({*px + Eigen::Vector2d{noise(*rng), noise(*rng)}, false});
    }
  }
  f.tracked.markers.resize(markers);
  for (int i = 0; i < markers; ++i) {
    f.tracked.markers[i].state = recon::MarkerState::kMeasured;
    f.tracked.markers[i].position = f.truth.marker_world[i];
  }
  return f;
}

class ReconstructionScore : public ::testing::Test {
 protected:
  const recon::Rig rig_ = sim::MakeRingRig({});
};

TEST_F(ReconstructionScore, PointsOffByDrawnDistancesGiveTheirRmseAndTheOracleTheTrueImages) {
  std::mt19937_64 rng(111);
  std::uniform_real_distribution<double> off(0.5, 4.0);  // mm, inside the 10 mm match
  const int markers = 8, frames = 40;
  ReconstructionScorer scorer(rig_, markers, kReconFps);
  double sq = 0;
  for (int k = 0; k < frames; ++k) {
    ReconFrame f = ReconRandomFrame(rig_, markers, 0.0, &rng);
    for (auto& m : f.tracked.markers) {
      const double e = off(rng);
      m.position += 0.001 * e * ReconDirection(&rng);
      sq += e * e;
    }
    scorer.Add(f.truth, f.detections, f.tracked);
  }
  const ReconstructionMetrics m = scorer.Metrics();
  const int64_t pairs = markers * frames;
  EXPECT_EQ(m.frames, frames);
  EXPECT_EQ(m.eligible, pairs);
  EXPECT_EQ(m.recalled, pairs);
  EXPECT_EQ(m.scored, pairs);
  EXPECT_EQ(m.recall, 1.0);
  EXPECT_NEAR(m.rmse_mm, std::sqrt(sq / pairs), 1e-9);
  EXPECT_LE(m.p99_mm, 4.0 * 1.003);
  EXPECT_GE(m.p99_mm, 3.5);
  // Exact images: the oracle's triangulation is exact.
  EXPECT_LT(m.oracle_rmse_mm, 1e-4);
  EXPECT_GT(m.crlb_trace_m2_per_px2, 0);
  EXPECT_EQ(m.accuracy, 1.0);
  EXPECT_EQ(m.macro_f1, 1.0);
  EXPECT_EQ(m.ghosts, 0);
  EXPECT_EQ(m.ghosts_per_frame, 0.0);
  EXPECT_EQ(m.swaps, 0);
  EXPECT_EQ(m.missing, 0);
  EXPECT_TRUE(std::isnan(m.filled_rmse_mm));
}

TEST_F(ReconstructionScore, GhostsStrangersAndWrongPointsAreClassifiedAsDefined) {
  std::mt19937_64 rng(112);
  const int markers = 6, frames = 20;
  // Markers 0-5 are scored; the truth also has a seventh (another subject's).
  ReconstructionScorer scorer(rig_, markers, kReconFps);
  int64_t ghosts = 0, wrong = 0, on_marker = 0;
  for (int k = 0; k < frames; ++k) {
    ReconFrame f = ReconRandomFrame(rig_, markers + 1, 0.0, &rng);
    f.tracked.markers.resize(markers);
    // Far from every marker: ghosts.
    const int count = k % 3;
    for (int g = 0; g < count; ++g) f.tracked.unlabeled.push_back({Eigen::Vector3d(3, 3, 3 + g)});
    ghosts += count;
    // On the unscored marker: neither a ghost nor a label's.
    f.tracked.unlabeled.push_back({f.truth.marker_world[markers] + Eigen::Vector3d(0.002, 0, 0)});
    // A scored marker left unlabeled: a point of that class called a ghost.
    if (k % 4 == 0) {
      f.tracked.unlabeled.push_back({f.truth.marker_world[2]});
      ++on_marker;
    }
    // A label 5 cm off its marker: a ghost called marker 1.
    if (k % 5 == 0) {
      f.tracked.markers[1].position += Eigen::Vector3d(0.05, 0, 0);
      ++wrong;
    }
    scorer.Add(f.truth, f.detections, f.tracked);
  }
  const ReconstructionMetrics m = scorer.Metrics();
  const int64_t labeled = markers * frames;
  EXPECT_EQ(m.ghosts, ghosts + wrong);
  EXPECT_EQ(m.points, labeled + ghosts + on_marker);
  EXPECT_NEAR(m.ghosts_per_frame, static_cast<double>(ghosts + wrong) / frames, 1e-12);
  EXPECT_NEAR(m.accuracy, static_cast<double>(labeled - wrong + ghosts) / m.points, 1e-12);
  EXPECT_EQ(m.recalled, labeled - wrong);
  EXPECT_NEAR(m.recall, static_cast<double>(labeled - wrong) / labeled, 1e-12);
  EXPECT_LT(m.macro_f1, 1.0);
  EXPECT_EQ(m.swaps, 0);  // a point on no marker is no swap
}

TEST_F(ReconstructionScore, ASwapIsCountedOnceWhenItHappensAndAcrossSubjectsApart) {
  std::mt19937_64 rng(113);
  const int markers = 6;
  // Two subjects of three markers each.
  ReconstructionScorer scorer(rig_, markers, kReconFps, 0, 3);
  for (int k = 0; k < 30; ++k) {
    ReconFrame f = ReconRandomFrame(rig_, markers, 0.0, &rng);
    auto& t = f.tracked.markers;
    if (k >= 5 && k < 10) std::swap(t[0].position, t[1].position);  // within subject 1, five frames
    if (k >= 20 && k < 22) std::swap(t[2].position, t[4].position);  // across the subjects
    scorer.Add(f.truth, f.detections, f.tracked);
  }
  const ReconstructionMetrics m = scorer.Metrics();
  // Each swap turns two labels onto each other's markers, once.
  EXPECT_EQ(m.swaps, 4);
  EXPECT_EQ(m.cross_subject_swaps, 2);
  EXPECT_EQ(m.recalled, 30 * markers - 2 * 5 - 2 * 2);
}

TEST_F(ReconstructionScore, FilledGapsAreScoredByTheirLength) {
  std::mt19937_64 rng(114);
  const int markers = 3;
  ReconstructionScorer scorer(rig_, markers, kReconFps);
  // Marker 0: gaps of 4 frames (40 ms) and 30 frames (0.3 s), filled 2 mm and 3 mm off; marker 1:
  // 80 frames (0.8 s) 5 mm off, still open at the end; marker 2: missing for 10 frames.
  const int frames = 120;
  for (int k = 0; k < frames; ++k) {
    ReconFrame f = ReconRandomFrame(rig_, markers, 0.0, &rng);
    auto& t = f.tracked.markers;
    if (k >= 10 && k < 14) {
      t[0].state = recon::MarkerState::kFilled;
      t[0].position += 0.002 * ReconDirection(&rng);
    }
    if (k >= 50 && k < 80) {
      t[0].state = recon::MarkerState::kFilled;
      t[0].position += 0.003 * ReconDirection(&rng);
    }
    if (k >= frames - 80) {
      t[1].state = recon::MarkerState::kFilled;
      t[1].position += 0.005 * ReconDirection(&rng);
    }
    if (k >= 20 && k < 30) t[2].state = recon::MarkerState::kMissing;
    scorer.Add(f.truth, f.detections, f.tracked);
  }
  const ReconstructionMetrics m = scorer.Metrics();
  EXPECT_EQ(m.frames_filled, 4 + 30 + 80);
  EXPECT_EQ(m.filled_short, 4);
  EXPECT_EQ(m.filled_medium, 4 + 30);
  EXPECT_NEAR(m.filled_rmse_short_mm, 2.0, 1e-9);
  EXPECT_NEAR(m.filled_rmse_medium_mm, std::sqrt((4 * 4.0 + 30 * 9.0) / 34), 1e-9);
  EXPECT_NEAR(m.filled_rmse_mm, std::sqrt((4 * 4.0 + 30 * 9.0 + 80 * 25.0) / 114), 1e-9);
  EXPECT_EQ(m.missing, 10);
  EXPECT_EQ(m.eligible, frames * markers);
  EXPECT_EQ(m.recalled, frames * markers - 34 - 80 - 10);
  // Metrics closes the open gap on a copy: asking again gives the same, and the gap goes on.
  EXPECT_EQ(scorer.Metrics().frames_filled, m.frames_filled);
}

TEST_F(ReconstructionScore, FiguresOverNothingAreNaN) {
  const ReconstructionMetrics m = ReconstructionScorer(rig_, 4, kReconFps).Metrics();
  EXPECT_EQ(m.frames, 0);
  for (const double v : {m.rmse_mm, m.p99_mm, m.oracle_rmse_mm, m.recall, m.ghosts_per_frame,
                         m.accuracy, m.macro_f1, m.crlb_trace_m2_per_px2, m.filled_rmse_mm,
                         m.filled_rmse_short_mm, m.filled_rmse_medium_mm}) {
    EXPECT_TRUE(std::isnan(v)) << v;
  }
  // Markers seen by fewer than two cameras are not eligible: recall over nothing.
  std::mt19937_64 rng(115);
  ReconstructionScorer scorer(rig_, 2, kReconFps);
  ReconFrame f = ReconRandomFrame(rig_, 2, 0.0, &rng);
  for (size_t c = 1; c < f.truth.views.size(); ++c) {
    for (auto& v : f.truth.views[c]) v.visible = false;
  }
  scorer.Add(f.truth, f.detections, f.tracked);
  EXPECT_EQ(scorer.Metrics().eligible, 0);
  EXPECT_TRUE(std::isnan(scorer.Metrics().recall));
}

}  // namespace
}  // namespace mocap::scenarios
