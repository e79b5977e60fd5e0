// Reconstruction pieces on synthetic data: the assignment, correspondence (with ghosts),
// labeling from the start pose at any place, heading and height, and tracking.

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <numeric>
#include <random>

#include "core/error.h"
#include "recon/assignment.h"
#include "recon/correspondence.h"
#include "recon/marker_tracker.h"
#include "recon/tpose_labeler.h"
#include "recon/triangulation.h"
#include "sim/humanoid_model.h"
#include "sim/studio.h"
#include "sim/test_support.h"

namespace mocap::recon {
namespace {

TEST(Assignment, MatchesBruteForceAndHonoursForbiddenEntries) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 10);
  for (int trial = 0; trial < 50; ++trial) {
    const int rows = 1 + trial % 5, cols = rows + trial % 3;
    Eigen::MatrixXd cost(rows, cols);
    for (int i = 0; i < rows; ++i) {
      for (int j = 0; j < cols; ++j) cost(i, j) = u(rng) < 1.5 ? 1e30 : u(rng);
    }
    const std::vector<int> got = SolveAssignment(cost, 1e30);
    // Brute force over column permutations: most rows assigned, then least cost.
    std::vector<int> cols_perm(cols);
    std::iota(cols_perm.begin(), cols_perm.end(), 0);
    int best_n = -1;
    double best_cost = 1e300;
    do {
      int n = 0;
      double c = 0;
      for (int i = 0; i < rows; ++i) {
        if (cost(i, cols_perm[i]) < 1e30) {
          ++n;
          c += cost(i, cols_perm[i]);
        }
      }
      if (n > best_n || (n == best_n && c < best_cost - 1e-12)) {
        best_n = n;
        best_cost = c;
      }
    } while (std::next_permutation(cols_perm.begin(), cols_perm.end()));
    int n = 0;
    double c = 0;
    std::vector<bool> used(cols, false);
    for (int i = 0; i < rows; ++i) {
      if (got[i] < 0) continue;
      EXPECT_LT(cost(i, got[i]), 1e30);
      EXPECT_FALSE(used[got[i]]);
      used[got[i]] = true;
      ++n;
      c += cost(i, got[i]);
    }
    EXPECT_EQ(n, best_n) << "trial " << trial;
    EXPECT_NEAR(c, best_cost, 1e-9) << "trial " << trial;
  }
}

struct Scene {
  Rig rig = sim::MakeRingRig({});
  MarkerSet set = MarkerSet::Load(sim::RepoRoot() + "/models/markers.yaml");
  std::vector<Eigen::Vector3d> tmpl = sim::StartPoseMarkerTemplate(sim::RepoRoot() + "/models", set);
};

const Scene& TheScene() {
  static const Scene scene;
  return scene;
}

// Every point projected into every camera that frames it, with noise; `ghosts` random spots
// per camera.
ObservationFrame Observe(const Rig& rig, const std::vector<Eigen::Vector3d>& points, int ghosts, uint64_t seed,
                         double noise_px = 0.02) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, noise_px);
  std::uniform_real_distribution<double> u(0, 511);
  ObservationFrame f;
  f.cameras.resize(rig.cameras.size());
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    for (const Eigen::Vector3d& p : points) {
      const auto px = rig.cameras[c].Project(p);
      if (px && px->x() >= 0 && px->y() >= 0 && px->x() < 511 && px->y() < 511) {
        f.cameras[c].push_back({*px + Eigen::Vector2d(noise(rng), noise(rng)), false, 1.0f});
      }
    }
    for (int k = 0; k < ghosts; ++k) f.cameras[c].push_back({Eigen::Vector2d(u(rng), u(rng)), false, 1.0f});
  }
  return f;
}

TEST(Correspondence, FindsEveryMarkerAndNoGhostFromRandomSpots) {
  const Scene& s = TheScene();
  const ObservationFrame f = Observe(s.rig, s.tmpl, /*ghosts=*/3, 1);
  PreparedFrame prepared(s.rig, f);
  const std::vector<Point3D> points = FindPoints(&prepared, {});
  int matched = 0, ghosts = 0;
  for (const Point3D& p : points) {
    double best = 1e9;
    for (const Eigen::Vector3d& t : s.tmpl) best = std::min(best, (p.position - t).norm());
    if (best < 0.002) {
      ++matched;
      EXPECT_GE(p.views.size(), 3u);
      EXPECT_LT(p.residual_px, 0.1);
    } else {
      ++ghosts;
    }
  }
  EXPECT_EQ(matched, 27);
  EXPECT_EQ(ghosts, 0);
}

TEST(Correspondence, TriangulationIsExactWithoutNoise) {
  const Scene& s = TheScene();
  ObservationFrame f;
  f.cameras.resize(s.rig.cameras.size());
  const Eigen::Vector3d x(0.2, -0.3, 1.1);
  std::vector<RayView> views;
  for (size_t c = 0; c < s.rig.cameras.size(); ++c) {
    f.cameras[c].push_back({*s.rig.cameras[c].Project(x), false, 1.0f});
    views.push_back({static_cast<int>(c), 0});
  }
  PreparedFrame prepared(s.rig, f);
  const auto p = TriangulateViews(prepared, views);
  ASSERT_TRUE(p);
  EXPECT_LT((p->position - x).norm(), 1e-9);
  EXPECT_LT(p->residual_px, 1e-6);
  // The epipolar line of camera 0's image passes through camera 1's.
  const Eigen::Vector3d l = EpipolarLine(s.rig, 0, 1, prepared.ideal(0, 0));
  EXPECT_LT(std::abs(l.dot(prepared.ideal(1, 0).homogeneous())), 1e-6);
}

// A merged blob (two markers' images in one) gives two more points, its halves, after the
// frame's own: flagged as halves, each on its marker's image, and triangulating with the
// other cameras' images to its marker.
TEST(Correspondence, AMergedBlobsHalvesAreItsTwoMarkersImages) {
  const Scene& s = TheScene();
  const Eigen::Vector3d a(0.2, -0.3, 1.1), b(0.2, -0.28, 1.1);
  ObservationFrame f;
  f.cameras.resize(s.rig.cameras.size());
  for (int c : {0, 1, 2}) {
    const Eigen::Vector2d pa = *s.rig.cameras[c].Project(a), pb = *s.rig.cameras[c].Project(b);
    if (c == 0) {
      ImagePoint merged{0.5 * (pa + pb), true, 0.4f};
      merged.split_px = (0.5 * (pa - pb)).cast<float>();
      f.cameras[c].push_back(merged);
    } else {
      f.cameras[c].push_back({pa, false, 1.0f});
      f.cameras[c].push_back({pb, false, 1.0f});
    }
  }
  PreparedFrame prepared(s.rig, f);
  ASSERT_EQ(prepared.num_points(0), 3);
  EXPECT_TRUE(prepared.merged(0, 0));
  EXPECT_FALSE(prepared.split_half(0, 0));
  for (int half : {1, 2}) {
    EXPECT_FALSE(prepared.merged(0, half));
    EXPECT_TRUE(prepared.split_half(0, half));
    EXPECT_LT(prepared.roundness(0, half), 0.9f);  // never taken for a whole image
  }
  EXPECT_FALSE(prepared.split_half(1, 0));
  // Half 1 is a's image (pixel + split), half 2 b's.
  EXPECT_LT((prepared.ideal(0, 1) - *prepared.ProjectIdeal(0, a)).norm(), 0.01);
  EXPECT_LT((prepared.ideal(0, 2) - *prepared.ProjectIdeal(0, b)).norm(), 0.01);
  const auto pa = TriangulateViews(prepared, {{0, 1}, {1, 0}, {2, 0}});
  const auto pb = TriangulateViews(prepared, {{0, 2}, {1, 1}, {2, 1}});
  ASSERT_TRUE(pa && pb);
  EXPECT_LT((pa->position - a).norm(), 1e-4);
  EXPECT_LT((pb->position - b).norm(), 1e-4);
  // Both markers are found from the halves and the other cameras' images.
  const std::vector<Point3D> points = FindPoints(&prepared, {});
  int found = 0;
  for (const Point3D& p : points) found += (p.position - a).norm() < 1e-3 || (p.position - b).norm() < 1e-3;
  EXPECT_EQ(found, 2);
}

// The tracker weighs a point against its prediction through `normal` (J^T J): it must be the
// reprojection cost's curvature, weakest along two rays' bisector.
TEST(Correspondence, TriangulationNormalIsTheReprojectionCostsCurvature) {
  const Scene& s = TheScene();
  ObservationFrame f;
  f.cameras.resize(s.rig.cameras.size());
  const Eigen::Vector3d x(0.2, -0.3, 1.1);
  for (int c : {0, 1}) f.cameras[c].push_back({*s.rig.cameras[c].Project(x), false, 1.0f});
  PreparedFrame prepared(s.rig, f);
  const std::vector<RayView> views = {{0, 0}, {1, 0}};
  const auto p = TriangulateViews(prepared, views);
  ASSERT_TRUE(p);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d d = 0.001 * Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    double cost = 0;
    for (const RayView& v : views) cost += (*prepared.ProjectIdeal(v.camera, x + d) - prepared.ideal(v.camera, v.point)).squaredNorm();
    EXPECT_NEAR(cost, d.dot(p->normal * d), 0.02 * cost) << trial;
  }
  const Eigen::Vector3d bisector = ((x - s.rig.cameras[0].CenterInWorld()).normalized() +
                                    (x - s.rig.cameras[1].CenterInWorld()).normalized()).normalized();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(p->normal);
  EXPECT_GT(std::abs(eig.eigenvectors().col(0).dot(bisector)), 0.95);
}

// The start pose anywhere in the volume, facing any way, 1.5 to 2.0 m tall.
TEST(TPoseLabeler, LabelsAtAnyPlaceHeadingAndHeight) {
  const Scene& s = TheScene();
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 12; ++trial) {
    const double scale = (1.5 + 0.5 * u(rng)) / 1.70;
    const double heading = 2 * M_PI * u(rng);
    const Eigen::Vector3d at(1.2 * u(rng) - 0.6, 1.2 * u(rng) - 0.6, 0);
    const Eigen::Matrix3d r = Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    std::vector<Eigen::Vector3d> points;
    for (const auto& t : s.tmpl) points.push_back(scale * (r * t) + at);
    // Shuffled, two markers missing, one stray point.
    std::vector<int> order(points.size());
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng);
    std::vector<Eigen::Vector3d> seen;
    for (size_t k = 2; k < order.size(); ++k) seen.push_back(points[order[k]]);
    seen.push_back(at + Eigen::Vector3d(0.9, 0.9, 1.0));
    const auto match = LabelFromTPose(seen, s.tmpl);
    ASSERT_TRUE(match) << "trial " << trial;
    EXPECT_NEAR(match->scale, scale, 0.01);
    for (size_t k = 2; k < order.size(); ++k) {
      EXPECT_EQ(match->point_of_marker[order[k]], static_cast<int>(k - 2)) << "trial " << trial << " marker " << order[k];
    }
    EXPECT_EQ(match->point_of_marker[order[0]], -1);
  }
  // Not the start pose: arms down is no match.
  std::vector<Eigen::Vector3d> random;
  for (int k = 0; k < 27; ++k) random.push_back(Eigen::Vector3d(u(rng), u(rng), 2 * u(rng)));
  EXPECT_FALSE(LabelFromTPose(random, s.tmpl));
}

TEST(MarkerTracker, LabelsFromTheStartPoseThenFollowsAndFillsAHiddenMarker) {
  const Scene& s = TheScene();
  TrackerOptions o;
  MarkerTracker tracker(s.rig, s.set, s.tmpl, o);
  const int hidden = s.set.Find("LFHD");
  for (int f = 0; f < 300; ++f) {
    // The figure glides along +X; from frame 200 one head marker is hidden from every camera.
    std::vector<Eigen::Vector3d> pos;
    for (const auto& t : s.tmpl) pos.push_back(t + Eigen::Vector3d(0.002 * f, 0, 0));
    std::vector<Eigen::Vector3d> shown = pos;
    if (f >= 200) shown.erase(shown.begin() + hidden);
    ObservationFrame obs = Observe(s.rig, shown, 0, 100 + f);
    obs.frame_id = f;
    const TrackedFrame out = tracker.Track(obs);
    ASSERT_TRUE(out.labeled) << f;
    for (int m = 0; m < s.set.size(); ++m) {
      const TrackedMarker& tm = out.markers[m];
      if (m == hidden && f >= 200) {
        EXPECT_EQ(tm.state, MarkerState::kFilled) << f;
        EXPECT_LT((tm.position - pos[m]).norm(), 0.001) << f;
      } else {
        EXPECT_EQ(tm.state, MarkerState::kMeasured) << f << " " << m;
        EXPECT_LT((tm.position - pos[m]).norm(), 0.001) << f << " " << m;
      }
    }
    EXPECT_TRUE(out.unlabeled.empty());
  }
}

// Frame sets lost on the way (frame ids skipped) pass as time: a fast figure is followed across
// them, and a hidden marker's fill keeps up.
TEST(MarkerTracker, FollowsAcrossSkippedFrameIds) {
  const Scene& s = TheScene();
  MarkerTracker tracker(s.rig, s.set, s.tmpl, TrackerOptions{});
  const int hidden = s.set.Find("LFHD");
  int delivered = 0;
  for (int f = 0; f < 400; ++f) {
    // 2.6 m/s along +X after a second at rest; from frame 300 on, every 20th frame starts three
    // lost ones (10 mm a frame: 40 mm between two delivered frames).
    if (f >= 300 && f % 20 < 3) continue;
    std::vector<Eigen::Vector3d> pos;
    for (const auto& t : s.tmpl) pos.push_back(t + Eigen::Vector3d(0.01 * std::max(0, f - 262), 0, 0));
    std::vector<Eigen::Vector3d> shown = pos;
    if (f >= 330) shown.erase(shown.begin() + hidden);
    ObservationFrame obs = Observe(s.rig, shown, 0, 500 + f);
    obs.frame_id = f;
    const TrackedFrame out = tracker.Track(obs);
    ++delivered;
    ASSERT_TRUE(out.labeled) << f;
    for (int m = 0; m < s.set.size(); ++m) {
      const TrackedMarker& tm = out.markers[m];
      const bool filled = m == hidden && f >= 330;
      EXPECT_EQ(tm.state, filled ? MarkerState::kFilled : MarkerState::kMeasured) << f << " " << m;
      EXPECT_LT((tm.position - pos[m]).norm(), filled ? 0.002 : 0.001) << f << " " << m;
    }
    EXPECT_TRUE(out.unlabeled.empty()) << f;
  }
  EXPECT_EQ(delivered, 400 - 5 * 3);
}

// A marker only two cameras see is loose along their rays' bisector: at 0.5 px noise its
// triangulation is off by millimetres there. Weighed against its prediction (by the noise the
// tracker learned from the markers more cameras see) it holds to its path.
TEST(MarkerTracker, TwoViewPointsAreHeldToTheirPrediction) {
  const Scene& s = TheScene();
  TrackerOptions o;  // the gates of the 0.5 px scenario (scenarios/noise_05px.yaml)
  o.view_outlier_px = 1.5;
  o.max_residual_px = 3.0;
  o.gate_px = 6;
  o.two_view_gate_m = 0.02;
  MarkerTracker tracker(s.rig, s.set, s.tmpl, o);
  const int lone = s.set.Find("LFHD");
  constexpr double kNoisePx = 0.5;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0, kNoisePx);
  double tracked_sq = 0, triangulated_sq = 0;  // along the bisector
  int measured = 0, frames = 0;
  for (int f = 0; f < 600; ++f) {
    // 1 m/s along +X after the start pose; from frame 300 the head marker is seen by cameras
    // 0 and 1 alone.
    std::vector<Eigen::Vector3d> pos;
    for (const auto& t : s.tmpl) pos.push_back(t + Eigen::Vector3d(0.0038 * std::max(0, f - 100), 0, 0));
    std::vector<Eigen::Vector3d> shown = pos;
    if (f >= 300) shown.erase(shown.begin() + lone);
    ObservationFrame obs = Observe(s.rig, shown, 0, 900 + f, kNoisePx);
    obs.frame_id = f;
    std::vector<RayView> views;
    if (f >= 300) {
      for (int c : {0, 1}) {
        const auto px = s.rig.cameras[c].Project(pos[lone]);
        ASSERT_TRUE(px.has_value());
        views.push_back({c, static_cast<int>(obs.cameras[c].size())});
        obs.cameras[c].push_back({*px + Eigen::Vector2d(noise(rng), noise(rng)), false, 1.0f});
      }
    }
    const TrackedFrame out = tracker.Track(obs);
    ASSERT_TRUE(out.labeled) << f;
    if (f < 300) continue;
    ++frames;
    const auto plain = TriangulateViews(PreparedFrame(s.rig, obs), views);
    ASSERT_TRUE(plain.has_value());
    const TrackedMarker& tm = out.markers[lone];
    if (tm.state != MarkerState::kMeasured) continue;
    ++measured;
    EXPECT_EQ(tm.cameras.size(), 2u);
    const Eigen::Vector3d bisector = ((pos[lone] - s.rig.cameras[0].CenterInWorld()).normalized() +
                                      (pos[lone] - s.rig.cameras[1].CenterInWorld()).normalized())
                                         .normalized();
    tracked_sq += std::pow((tm.position - pos[lone]).dot(bisector), 2);
    triangulated_sq += std::pow((plain->position - pos[lone]).dot(bisector), 2);
  }
  const double tracked = 1000 * std::sqrt(tracked_sq / measured), triangulated = 1000 * std::sqrt(triangulated_sq / measured);
  std::printf("two views: measured %d of %d frames; RMS error along the bisector %.2f mm (triangulated alone %.2f mm)\n",
              measured, frames, tracked, triangulated);
  EXPECT_GE(measured * 100, frames * 95);
  // Measured: 2.27 mm against 3.43 (the marker's velocity comes from its own loose points).
  EXPECT_LT(tracked, 0.75 * triangulated);
}

// After a blackout long enough to drop the labels (and longer than any fill lasts), the labels
// are taken again in any pose; a marker that two cameras see now, and no more, makes no new
// point (three are needed) and has no fill to be found near. It is taken from a point of its two
// images that keeps its learned distances to the measured markers.
TEST(MarkerTracker, AMarkerTwoCamerasSeeIsTakenBackAfterABlackout) {
  const Scene& s = TheScene();
  // The figure with its arms lowered 80 degrees about the shoulder markers (not the start pose,
  // which would be labeled from the template, the hidden marker's place with it).
  std::vector<Eigen::Vector3d> figure = s.tmpl;
  for (int m = 0; m < s.set.size(); ++m) {
    const std::string& body = s.set.markers[m].body;
    if (body.find("arm") == std::string::npos && body.find("hand") == std::string::npos) continue;
    const bool left = body.back() == 'l';
    const Eigen::Vector3d shoulder = s.tmpl[s.set.Find(left ? "LSHO" : "RSHO")];
    const Eigen::Matrix3d down = Eigen::AngleAxisd(left ? -1.4 : 1.4, Eigen::Vector3d::UnitX()).toRotationMatrix();
    figure[m] = shoulder + down * (s.tmpl[m] - shoulder);
  }
  MarkerTracker tracker(s.rig, s.set, s.tmpl, TrackerOptions{});
  tracker.StartFrom(figure);
  const int lone = s.set.Find("LFHD");
  constexpr int kDarkFrom = 300, kDarkTo = 300 + 655, kEnd = kDarkTo + 100;  // 2.5 s dark
  int lone_measured = 0;
  for (int f = 1; f < kEnd; ++f) {
    // The figure glides along +X (and on, 0.5 m further, while dark); after the blackout the
    // head marker is seen by cameras 0 and 1 alone.
    std::vector<Eigen::Vector3d> pos;
    for (const auto& t : figure) pos.push_back(t + Eigen::Vector3d(0.002 * std::min(f, kDarkFrom) + (f >= kDarkTo ? 0.5 : 0), 0, 0));
    std::vector<Eigen::Vector3d> shown = pos;
    if (f >= kDarkTo) shown.erase(shown.begin() + lone);
    if (f >= kDarkFrom && f < kDarkTo) shown.clear();
    ObservationFrame obs = Observe(s.rig, shown, 0, 3000 + f);
    obs.frame_id = f;
    if (f >= kDarkTo) {
      for (int c : {0, 1}) {
        const auto px = s.rig.cameras[c].Project(pos[lone]);
        ASSERT_TRUE(px.has_value());
        obs.cameras[c].push_back({*px, false, 1.0f});
      }
    }
    const TrackedFrame out = tracker.Track(obs);
    if (f < kDarkTo) continue;
    ASSERT_TRUE(out.labeled) << f;
    for (int m = 0; m < s.set.size(); ++m) {
      const TrackedMarker& tm = out.markers[m];
      if (tm.state == MarkerState::kMeasured) {
        EXPECT_LT((tm.position - pos[m]).norm(), 0.001) << f << " " << m;
      }
    }
    if (out.markers[lone].state == MarkerState::kMeasured) {
      ++lone_measured;
      EXPECT_EQ(out.markers[lone].cameras.size(), 2u) << f;
    }
  }
  // Back within the first frames after the labels (measured 99 of 100).
  std::printf("the two-camera marker measured in %d of %d frames after the blackout\n", lone_measured, kEnd - kDarkTo);
  EXPECT_GE(lone_measured, 90);
}

TEST(MarkerTracker, SwapsInsideARigidClusterAreUndone) {
  const Scene& s = TheScene();
  // The pelvis cluster (LASI, RASI, LPSI, RPSI) and the head (LFHD, RFHD, BHD), as labeled.
  const std::vector<std::vector<int>> clusters = {{0, 1, 2, 3}, {8, 9, 10}};
  Eigen::MatrixXd reference = Eigen::MatrixXd::Constant(27, 27, -1.0);
  for (const auto& cl : clusters) {
    for (int i : cl) {
      for (int k : cl) {
        if (i != k) reference(i, k) = (s.tmpl[i] - s.tmpl[k]).norm();
      }
    }
  }
  std::vector<TrackedMarker> markers(27);
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (int m = 0; m < 27; ++m) {
    markers[m].position = turn * s.tmpl[m] + Eigen::Vector3d(0.3, -0.2, 0.1);
    markers[m].state = MarkerState::kMeasured;
  }
  const std::vector<TrackedMarker> right = markers;
  EXPECT_EQ(UndoClusterSwaps(clusters, reference, &markers), 0);
  std::swap(markers[1], markers[2]);   // RASI <-> LPSI
  std::swap(markers[8], markers[10]);  // LFHD <-> BHD
  EXPECT_EQ(UndoClusterSwaps(clusters, reference, &markers), 2);
  for (int m = 0; m < 27; ++m) EXPECT_EQ(markers[m].position, right[m].position) << m;
  // With a member hidden the rest still decide; a filled marker is never exchanged.
  std::swap(markers[1], markers[2]);
  markers[0].state = MarkerState::kFilled;
  EXPECT_EQ(UndoClusterSwaps(clusters, reference, &markers), 1);
  EXPECT_EQ(markers[1].position, right[1].position);
}

// Swaps across segments (no cluster holds both) are undone by the learned steady distances.
TEST(MarkerTracker, SwapsAcrossSegmentsAreUndone) {
  const Scene& s = TheScene();
  // The subject's distances as learned from the start pose, steady to 0.3 mm; the hand's to
  // the rest of the arm vary by 2 cm (the wrist turns), and say nothing.
  Eigen::MatrixXd mean(27, 27), spread = Eigen::MatrixXd::Constant(27, 27, 0.0003);
  for (int a = 0; a < 27; ++a) {
    for (int b = 0; b < 27; ++b) mean(a, b) = (s.tmpl[a] - s.tmpl[b]).norm();
  }
  for (int k : {11, 12, 13}) spread(14, k) = spread(k, 14) = 0.02;
  const AnyPoseOptions o;
  std::vector<TrackedMarker> markers(27);
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (int m = 0; m < 27; ++m) {
    markers[m].position = turn * s.tmpl[m] + Eigen::Vector3d(0.5, 0.2, 0);
    markers[m].state = MarkerState::kMeasured;
  }
  const std::vector<TrackedMarker> right = markers;
  const SteadyPartners steady = FindSteadyPartners(mean, spread, o.max_steady_spread_m);
  EXPECT_EQ(UndoSteadySwaps(steady, o.noise_floor_m, &markers), 0);
  std::swap(markers[12], markers[14]);  // LWRA <-> LFIN: forearm and hand
  std::swap(markers[19], markers[20]);  // LKNE <-> LANK: thigh and shank
  EXPECT_EQ(UndoSteadySwaps(steady, o.noise_floor_m, &markers), 2);
  for (int m = 0; m < 27; ++m) EXPECT_EQ(markers[m].position, right[m].position) << m;
  // A filled marker is never exchanged.
  std::swap(markers[12], markers[14]);
  markers[14].state = MarkerState::kFilled;
  EXPECT_EQ(UndoSteadySwaps(steady, o.noise_floor_m, &markers), 0);
  // Means and spreads of different sizes are refused, naming both.
  EXPECT_THROW(FindSteadyPartners(mean, Eigen::MatrixXd::Zero(3, 3), o.max_steady_spread_m), InputError);
}

TEST(MarkerTracker, BadInputIsAnInputError) {
  const Scene& s = TheScene();
  EXPECT_THROW(MarkerTracker(s.rig, s.set, {Eigen::Vector3d::Zero()}, {}), InputError);
  TrackerOptions bad;
  bad.gate_px = 0;
  EXPECT_THROW(MarkerTracker(s.rig, s.set, s.tmpl, bad), InputError);
  MarkerTracker t(s.rig, s.set, s.tmpl, {});
  EXPECT_THROW(t.StartFrom({Eigen::Vector3d::Zero()}), InputError);
}

// The triangulation bound against the triangulation itself: on random rigs (2 to 8 cameras of
// random lens, distance and aim, the paper's distortion) and random points, the mean squared error
// of TriangulateViews under Gaussian pixel noise comes within a few percent of the bound, and
// never below it by more than the sampling error (no unbiased estimate can beat it).
TEST(TriangulationCrlb, IsWhatTheTriangulationReaches) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0, 1);
  std::normal_distribution<double> gauss(0, 1);
  constexpr double kSigmaPx = 0.3;
  constexpr int kTrials = 1500;
  for (int rig_draw = 0; rig_draw < 12; ++rig_draw) {
    sim::RingRigOptions o;
    o.cameras = 2 + rig_draw % 7;
    o.radius_m = 2.5 + 3 * unit(rng);
    o.height_m = 1 + 2.5 * unit(rng);
    o.focal_px = 500 + 700 * unit(rng);
    o.aim_spread_m = 0.3;
    o.seed = rig_draw + 1;
    const Rig rig = sim::MakeRingRig(o);
    const Eigen::Vector3d p(unit(rng) - 0.5, unit(rng) - 0.5, 0.2 + 1.6 * unit(rng));
    std::vector<const RigCamera*> cameras;
    for (const RigCamera& c : rig.cameras) cameras.push_back(&c);
    const std::optional<double> bound = TriangulationCrlbTrace(cameras, p);
    ASSERT_TRUE(bound) << "rig " << rig_draw;
    double sum_sq = 0;
    int solved = 0;
    for (int t = 0; t < kTrials; ++t) {
      ObservationFrame frame;
      std::vector<RayView> views;
      for (size_t c = 0; c < rig.cameras.size(); ++c) {
        const Eigen::Vector2d pixel = *rig.cameras[c].Project(p) + kSigmaPx * Eigen::Vector2d(gauss(rng), gauss(rng));
        frame.cameras.push_back({ImagePoint{pixel}});
        views.push_back({static_cast<int>(c), 0});
      }
      const PreparedFrame prepared(rig, frame);
      const std::optional<Point3D> q = TriangulateViews(prepared, views);
      if (!q) continue;
      sum_sq += (q->position - p).squaredNorm();
      ++solved;
    }
    ASSERT_EQ(solved, kTrials);
    const double ratio = sum_sq / solved / (*bound * kSigmaPx * kSigmaPx);
    std::printf("rig %d (%d cameras): mean squared error %.3f x the bound\n", rig_draw, o.cameras, ratio);
    // The sampling error of a mean of squares over 1500 trials is about 3%.
    EXPECT_GT(ratio, 0.9) << "rig " << rig_draw << ": " << o.cameras << " cameras";
    EXPECT_LT(ratio, 1.1) << "rig " << rig_draw << ": " << o.cameras << " cameras";
  }
}

// Fewer than two views, or two along one line, bound nothing.
TEST(TriangulationCrlb, NeedsTwoViewsThatPinThePointDown) {
  const Rig rig = sim::MakeRingRig({});
  const Eigen::Vector3d p(0.1, 0.2, 1.0);
  EXPECT_FALSE(TriangulationCrlbTrace({&rig.cameras[0]}, p));
  EXPECT_FALSE(TriangulationCrlbTrace({&rig.cameras[0], &rig.cameras[0]}, p));
  EXPECT_TRUE(TriangulationCrlbTrace({&rig.cameras[0], &rig.cameras[1]}, p));
}

}  // namespace
}  // namespace mocap::recon
