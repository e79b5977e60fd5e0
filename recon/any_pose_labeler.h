#pragma once
// Labels one frame's reconstructed points in any pose, from the subject's geometry learned while
// it was tracked (re-acquisition after the subject left the volume or after a blackout; the
// start-pose labeler, recon/tpose_labeler.h, needs the start pose).
//
// What is learned (SubjectShapeLearner, fed labeled frames):
//  - rigid clusters: the markers of each segment with three or more (pelvis, chest, head), each
//    as mean positions in the cluster's frame (origin at the centroid);
//  - every marker pair's mean distance and spread; pairs with a small spread are "steady"
//    (knee to ankle, the two wrist markers, heel to toe);
//  - pivots: a point fixed in a cluster's frame that a marker keeps a constant distance from
//    (a joint centre: the hip's for the knee marker, the shoulder's for the elbow marker),
//    from a linear sphere fit of the marker's path in the cluster's frame; kept only where the
//    fit is well conditioned (the path spans a cap, not an arc), its residual is small and its
//    centre lies near the cluster (a joint of the segment the marker hangs from);
//  - the rotation between every two clusters (mean and spread), which tells a symmetric
//    cluster (the coplanar pelvis, the head's triangle) from its left/right-swapped twin;
//  - handedness: where two markers are at the same distance from a pivoted marker (the two
//    wrist markers from the elbow's), the sign of the volume that either spans with another
//    marker steady to it and its pivot, kept where it held in every frame learned from;
//  - the distance between every two clusters' centroids;
//  - steady pairs' directions: the direction from one marker of a steady pair to the other in
//    a cluster's frame, kept where it stayed within about 45 degrees of its mean in every frame
//    learned from (a pair turned end for end keeps its distance, not its direction).
//
// How a frame is labeled (LabelAnyPose): the clusters are found as point triples with their
// side lengths (a sorted distance table per point), fitted by a proper rotation (Kabsch) and
// completed; combinations of cluster fits are ranked by how well their relative rotations
// agree with the learned ones; a cluster with two markers left is labeled from them where only
// one way of taking two points turns it within those limits (the two front head markers:
// exchanged, the head would face backwards); for the best few, the other markers are found
// limb by limb (a small depth-first search over each chain of steady pairs, starting from the
// markers with a pivot): a marker takes a point only where every learned distance to what is
// labeled holds, and keeps it only where two distances hold it, or one short one to a marker
// held so; a hidden marker that three or more distances place at one spot (none of them twins)
// holds its partners as a seen one would (the knee, the heel and the toe through the hidden
// ankle). Two clusters' markers are tied only by the clusters' relative rotation and centroid
// distance (hard limits), never by their distances, which the trunk's joints change.
// The labeling that labels the most markers wins; markers that a nearly as good labeling gives
// other points are left out, and nullopt is returned when too little is left.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "core/marker_set.h"

namespace mocap::recon {

// Two markers steady to a third and this similarly far from it are twins: the third cannot tell
// them apart (the learner keeps a handedness for them; the search places no hidden marker by them).
constexpr double kTwinDistanceM = 0.02;

// The learned geometry of one subject (value type, marker-set order throughout).
struct SubjectShape {
  // A segment's markers (three or more) and their mean positions in the cluster's frame.
  struct Cluster {
    std::vector<int> markers;
    std::vector<Eigen::Vector3d> shape;  // (markers), metres, centroid at the origin
  };
  // A point fixed in a cluster's frame that `marker` keeps `radius` from.
  struct Pivot {
    int marker = 0;
    int cluster = 0;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // in the cluster's frame
    double radius = 0;                                 // metres
    double rms = 0;                                    // fit residual, metres
  };
  // Sign of det[a - p, b - p, pivot - p] (p: the pivoted marker) for two markers steady to p,
  // one of which has a twin as far from p, so that the twins can be told apart.
  struct Handedness {
    int pivot = 0;  // index into pivots
    int a = 0, b = 0;
    double sign = 1;
    double typical = 0;  // mean |det| over the frames learned from, m^3
  };
  // A steady pair's direction (from b to a) in a cluster's frame, where it held in every frame
  // learned from: a forearm's two wrist markers, front to back, seen from the chest while
  // walking; the heel to the toe, seen from the pelvis. It tells twins apart where no pivoted
  // marker is seen (the elbow hidden too), and a pair from itself turned end for end.
  struct PairDirection {
    int a = 0, b = 0;
    int cluster = 0;
    Eigen::Vector3d direction = Eigen::Vector3d::UnitX();  // unit, in the cluster's frame
    double least = 1;  // least cosine to it over the frames learned from
  };
  int num_markers = 0;
  int frames = 0;  // frames learned from
  std::vector<Cluster> clusters;
  Eigen::MatrixXd distance_mean;    // (markers x markers) metres; < 0 where never seen
  Eigen::MatrixXd distance_spread;  // (markers x markers) standard deviation, metres
  std::vector<Pivot> pivots;
  Eigen::MatrixXd relative_rotation_rms;           // (clusters x clusters) radians; < 0 unknown
  std::vector<Eigen::Matrix3d> relative_rotation;  // (clusters x clusters), row major:
                                                   // mean rotation a_from_b at [a * n + b]
  std::vector<Handedness> handedness;
  std::vector<PairDirection> pair_directions;  // a pair's (one per cluster) side by side
  Eigen::MatrixXd centroid_distance;           // (clusters x clusters) mean metres; < 0 unknown
};

// Every marker pair's distance over frames, kept as sums; their mean and spread on demand.
class PairDistances {
 public:
  explicit PairDistances(int markers = 0);
  // One frame: `positions` in marker-set order, `measured` (same size) 0 where not measured.
  void Add(const std::vector<Eigen::Vector3d>& positions, const std::vector<uint8_t>& measured);
  // Mean and spread (standard deviation), metres, (markers x markers), symmetric: 0 on the
  // diagonal, -1 for pairs seen together fewer than `min_count` times.
  void MeanAndSpread(double min_count, Eigen::MatrixXd* mean, Eigen::MatrixXd* spread) const;

 private:
  Eigen::MatrixXd sum_, sum2_, count_;  // upper triangle
};

// Collects labeled frames and learns the subject's geometry from them. Memory is bounded:
// beyond `max_frames` every other stored frame is dropped and only every second one kept.
class SubjectShapeLearner {
 public:
  // Clusters are the bodies of `markers` with three or more markers.
  explicit SubjectShapeLearner(const MarkerSet& markers, int max_frames = 2000);
  // One frame: `positions` in marker-set order, `measured` (same size) 0 where not measured.
  void Add(const std::vector<Eigen::Vector3d>& positions, const std::vector<uint8_t>& measured);
  // Frames stored so far.
  int frames() const { return static_cast<int>(frames_.size()); }
  // The geometry learned from the stored frames (a few ms for a few hundred frames).
  SubjectShape Result() const;

  struct Frame {  // one stored frame
    std::vector<Eigen::Vector3d> position;
    std::vector<uint8_t> measured;
  };

 private:
  std::vector<std::vector<int>> clusters_;
  int num_markers_ = 0;
  int max_frames_ = 0;
  int stride_ = 1;  // frames kept: every stride_-th added
  int64_t added_ = 0;
  std::vector<Frame> frames_;
};

struct AnyPoseOptions {
  double noise_floor_m = 0.002;             // least spread assumed for a distance (point noise)
  double gate_sigmas = 4.0;                 // a distance within this many spreads of its mean holds
  double max_steady_spread_m = 0.003;       // pairs that vary less are used to find markers (pairs
                                            // across a joint vary by centimetres, those on one
                                            // segment or on a hinge's axis by the noise)
  double cluster_gate_m = 0.008;            // a cluster marker within this of its fitted place
  double max_cluster_rms_m = 0.005;         // a cluster fit's residual
  double rotation_floor_rad = 0.5;          // least spread assumed for a relative rotation (the
                                            // joints bend further than while learning)
  double max_relative_rotation_rad = 1.75;  // two clusters turned further than this from their
                                            // learned relative rotation are not both right
                                            // (a left/right-swapped twin is turned ~180 deg)
  double max_cluster_distance_change_m = 0.12;  // nor two whose centroids are this much nearer
                                                // or further apart than learned (the trunk's
                                                // joints move them a few cm)
  int cluster_candidates = 6;                   // fits kept per cluster
  int combinations = 8;                         // cluster combinations labeled in full
  double ambiguity_margin = 4.0;   // a labeling this close in cost (squared spreads) to the
                                   // best, with as many markers, makes the markers they give
                                   // different points unlabeled
  double handedness_share = 0.25;  // a handedness volume below this share of its typical
                                   // value says nothing
  int min_matched = 8;             // fewer labeled markers: nullopt
  std::string Validate() const;    // empty when valid, else what is wrong
};

struct AnyPoseMatch {
  std::vector<int> point_of_marker;  // (markers) index into the points, or -1
  int matched = 0;                   // markers labeled
  double rms_m = 0;                  // RMS of the cluster fits' and the distances' residuals
};

// Labels `points` (one frame, any order, ghosts allowed) with `shape`; nullopt when no
// labeling meets the options or it is ambiguous. Throws InputError on invalid options.
std::optional<AnyPoseMatch> LabelAnyPose(const std::vector<Eigen::Vector3d>& points,
                                         const SubjectShape& shape,
                                         const AnyPoseOptions& options = {});

// Labels markers not yet labeled (`known[m]` empty) among `points` by their steady distances
// alone (pairs whose learned spread is at most options.max_steady_spread_m): to the labeled
// markers and to each other. Where LabelAnyPose needs an anchor (a cluster, a pivoted marker),
// this finds what is left by elimination once the rest is labeled: a foot whose knee marker is
// hidden, the other side's wrist. A marker is labeled only where a steady distance holds it,
// every steady distance it has to what is labeled holds, and every labeling that labels as many
// markers gives it the same point; of labelings that label as many, those that turn fewer steady
// pairs against their learned direction (`SubjectShape::pair_directions`, in clusters fitted to
// the labeled markers) go first, and then, in a pose like those learned (the learned distances
// across joints fit within 2 spreads on average), the one that fits them clearly best.
// Returns (markers) an index into `points`, or -1.
std::vector<int> LabelBySteadyDistances(const std::vector<std::optional<Eigen::Vector3d>>& known,
                                        const std::vector<Eigen::Vector3d>& points,
                                        const SubjectShape& shape,
                                        const AnyPoseOptions& options = {});

}  // namespace mocap::recon
