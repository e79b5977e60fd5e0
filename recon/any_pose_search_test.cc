// The any-pose search stage by stage (recon/any_pose_search.h) on the twin's frames moved to a
// random place and heading, shuffled, with ghosts: each cluster's best fit is its own markers,
// the best combination fits every cluster, the rest is labeled right, and Resolve leaves out
// what a nearly as good labeling gives other points.

#include "recon/any_pose_search.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <numeric>
#include <random>
#include <set>

#include "core/random_draws.h"
#include "core/rigid3.h"
#include "recon/any_pose_test_support.h"

namespace mocap::recon {
namespace {

// One frame as the search sees it, with the truth kept.
struct SearchFrame {
  std::vector<Eigen::Vector3d> points;
  std::vector<int> point_of_marker;  // -1: hidden
  Eigen::Matrix3d turn = Eigen::Matrix3d::Identity();
};

// The subject, learned once for every test here.
const sim::HumanoidModel& SearchModel() {
  static const auto model = sim::StandardModel(1.75);
  return *model;
}
const SubjectShape& SearchShape() {
  static const SubjectShape shape = LearnFromWalkAndArmCircles(SearchModel(), 3);
  return shape;
}

// A walk frame at a random time, turned to a random heading and moved within 1.5 m of the
// centre, `hidden` markers left out, `ghosts` points added near the body but at least 5 cm from
// every marker, shuffled.
SearchFrame DrawFrame(int hidden, int ghosts, std::mt19937_64* rng) {
  static const auto motion =
      sim::MakeMotionSequence(SearchModel().model(), {{"walk", 3.0, 1.0, 9}}, {});
  sim::MarkerKinematics fk(SearchModel());
  std::uniform_real_distribution<double> u(0, 1);
  const std::vector<Eigen::Vector3d> markers =
      fk.Markers(*motion, sim::kStartPoseHoldS + 3.0 * u(*rng));
  SearchFrame frame;
  frame.turn = Eigen::AngleAxisd(2 * M_PI * u(*rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector2d place = Draw2(u, *rng);  // one at a time: the same case in every build
  const Eigen::Vector3d shift(3 * place.x() - 1.5, 3 * place.y() - 1.5, 0);
  std::vector<Eigen::Vector3d> moved;
  for (const Eigen::Vector3d& p : markers) moved.push_back(frame.turn * p + shift);
  std::vector<int> order(markers.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), *rng);
  const std::set<int> gone(order.begin(), order.begin() + hidden);
  std::vector<std::pair<Eigen::Vector3d, int>> tagged;  // (point, marker or -1)
  for (size_t m = 0; m < moved.size(); ++m) {
    if (gone.count(static_cast<int>(m)) == 0) tagged.emplace_back(moved[m], static_cast<int>(m));
  }
  const Eigen::Vector3d centre =
      std::accumulate(moved.begin(), moved.end(), Eigen::Vector3d(0, 0, 0)) / moved.size();
  while (ghosts > 0) {
    const Eigen::Vector3d g = centre + Draw3(u, *rng).cwiseProduct(Eigen::Vector3d(1, 1, 2)) -
                              Eigen::Vector3d(0.5, 0.5, 1);
    if (std::all_of(moved.begin(), moved.end(),
                    [&](const Eigen::Vector3d& p) { return (p - g).norm() >= 0.05; })) {
      tagged.emplace_back(g, -1);
      --ghosts;
    }
  }
  std::shuffle(tagged.begin(), tagged.end(), *rng);
  frame.point_of_marker.assign(markers.size(), -1);
  for (size_t i = 0; i < tagged.size(); ++i) {
    frame.points.push_back(tagged[i].first);
    if (tagged[i].second >= 0) frame.point_of_marker[tagged[i].second] = static_cast<int>(i);
  }
  return frame;
}

// Whether the fit gives each of cluster c's markers its true point (-1 where hidden).
bool FitsTruth(const AnyPoseSearch::ClusterFit& fit, const SearchFrame& frame) {
  const SubjectShape::Cluster& cluster = SearchShape().clusters[fit.cluster];
  for (size_t q = 0; q < cluster.markers.size(); ++q) {
    if (fit.point[q] != frame.point_of_marker[cluster.markers[q]]) return false;
  }
  return true;
}

// The fit that gives each of the cluster's markers its true point, or nullptr.
const AnyPoseSearch::ClusterFit* TrueFit(const std::vector<AnyPoseSearch::ClusterFit>& fits,
                                         const SearchFrame& frame) {
  for (const AnyPoseSearch::ClusterFit& fit : fits) {
    if (FitsTruth(fit, frame)) return &fit;
  }
  return nullptr;
}

// Fits come best first (the most markers, then the least chi2), at most cluster_candidates,
// each within the gate and the RMS limit.
void ExpectFitsInOrderAndWithinLimits(const std::vector<AnyPoseSearch::ClusterFit>& fits,
                                      const SearchFrame& frame, const AnyPoseOptions& options) {
  EXPECT_LE(static_cast<int>(fits.size()), options.cluster_candidates);
  for (size_t k = 0; k < fits.size(); ++k) {
    const AnyPoseSearch::ClusterFit& fit = fits[k];
    if (k > 0) {
      EXPECT_TRUE(fit.count < fits[k - 1].count ||
                  (fit.count == fits[k - 1].count && fit.chi2 >= fits[k - 1].chi2));
    }
    EXPECT_LE(std::sqrt(fit.sq_sum / fit.count), options.max_cluster_rms_m);
    const SubjectShape::Cluster& cluster = SearchShape().clusters[fit.cluster];
    for (size_t q = 0; q < fit.point.size(); ++q) {
      if (fit.point[q] < 0) continue;
      EXPECT_LE((fit.r * cluster.shape[q] + fit.t - frame.points[fit.point[q]]).norm(),
                options.cluster_gate_m);
    }
  }
}

// The head's triangle and the pelvis's four markers are symmetric left to right: their
// mirrored labeling, turned half round, fits as well, and only the combinations tell them
// apart. So the true fit is among the candidates, not always the first.
TEST(AnyPoseSearch, EachClustersTrueFitIsAmongItsCandidates) {
  const AnyPoseOptions options;
  std::mt19937_64 rng(41);
  ASSERT_GE(SearchShape().clusters.size(), 3u);  // pelvis, chest, head
  for (int trial = 0; trial < 10; ++trial) {
    const SearchFrame frame = DrawFrame(0, 6, &rng);
    const AnyPoseSearch search(frame.points, SearchShape(), options);
    for (int c = 0; c < static_cast<int>(SearchShape().clusters.size()); ++c) {
      const std::vector<AnyPoseSearch::ClusterFit> fits = search.FitCluster(c);
      ExpectFitsInOrderAndWithinLimits(fits, frame, options);
      const AnyPoseSearch::ClusterFit* truth = TrueFit(fits, frame);
      ASSERT_NE(truth, nullptr) << "trial " << trial << " cluster " << c;
      EXPECT_EQ(truth->count, static_cast<int>(SearchShape().clusters[c].markers.size()));
      EXPECT_EQ(truth->count, fits[0].count);  // no fit labels more than the truth
    }
  }
}

TEST(AnyPoseSearch, AClusterWithAMarkerHiddenFitsTheRestAndLeavesItOut) {
  const AnyPoseOptions options;
  std::mt19937_64 rng(42);
  int checked = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const SearchFrame frame = DrawFrame(1, 6, &rng);
    const AnyPoseSearch search(frame.points, SearchShape(), options);
    for (int c = 0; c < static_cast<int>(SearchShape().clusters.size()); ++c) {
      const SubjectShape::Cluster& cluster = SearchShape().clusters[c];
      const int seen =
          static_cast<int>(std::count_if(cluster.markers.begin(), cluster.markers.end(),
                                         [&](int m) { return frame.point_of_marker[m] >= 0; }));
      if (seen == static_cast<int>(cluster.markers.size()) || seen < 3)
        continue;  // whole, or no triangle
      const std::vector<AnyPoseSearch::ClusterFit> fits = search.FitCluster(c);
      ExpectFitsInOrderAndWithinLimits(fits, frame, options);
      const AnyPoseSearch::ClusterFit* truth = TrueFit(fits, frame);
      ASSERT_NE(truth, nullptr) << "trial " << trial << " cluster " << c;
      EXPECT_EQ(truth->count, seen);
      ++checked;
    }
  }
  EXPECT_GT(checked, 3);  // the draws hid a marker of a four-marker cluster often enough
}

TEST(AnyPoseSearch, TheBestCombinationFitsEveryClusterAndTheRestIsLabeledRight) {
  const AnyPoseOptions options;
  const int nc = static_cast<int>(SearchShape().clusters.size()), nm = SearchShape().num_markers;
  std::mt19937_64 rng(43);
  int labeled = 0, present = 0;
  for (int trial = 0; trial < 10; ++trial) {
    const SearchFrame frame = DrawFrame(0, 6, &rng);
    AnyPoseSearch search(frame.points, SearchShape(), options);
    std::vector<std::vector<AnyPoseSearch::ClusterFit>> fits(nc);
    for (int c = 0; c < nc; ++c) fits[c] = search.FitCluster(c);
    const std::vector<AnyPoseSearch::Combination> combos = search.Combinations(fits);
    ASSERT_FALSE(combos.empty());
    EXPECT_LE(static_cast<int>(combos.size()), options.combinations);
    for (size_t k = 0; k < combos.size(); ++k) {
      if (k > 0) {  // the most clusters first, then the least penalty
        EXPECT_TRUE(
            combos[k].count < combos[k - 1].count ||
            (combos[k].count == combos[k - 1].count && combos[k].penalty >= combos[k - 1].penalty));
      }
      std::set<int> used;
      int points = 0;
      for (const AnyPoseSearch::ClusterFit* fit : combos[k].fits) {
        if (fit == nullptr) continue;
        for (int p : fit->point) {
          if (p < 0) continue;
          used.insert(p);
          ++points;
        }
      }
      EXPECT_EQ(static_cast<int>(used.size()), points)
          << "combination " << k << " uses a point twice";
    }
    for (int c = 0; c < nc; ++c) {
      ASSERT_NE(combos[0].fits[c], nullptr) << "trial " << trial << " cluster " << c;
      EXPECT_TRUE(FitsTruth(*combos[0].fits[c], frame)) << "trial " << trial << " cluster " << c;
    }
    const AnyPoseSearch::Labeling labeling = search.LabelRest(combos[0]);
    ASSERT_EQ(static_cast<int>(labeling.point_of_marker.size()), nm);
    int count = 0;
    for (int m = 0; m < nm; ++m) {
      if (labeling.point_of_marker[m] < 0) continue;
      ++count;
      EXPECT_EQ(labeling.point_of_marker[m], frame.point_of_marker[m])
          << "trial " << trial << " marker " << SearchModel().markers().markers[m].name;
    }
    EXPECT_EQ(labeling.count, count);
    labeled += count;
    present += nm;
  }
  // Every marker seen and few ghosts: nearly all labeled.
  EXPECT_GE(labeled, 0.95 * present);
}

// Random labelings of the subject's markers: `count` markers given distinct random points.
AnyPoseSearch::Labeling RandomLabeling(int markers, int points, int count, double cost,
                                       std::mt19937_64* rng) {
  AnyPoseSearch::Labeling out;
  out.point_of_marker.assign(markers, -1);
  std::vector<int> marker(markers), point(points);
  std::iota(marker.begin(), marker.end(), 0);
  std::iota(point.begin(), point.end(), 0);
  std::shuffle(marker.begin(), marker.end(), *rng);
  std::shuffle(point.begin(), point.end(), *rng);
  for (int k = 0; k < count; ++k) out.point_of_marker[marker[k]] = point[k];
  out.count = count;
  out.cost = cost;
  return out;
}

TEST(AnyPoseSearch, ResolveTakesTheFullestAndLeavesOutWhatANearlyAsGoodOneDisputes) {
  const AnyPoseOptions options;
  const int nm = SearchShape().num_markers, np = nm + 5;
  const std::vector<Eigen::Vector3d> points(np, Eigen::Vector3d::Zero());
  const AnyPoseSearch search(points, SearchShape(), options);
  EXPECT_FALSE(search.Resolve({}).has_value());
  std::mt19937_64 rng(44);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 50; ++trial) {
    const AnyPoseSearch::Labeling best = RandomLabeling(nm, np, nm - 2, 10 * u(rng), &rng);
    // One that labels more wins whatever its cost.
    const AnyPoseSearch::Labeling fuller = RandomLabeling(nm, np, nm - 1, best.cost + 100, &rng);
    std::optional<AnyPoseSearch::Labeling> got = search.Resolve({best, fuller});
    ASSERT_TRUE(got.has_value());
    EXPECT_EQ(got->count, fuller.count);
    EXPECT_EQ(got->point_of_marker, fuller.point_of_marker);
    // A rival as full that gives one labeled marker another point: within the margin that
    // marker is left out, beyond it the best stands whole.
    AnyPoseSearch::Labeling rival = best;
    int disputed = -1;
    while (disputed < 0 || best.point_of_marker[disputed] < 0)
      disputed = static_cast<int>(rng() % nm);
    rival.point_of_marker[disputed] = np - 1 == best.point_of_marker[disputed] ? np - 2 : np - 1;
    for (const double extra : {0.5 * options.ambiguity_margin, 2 * options.ambiguity_margin}) {
      rival.cost = best.cost + extra;
      got = search.Resolve({rival, best});
      ASSERT_TRUE(got.has_value());
      const bool within = extra <= options.ambiguity_margin;
      EXPECT_EQ(got->count, within ? best.count - 1 : best.count);
      for (int m = 0; m < nm; ++m) {
        const int expected = within && m == disputed ? -1 : best.point_of_marker[m];
        EXPECT_EQ(got->point_of_marker[m], expected) << "trial " << trial << " marker " << m;
      }
    }
  }
}

}  // namespace
}  // namespace mocap::recon
