#pragma once
// The search behind LabelAnyPose (recon/any_pose_labeler.h: what is learned and how a frame is
// labeled), in four stages that Run chains and that are public to be tested one by one:
//  1. FitCluster: each rigid cluster's fits to the points (a triangle matched by side lengths,
//     fitted by a proper rotation, completed with the points nearest its other markers);
//  2. Combinations: one fit or none per cluster, ranked by how well the clusters' relative
//     rotations and centroid distances agree with the learned ones;
//  3. LabelRest: for each of the best few, the other markers limb by limb (a depth-first search
//     over each chain of steady pairs, from the markers with a pivot);
//  4. Resolve: the labeling that labels the most, less the markers that a nearly as good one
//     gives other points.

#include <Eigen/Core>
#include <optional>
#include <utility>
#include <vector>

#include "recon/any_pose_labeler.h"

namespace mocap::recon {

class AnyPoseSearch {
 public:
  // A cluster's fit to some of the points.
  struct ClusterFit {
    int cluster = -1;
    std::vector<int> point;  // (cluster markers) point index or -1
    int count = 0;
    double chi2 = 0;    // squared residuals over the noise floor squared
    double sq_sum = 0;  // squared residuals, m^2
    Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
  };

  // A labeling of the markers outside the fitted clusters, or of all (-1: no point).
  struct Labeling {
    std::vector<int> point_of_marker;
    int count = 0;
    double cost = 0;    // squared residuals over their spreads squared, plus the clusters'
    double sq_sum = 0;  // squared residuals, m^2
    int terms = 0;      // residuals in sq_sum
  };

  // A combination of cluster fits to label the rest from.
  struct Combination {
    std::vector<const ClusterFit*> fits;  // (clusters) nullptr where not fitted
    int count = 0;
    double penalty = 0;
  };

  // `points` (one frame, any order, ghosts allowed), `shape` and `options` must outlive the
  // search; the options are taken as valid (LabelAnyPose checks them).
  AnyPoseSearch(const std::vector<Eigen::Vector3d>& points, const SubjectShape& shape,
                const AnyPoseOptions& options);

  // The stages in order: the match, or nullopt where no labeling labels options.min_matched
  // markers.
  std::optional<AnyPoseMatch> Run();

  // Stage 1. Every fit of cluster c: a triangle of its markers matched by side lengths, fitted,
  // then completed with the points nearest its other markers; best first, at most
  // options.cluster_candidates.
  std::vector<ClusterFit> FitCluster(int c) const;

  // Stage 2. Every combination of one fit (or none) per cluster with no point used twice, each
  // fitted cluster agreeing in rotation with at least one other: the most fitted clusters first,
  // then the least penalty (rotations and centroid distances against the learned ones), at most
  // options.combinations. Each points into `fits`, which must outlive it.
  std::vector<Combination> Combinations(const std::vector<std::vector<ClusterFit>>& fits) const;

  // Stage 3. The markers outside the combination's clusters, chain by chain.
  Labeling LabelRest(const Combination& combo);

  // Stage 4. The best labeling (Better), less the markers that another as full and nearly as
  // good gives other points; nullopt where `all` is empty.
  std::optional<Labeling> Resolve(const std::vector<Labeling>& all) const;

 private:
  // A distance a marker must have from a known point.
  struct Constraint {
    Eigen::Vector3d from;
    double distance = 0, sigma = 0;
    double reach = 0;  // for a hidden partner's constraint: the distance to that partner
  };

  double Sigma(int a, int b) const { return std::max(s_.distance_spread(a, b), o_.noise_floor_m); }
  double Gate(int a, int b) const { return o_.gate_sigmas * Sigma(a, b); }

  // Points j with |dist(i, j) - d| <= gate, from the sorted table.
  template <typename F>
  void ForNeighbours(int i, double d, double gate, F&& f) const;

  // Cluster c's fit to `point` (cluster marker -> point or -1; three at least), completed with
  // the points nearest its other markers; nullopt where a point misses its place by more than
  // options.cluster_gate_m or the fit's RMS exceeds options.max_cluster_rms_m.
  std::optional<ClusterFit> Complete(int c, std::vector<int> point) const;

  // Combinations' depth-first search, cluster by cluster.
  void Combine(const std::vector<std::vector<ClusterFit>>& fits, int c,
               std::vector<const ClusterFit*>* chosen, std::vector<Combination>* out) const;

  // A cluster with two of its markers left (no triangle to fit) is labeled from them where
  // exactly one way of taking two points for them turns the cluster (about the line through
  // them, as near the learned relative rotations as it goes) no further against every fitted
  // cluster than a combination of fits may, with its centroid as far from theirs: the two front
  // head markers, whose exchange turns the head half round. Two markers that only a few tens
  // of degrees tell apart (a front head marker and the back one) stay unlabeled.
  void PlacePairs(Labeling* base) const;

  // What holds marker m in the combination: its pivots in fitted clusters, its steady
  // partners with a cluster's point.
  int AnchorCount(int m) const;

  // The chain's markers in the order the search takes them: from each start, breadth first
  // along steady pairs.
  std::vector<int> OrderAlongChain(const std::vector<int>& members) const;

  // Pivot pv's centre in the world, by its cluster's fit.
  Eigen::Vector3d PivotCentre(int pv) const;

  double PivotSigma(int pv) const { return std::max(s_.pivots[pv].rms, o_.noise_floor_m); }

  // The distances marker m must keep, given `assigned` (marker -> point).
  std::vector<Constraint> ConstraintsOf(int m, const std::vector<int>& assigned) const;

  // False where a handedness learned for m's pair says the assignment is mirrored.
  bool HandednessHolds(int m, const std::vector<int>& assigned) const;

  // Whether marker m, hidden, could be placed by three or more distances (its pivots in fitted
  // clusters and its steady partners), none of them twins: two partners as far from it (the
  // elbow's two wrist markers) place it in two mirror images, one for each way round, and
  // what else it would hold (the finger marker) keeps only one distance that says anything.
  bool CanBridge(int m) const;

  bool IsSteady(int a, int b) const {
    return std::find(steady_[a].begin(), steady_[a].end(), b) != steady_[a].end();
  }

  // Where marker m has no point (hidden), whether three or more of its distances (to its
  // partners' points and pivots) can all hold at one place: the squared spreads by which the
  // best place misses them, or -1 where fewer than three place it or none keeps every gate.
  // Three spheres meet in two points or none; the best place is refined from both.
  double Bridge(int m, const std::vector<int>& assigned) const;

  // Depth-first over the chain's markers (each: a point that keeps every distance, or none);
  // the best few labelings after dropping weakly held markers.
  std::vector<Labeling> SearchChain(const std::vector<int>& chain);

  // The chain's labeling with markers held by fewer than kMinSupport distances dropped (in
  // turn, as dropping one weakens others); cost and residuals of what is left.
  Labeling Evaluate(const std::vector<int>& chain, std::vector<int> assigned) const;

  // One labeling per chain, no point used twice.
  void JoinChains(const std::vector<std::vector<Labeling>>& leaves, size_t c, const Labeling& acc,
                  std::vector<Labeling>* out) const;

  // More markers first, then the least cost.
  static bool Better(const Labeling& a, const Labeling& b);

  const std::vector<Eigen::Vector3d>& pts_;
  const SubjectShape& s_;
  const AnyPoseOptions& o_;
  const int np_, nm_;
  Eigen::MatrixXd dist_;                                 // (points x points)
  std::vector<std::vector<std::pair<double, int>>> nb_;  // per point: (distance, point), sorted
  std::vector<int> cluster_of_;                          // per marker: its cluster or -1
  std::vector<std::vector<int>> steady_;                 // per marker: its steady partners
  std::vector<std::vector<int>> pivots_of_;              // per marker: its pivots
  // The combination being labeled.
  std::vector<const ClusterFit*> fits_;
  std::vector<int> fixed_;           // marker -> point from the clusters
  std::vector<uint8_t> can_bridge_;  // per marker: CanBridge, for these fits
};

}  // namespace mocap::recon
