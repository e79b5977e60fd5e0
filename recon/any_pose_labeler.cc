#include "recon/any_pose_labeler.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <numeric>

#include "core/error.h"
#include "core/rigid3.h"

namespace mocap::recon {
namespace {

// Learning: a pivot needs this many frames, its path's sphere fit this residual and its centre
// this certainty (an arc, a hinge-like swing, leaves the centre free along the axis). The hip
// centres of a 1.5 m subject's walk come out at 8.0 mm: shorter legs swing shorter arcs.
constexpr int kMinPivotFrames = 30;
constexpr double kMaxPivotRmsM = 0.004;
constexpr double kMaxPivotCentreStdM = 0.010;
constexpr double kMaxPivotReach = 1.5;  // a pivot's centre within this many cluster radii of it
constexpr double kMaxStillPivotRadiusM = 0.01;  // or its radius this small (a marker kept still)
constexpr double kMaxPivotRadiusM = 1.2;
constexpr double kPivotNoiseM = 0.0003;  // least residual assumed on the path (twin data is exact)
// Two markers are confusable from a third when they are this similarly far from it and both
// steady to it (the learner's notion of steady; the labeler's option defaults to the same).
constexpr double kTwinDistanceM = 0.02;
constexpr double kSameRadiusM = 0.002;  // pivots this close in radius are the same joint
constexpr double kLearnerSteadySpreadM = 0.003;
// A twin pair's direction in a cluster's frame is learned where it kept within acos of this of
// its mean in every frame (45 degrees); a labeling turns it against that where it leaves the
// cone it kept to by more than the slack (in cosine: about 20 degrees more at the cone's edge).
constexpr double kPairDirectionLeastCos = 0.7;
constexpr double kPairDirectionSlackCos = 0.25;
// Each labeled marker outside a fitted cluster needs this many distances that hold (one
// distance is a shell that a ghost falls into too easily).
constexpr int kMinSupport = 2;
constexpr double kMaxLeafDistanceM = 0.2;
// Work caps: nodes of one chain's search, labelings kept per chain.
constexpr int kMaxSearchNodes = 20000;
constexpr int kLeavesPerChain = 6;

// Rigid transform (rotation, translation) taking `from` onto `to` (columns paired).
double RotationAngle(const Eigen::Matrix3d& r) {
  return std::acos(std::clamp((r.trace() - 1) / 2, -1.0, 1.0));
}

Eigen::Matrix3d ProjectToRotation(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

// A cluster's pose (world_from_cluster) in a frame, when every member is measured.
struct Pose {
  bool valid = false;
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

}  // namespace

SubjectShapeLearner::SubjectShapeLearner(const MarkerSet& markers, int max_frames)
    : num_markers_(markers.size()), max_frames_(std::max(max_frames, 2)) {
  std::map<std::string, std::vector<int>> by_body;
  for (int m = 0; m < markers.size(); ++m) by_body[markers.markers[m].body].push_back(m);
  for (const auto& [body, members] : by_body) {
    if (members.size() >= 3) clusters_.push_back(members);
  }
}

void SubjectShapeLearner::Add(const std::vector<Eigen::Vector3d>& positions, const std::vector<uint8_t>& measured) {
  MOCAP_CHECK(static_cast<int>(positions.size()) == num_markers_ && measured.size() == positions.size());
  if (added_++ % stride_ != 0) return;
  frames_.push_back({positions, measured});
  if (static_cast<int>(frames_.size()) >= max_frames_) {
    // Keep every other frame: the stored frames still span the whole time learned from.
    std::vector<Frame> kept;
    for (size_t i = 0; i < frames_.size(); i += 2) kept.push_back(std::move(frames_[i]));
    frames_ = std::move(kept);
    stride_ *= 2;
  }
}

PairDistances::PairDistances(int markers)
    : sum_(Eigen::MatrixXd::Zero(markers, markers)), sum2_(sum_), count_(sum_) {}

void PairDistances::Add(const std::vector<Eigen::Vector3d>& positions, const std::vector<uint8_t>& measured) {
  const int n = static_cast<int>(sum_.rows());
  for (int i = 0; i < n; ++i) {
    if (!measured[i]) continue;
    for (int j = i + 1; j < n; ++j) {
      if (!measured[j]) continue;
      const double d = (positions[i] - positions[j]).norm();
      sum_(i, j) += d;
      sum2_(i, j) += d * d;
      count_(i, j) += 1;
    }
  }
}

void PairDistances::MeanAndSpread(double min_count, Eigen::MatrixXd* mean, Eigen::MatrixXd* spread) const {
  const int n = static_cast<int>(sum_.rows());
  *mean = Eigen::MatrixXd::Constant(n, n, -1);
  *spread = Eigen::MatrixXd::Constant(n, n, -1);
  for (int i = 0; i < n; ++i) {
    (*mean)(i, i) = (*spread)(i, i) = 0;
    for (int j = i + 1; j < n; ++j) {
      const double c = count_(i, j);
      if (c < min_count || c <= 0) continue;
      const double m = sum_(i, j) / c;
      (*mean)(i, j) = (*mean)(j, i) = m;
      (*spread)(i, j) = (*spread)(j, i) = std::sqrt(std::max(0.0, sum2_(i, j) / c - m * m));
    }
  }
}

namespace {

using LearnedFrame = SubjectShapeLearner::Frame;

bool Complete(const LearnedFrame& f, const std::vector<int>& cluster) {
  for (int k : cluster) {
    if (!f.measured[k]) return false;
  }
  return true;
}

Eigen::Matrix3Xd Gather(const LearnedFrame& f, const std::vector<int>& cluster) {
  Eigen::Matrix3Xd x(3, cluster.size());
  for (size_t k = 0; k < cluster.size(); ++k) x.col(k) = f.position[cluster[k]];
  return x;
}

// Cluster shapes: every complete frame aligned onto the first, averaged, centred (clusters
// complete in fewer than three frames are left out).
std::vector<SubjectShape::Cluster> LearnClusterShapes(const std::vector<LearnedFrame>& frames,
                                                      const std::vector<std::vector<int>>& clusters) {
  std::vector<SubjectShape::Cluster> shapes;
  for (const std::vector<int>& cl : clusters) {
    Eigen::Matrix3Xd ref, acc;
    int used = 0;
    for (const LearnedFrame& f : frames) {
      if (!Complete(f, cl)) continue;
      const Eigen::Matrix3Xd x = Gather(f, cl);
      if (used == 0) {
        ref = x;
        acc = Eigen::Matrix3Xd::Zero(3, cl.size());
      }
      const Eigen::Matrix4d t = RigidFit(x, ref);
      acc += (t.topLeftCorner<3, 3>() * x).colwise() + t.topRightCorner<3, 1>();
      ++used;
    }
    if (used < 3) continue;
    acc /= used;
    const Eigen::Vector3d centroid = acc.rowwise().mean();
    SubjectShape::Cluster c;
    c.markers = cl;
    for (size_t k = 0; k < cl.size(); ++k) c.shape.push_back(acc.col(k) - centroid);
    shapes.push_back(std::move(c));
  }
  return shapes;
}

// Each cluster's pose in each frame: [cluster][frame].
std::vector<std::vector<Pose>> ClusterPoses(const std::vector<LearnedFrame>& frames,
                                            const std::vector<SubjectShape::Cluster>& clusters) {
  std::vector<std::vector<Pose>> pose(clusters.size(), std::vector<Pose>(frames.size()));
  for (size_t c = 0; c < clusters.size(); ++c) {
    const SubjectShape::Cluster& cl = clusters[c];
    Eigen::Matrix3Xd shape(3, cl.shape.size());
    for (size_t k = 0; k < cl.shape.size(); ++k) shape.col(k) = cl.shape[k];
    for (size_t f = 0; f < frames.size(); ++f) {
      if (!Complete(frames[f], cl.markers)) continue;
      const Eigen::Matrix4d t = RigidFit(shape, Gather(frames[f], cl.markers));
      pose[c][f] = {true, t.topLeftCorner<3, 3>(), t.topRightCorner<3, 1>()};
    }
  }
  return pose;
}

// Relative rotations between clusters: the chordal mean, the RMS angle about it, and the mean
// distance of their centroids.
void LearnRelativeRotations(const std::vector<std::vector<Pose>>& pose, SubjectShape* s) {
  const int nc = static_cast<int>(pose.size());
  const int nf = nc == 0 ? 0 : static_cast<int>(pose[0].size());
  s->relative_rotation.assign(nc * nc, Eigen::Matrix3d::Identity());
  s->relative_rotation_rms = Eigen::MatrixXd::Constant(nc, nc, -1);
  s->centroid_distance = Eigen::MatrixXd::Constant(nc, nc, -1);
  for (int a = 0; a < nc; ++a) {
    for (int b = 0; b < nc; ++b) {
      if (a == b) continue;
      Eigen::Matrix3d acc = Eigen::Matrix3d::Zero();
      int k = 0;
      for (int f = 0; f < nf; ++f) {
        if (!pose[a][f].valid || !pose[b][f].valid) continue;
        acc += pose[a][f].r.transpose() * pose[b][f].r;
        ++k;
      }
      if (k < 3) continue;
      const Eigen::Matrix3d mean = ProjectToRotation(acc);
      double e = 0;
      for (int f = 0; f < nf; ++f) {
        if (!pose[a][f].valid || !pose[b][f].valid) continue;
        e += std::pow(RotationAngle(mean.transpose() * pose[a][f].r.transpose() * pose[b][f].r), 2);
      }
      s->relative_rotation[a * nc + b] = mean;
      s->relative_rotation_rms(a, b) = std::sqrt(e / k);
      double d = 0;
      for (int f = 0; f < nf; ++f) {
        if (pose[a][f].valid && pose[b][f].valid) d += (pose[a][f].t - pose[b][f].t).norm();
      }
      s->centroid_distance(a, b) = d / k;
    }
  }
}

// A path (a marker's places in a cluster's frame) fitted by a sphere, if the fit is sure and
// its centre lies where a joint could: |p - c|^2 = r^2 is linear in (c, r^2 - |c|^2).
std::optional<SubjectShape::Pivot> FitPivot(const std::vector<Eigen::Vector3d>& path, double cluster_radius) {
  Eigen::Matrix4d ata = Eigen::Matrix4d::Zero();
  Eigen::Vector4d atb = Eigen::Vector4d::Zero();
  for (const Eigen::Vector3d& p : path) {
    const Eigen::Vector4d row(2 * p.x(), 2 * p.y(), 2 * p.z(), 1.0);
    ata += row * row.transpose();
    atb += row * p.squaredNorm();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(ata);
  if (!(eig.eigenvalues()(0) > 1e-12 * eig.eigenvalues()(3))) return std::nullopt;
  const Eigen::Vector4d sol = eig.eigenvectors() * (eig.eigenvalues().cwiseInverse().asDiagonal() *
                                                    (eig.eigenvectors().transpose() * atb));
  const Eigen::Vector3d centre = sol.head<3>();
  const double r2 = sol.w() + centre.squaredNorm();
  if (!(r2 > 0)) return std::nullopt;
  const double r = std::sqrt(r2);
  double geo = 0, alg = 0;
  for (const Eigen::Vector3d& p : path) {
    geo += std::pow((p - centre).norm() - r, 2);
    alg += std::pow(p.squaredNorm() - Eigen::Vector4d(2 * p.x(), 2 * p.y(), 2 * p.z(), 1.0).dot(sol), 2);
  }
  const double rms = std::sqrt(geo / path.size());
  // Least squares covariance of the centre: sigma^2 (A^T A)^-1. Successive frames are not
  // independent, so the frames are counted as if only every tenth were.
  const double floor_alg = 2 * r * kPivotNoiseM;
  const double sigma2 = std::max(alg / std::max<double>(1, path.size() - 4), floor_alg * floor_alg) * 10;
  const Eigen::Matrix4d cov = sigma2 * ata.inverse();
  const double centre_std = std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(
                                          cov.topLeftCorner<3, 3>()).eigenvalues().maxCoeff());
  if (rms > kMaxPivotRmsM || centre_std > kMaxPivotCentreStdM || r > kMaxPivotRadiusM) return std::nullopt;
  // A joint that a marker hangs from lies on the segment it hangs from, near that segment's
  // markers (the hip within the pelvis's, the shoulder at the chest's edge). A centre far
  // outside the cluster is a sphere through a nearly flat path seen from a segment that moved a
  // little against the right one: the knee's arc from the chest, bending a few degrees on the
  // pelvis while walking, fits a sphere 0.5 m from the chest, 3 cm wider. (A marker that kept
  // still against the cluster has a pivot of no radius, its own place, wherever that is.)
  if (r > kMaxStillPivotRadiusM && centre.norm() > kMaxPivotReach * cluster_radius) return std::nullopt;
  SubjectShape::Pivot pivot;
  pivot.centre = centre;
  pivot.radius = r;
  pivot.rms = rms;
  return pivot;
}

// Pivots: each marker outside a cluster whose path in the cluster's frame fits a sphere.
void LearnPivots(const std::vector<LearnedFrame>& frames, const std::vector<std::vector<Pose>>& pose, SubjectShape* s) {
  const int nc = static_cast<int>(s->clusters.size());
  for (int c = 0; c < nc; ++c) {
    double cluster_radius = 0;
    for (const Eigen::Vector3d& p : s->clusters[c].shape) cluster_radius = std::max(cluster_radius, p.norm());
    const std::vector<int>& members = s->clusters[c].markers;
    for (int m = 0; m < s->num_markers; ++m) {
      if (std::find(members.begin(), members.end(), m) != members.end()) continue;
      std::vector<Eigen::Vector3d> path;
      for (size_t f = 0; f < frames.size(); ++f) {
        if (pose[c][f].valid && frames[f].measured[m]) {
          path.push_back(pose[c][f].r.transpose() * (frames[f].position[m] - pose[c][f].t));
        }
      }
      if (static_cast<int>(path.size()) < kMinPivotFrames) continue;
      std::optional<SubjectShape::Pivot> pivot = FitPivot(path, cluster_radius);
      if (!pivot) continue;
      pivot->marker = m;
      pivot->cluster = c;
      s->pivots.push_back(*pivot);
    }
  }
}

// One pivot per marker, the nearest: a segment that did not turn against another while
// learning (the chest on the pelvis) makes every pivot in one also hold in the other, and only
// the nearest joint is the one the marker hangs from. And none for a marker hanging through a
// steady partner with a nearer pivot: a joint that did not bend while learning (a straight
// elbow) makes the markers beyond it look pivoted too.
void KeepNearestPivots(SubjectShape* s) {
  const int n = s->num_markers;
  auto steady = [&](int a, int b) {
    return a != b && s->distance_mean(a, b) > 0 && s->distance_spread(a, b) <= kLearnerSteadySpreadM;
  };
  std::vector<double> nearest(n, 1e9);
  for (const SubjectShape::Pivot& p : s->pivots) nearest[p.marker] = std::min(nearest[p.marker], p.radius);
  // Pivots as near as the nearest (clusters that moved as one): the one whose centre is nearest
  // its cluster, where a joint centre lies.
  std::vector<double> closest(n, 1e9);
  for (const SubjectShape::Pivot& p : s->pivots) {
    if (p.radius <= nearest[p.marker] + kSameRadiusM) closest[p.marker] = std::min(closest[p.marker], p.centre.norm());
  }
  std::vector<SubjectShape::Pivot> kept;
  std::vector<uint8_t> has(n, 0);
  for (const SubjectShape::Pivot& p : s->pivots) {
    if (p.radius > nearest[p.marker] + kSameRadiusM || p.centre.norm() > closest[p.marker] || has[p.marker]) continue;
    bool through = false;
    for (int b = 0; b < n; ++b) through = through || (steady(p.marker, b) && nearest[b] < p.radius);
    if (through) continue;
    has[p.marker] = 1;
    kept.push_back(p);
  }
  s->pivots = std::move(kept);
}

bool SteadyPair(const SubjectShape& s, int x, int y) {
  return s.distance_mean(x, y) > 0 && s.distance_spread(x, y) <= kLearnerSteadySpreadM;
}

// Handedness of confusable pairs seen from a pivoted marker p: of two markers steady to p, one
// with a twin (as far from p), the sign of the volume they span with p and its pivot, where it
// held in every frame.
void LearnHandedness(const std::vector<LearnedFrame>& frames, const std::vector<std::vector<Pose>>& pose,
                     SubjectShape* s) {
  const int n = s->num_markers;
  auto twins_from = [&](int c, int a, int b) {
    return SteadyPair(*s, c, a) && SteadyPair(*s, c, b) && std::abs(s->distance_mean(c, a) - s->distance_mean(c, b)) <= kTwinDistanceM;
  };
  for (int pi = 0; pi < static_cast<int>(s->pivots.size()); ++pi) {
    const SubjectShape::Pivot& pv = s->pivots[pi];
    const int p = pv.marker;
    auto steady_to_p = [&](int x) { return x != p && SteadyPair(*s, p, x); };
    // A marker with a twin (as far from p) is told from it by the volume it spans with any other
    // marker steady to p, so that one of the two suffices (the other may be missing).
    std::vector<uint8_t> has_twin(n, 0);
    for (int a = 0; a < n; ++a) {
      for (int b = 0; b < n; ++b) {
        if (a != b && a != p && b != p && twins_from(p, a, b)) has_twin[a] = 1;
      }
    }
    for (int a = 0; a < n; ++a) {
      if (!steady_to_p(a)) continue;
      for (int b = a + 1; b < n; ++b) {
        if (!steady_to_p(b) || !(has_twin[a] || has_twin[b])) continue;
        int pos = 0, neg = 0;
        double total = 0, least = 1e9;
        for (size_t f = 0; f < frames.size(); ++f) {
          const LearnedFrame& fr = frames[f];
          if (!pose[pv.cluster][f].valid || !fr.measured[p] || !fr.measured[a] || !fr.measured[b]) continue;
          const Eigen::Vector3d centre = pose[pv.cluster][f].r * pv.centre + pose[pv.cluster][f].t;
          Eigen::Matrix3d m3;
          m3 << fr.position[a] - fr.position[p], fr.position[b] - fr.position[p], centre - fr.position[p];
          const double det = m3.determinant();
          (det > 0 ? pos : neg) += 1;
          total += std::abs(det);
          least = std::min(least, std::abs(det));
        }
        const int k = pos + neg;
        // Only a sign that held in every frame, never near zero, tells the two apart.
        if (k < kMinPivotFrames || (pos > 0 && neg > 0) || least < 0.3 * total / k) continue;
        s->handedness.push_back({pi, a, b, pos > 0 ? 1.0 : -1.0, total / k});
      }
    }
  }
}

// Steady pairs' directions in each cluster's frame (neither marker in the cluster): a pair
// turned end for end keeps its distance, not its direction (the two wrist markers, the heel
// and the toe). Not between two clusters' markers: the trunk barely bends while learning, so
// those look steady but are not.
void LearnPairDirections(const std::vector<LearnedFrame>& frames, const std::vector<std::vector<Pose>>& pose,
                         SubjectShape* s) {
  const int n = s->num_markers, nc = static_cast<int>(s->clusters.size());
  std::vector<int> cluster_of(n, -1);
  for (int c = 0; c < nc; ++c) {
    for (int m : s->clusters[c].markers) cluster_of[m] = c;
  }
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      if (!SteadyPair(*s, a, b) || (cluster_of[a] >= 0 && cluster_of[b] >= 0 && cluster_of[a] != cluster_of[b])) continue;
      for (int c = 0; c < nc; ++c) {
        const std::vector<int>& members = s->clusters[c].markers;
        if (std::find(members.begin(), members.end(), a) != members.end() ||
            std::find(members.begin(), members.end(), b) != members.end()) {
          continue;
        }
        std::vector<Eigen::Vector3d> seen;
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        for (size_t f = 0; f < frames.size(); ++f) {
          if (!pose[c][f].valid || !frames[f].measured[a] || !frames[f].measured[b]) continue;
          seen.push_back((pose[c][f].r.transpose() * (frames[f].position[a] - frames[f].position[b])).normalized());
          sum += seen.back();
        }
        if (static_cast<int>(seen.size()) < kMinPivotFrames || sum.norm() < 1e-9) continue;
        const Eigen::Vector3d mean = sum.normalized();
        double least = 1;
        for (const Eigen::Vector3d& d : seen) least = std::min(least, d.dot(mean));
        if (least >= kPairDirectionLeastCos) s->pair_directions.push_back({a, b, c, mean, least});
      }
    }
  }
}

}  // namespace

SubjectShape SubjectShapeLearner::Result() const {
  SubjectShape s;
  s.num_markers = num_markers_;
  s.frames = static_cast<int>(frames_.size());
  PairDistances pairs(num_markers_);
  for (const Frame& f : frames_) pairs.Add(f.position, f.measured);
  pairs.MeanAndSpread(2, &s.distance_mean, &s.distance_spread);
  s.clusters = LearnClusterShapes(frames_, clusters_);
  const std::vector<std::vector<Pose>> pose = ClusterPoses(frames_, s.clusters);
  LearnRelativeRotations(pose, &s);
  LearnPivots(frames_, pose, &s);
  KeepNearestPivots(&s);
  LearnHandedness(frames_, pose, &s);
  LearnPairDirections(frames_, pose, &s);
  return s;
}

std::string AnyPoseOptions::Validate() const {
  if (!(noise_floor_m > 0 && noise_floor_m < 0.05)) return "noise_floor_m must be in (0, 0.05)";
  if (!(gate_sigmas > 0)) return "gate_sigmas must be positive";
  if (!(max_steady_spread_m > 0)) return "max_steady_spread_m must be positive";
  if (!(cluster_gate_m > 0)) return "cluster_gate_m must be positive";
  if (!(max_cluster_rms_m > 0)) return "max_cluster_rms_m must be positive";
  if (!(rotation_floor_rad > 0)) return "rotation_floor_rad must be positive";
  if (!(max_cluster_distance_change_m > 0)) return "max_cluster_distance_change_m must be positive";
  if (!(max_relative_rotation_rad > 0 && max_relative_rotation_rad <= M_PI)) {
    return "max_relative_rotation_rad must be in (0, pi]";
  }
  if (cluster_candidates < 1) return "cluster_candidates must be at least 1";
  if (combinations < 1) return "combinations must be at least 1";
  if (!(ambiguity_margin >= 0)) return "ambiguity_margin must not be negative";
  if (!(handedness_share >= 0 && handedness_share < 1)) return "handedness_share must be in [0, 1)";
  if (min_matched < 3) return "min_matched must be at least 3";
  return "";
}

namespace {

// A cluster's fit to some of the points.
struct ClusterFit {
  int cluster = -1;
  std::vector<int> point;  // (cluster markers) point index or -1
  int count = 0;
  double chi2 = 0;         // squared residuals over the noise floor squared
  double sq_sum = 0;       // squared residuals, m^2
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

// A labeling of the markers outside the fitted clusters, or of all.
struct Labeling {
  std::vector<int> point_of_marker;
  int count = 0;
  double cost = 0;    // squared residuals over their spreads squared, plus the clusters'
  double sq_sum = 0;  // squared residuals, m^2
  int terms = 0;      // residuals in sq_sum
};

class Labeler {
 public:
  Labeler(const std::vector<Eigen::Vector3d>& points, const SubjectShape& shape, const AnyPoseOptions& o)
      : pts_(points), s_(shape), o_(o), np_(static_cast<int>(points.size())), nm_(shape.num_markers) {
    dist_ = Eigen::MatrixXd::Zero(np_, np_);
    nb_.resize(np_);
    for (int i = 0; i < np_; ++i) {
      for (int j = 0; j < np_; ++j) {
        if (i == j) continue;
        dist_(i, j) = (pts_[i] - pts_[j]).norm();
        nb_[i].push_back({dist_(i, j), j});
      }
      std::sort(nb_[i].begin(), nb_[i].end());
    }
    cluster_of_.assign(nm_, -1);
    for (int c = 0; c < static_cast<int>(s_.clusters.size()); ++c) {
      for (int m : s_.clusters[c].markers) cluster_of_[m] = c;
    }
    steady_.resize(nm_);
    for (int a = 0; a < nm_; ++a) {
      for (int b = 0; b < nm_; ++b) {
        // Two clusters' markers are tied by their relative rotation, not by their distances: the
        // trunk barely bends while learning, so those distances look steady but are not.
        if (a != b && s_.distance_mean(a, b) > 0 && s_.distance_spread(a, b) <= o_.max_steady_spread_m &&
            !(cluster_of_[a] >= 0 && cluster_of_[b] >= 0 && cluster_of_[a] != cluster_of_[b])) {
          steady_[a].push_back(b);
        }
      }
    }
    pivots_of_.resize(nm_);
    for (int k = 0; k < static_cast<int>(s_.pivots.size()); ++k) pivots_of_[s_.pivots[k].marker].push_back(k);
  }

  std::optional<AnyPoseMatch> Run() {
    const int nc = static_cast<int>(s_.clusters.size());
    std::vector<std::vector<ClusterFit>> fits(nc);
    for (int c = 0; c < nc; ++c) fits[c] = FitCluster(c);
    std::vector<Combination> combos;
    std::vector<const ClusterFit*> chosen(nc, nullptr);
    Combine(fits, 0, &chosen, &combos);
    std::sort(combos.begin(), combos.end(), [](const Combination& a, const Combination& b) {
      return a.count != b.count ? a.count > b.count : a.penalty < b.penalty;
    });
    if (static_cast<int>(combos.size()) > o_.combinations) combos.resize(o_.combinations);
    std::vector<Labeling> results;
    for (const Combination& combo : combos) {
      if (combo.count == 0) continue;
      results.push_back(LabelRest(combo));
    }
    const std::optional<Labeling> best = Resolve(results);
    if (!best || best->count < o_.min_matched) return std::nullopt;
    AnyPoseMatch match;
    match.point_of_marker = best->point_of_marker;
    match.matched = best->count;
    match.rms_m = best->terms > 0 ? std::sqrt(best->sq_sum / best->terms) : 0;
    return match;
  }

 private:
  struct Combination {
    std::vector<const ClusterFit*> fits;  // (clusters) nullptr where not fitted
    int count = 0;
    double penalty = 0;
  };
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
  void ForNeighbours(int i, double d, double gate, F&& f) const {
    auto it = std::lower_bound(nb_[i].begin(), nb_[i].end(), std::make_pair(d - gate, -1));
    for (; it != nb_[i].end() && it->first <= d + gate; ++it) f(it->second);
  }

  // Every fit of cluster c: a triangle of its markers matched by side lengths, fitted, then
  // completed with the points nearest its other markers; best first.
  std::vector<ClusterFit> FitCluster(int c) const {
    const SubjectShape::Cluster& cl = s_.clusters[c];
    const int k = static_cast<int>(cl.markers.size());
    std::vector<ClusterFit> out;
    std::vector<std::vector<int>> seen;
    for (int u = 0; u < k; ++u) {
      for (int v = u + 1; v < k; ++v) {
        for (int w = v + 1; w < k; ++w) {
          const int mu = cl.markers[u], mv = cl.markers[v], mw = cl.markers[w];
          const double duv = (cl.shape[u] - cl.shape[v]).norm(), duw = (cl.shape[u] - cl.shape[w]).norm();
          const double dvw = (cl.shape[v] - cl.shape[w]).norm();
          for (int i = 0; i < np_; ++i) {
            ForNeighbours(i, duv, Gate(mu, mv), [&](int j) {
              ForNeighbours(i, duw, Gate(mu, mw), [&](int l) {
                if (l == j || std::abs(dist_(j, l) - dvw) > Gate(mv, mw)) return;
                std::vector<int> point(k, -1);
                point[u] = i;
                point[v] = j;
                point[w] = l;
                std::optional<ClusterFit> fit = Complete(c, point);
                if (!fit || std::find(seen.begin(), seen.end(), fit->point) != seen.end()) return;
                seen.push_back(fit->point);
                out.push_back(std::move(*fit));
              });
            });
          }
        }
      }
    }
    std::sort(out.begin(), out.end(), [](const ClusterFit& a, const ClusterFit& b) {
      return a.count != b.count ? a.count > b.count : a.chi2 < b.chi2;
    });
    if (static_cast<int>(out.size()) > o_.cluster_candidates) out.resize(o_.cluster_candidates);
    return out;
  }

  std::optional<ClusterFit> Complete(int c, std::vector<int> point) const {
    const SubjectShape::Cluster& cl = s_.clusters[c];
    const int k = static_cast<int>(cl.markers.size());
    ClusterFit fit;
    fit.cluster = c;
    for (int pass = 0; pass < 2; ++pass) {
      std::vector<int> idx;
      for (int q = 0; q < k; ++q) {
        if (point[q] >= 0) idx.push_back(q);
      }
      Eigen::Matrix3Xd from(3, idx.size()), to(3, idx.size());
      for (size_t q = 0; q < idx.size(); ++q) {
        from.col(q) = cl.shape[idx[q]];
        to.col(q) = pts_[point[idx[q]]];
      }
      const Eigen::Matrix4d t = RigidFit(from, to);
      fit.r = t.topLeftCorner<3, 3>();
      fit.t = t.topRightCorner<3, 1>();
      if (pass == 1 || static_cast<int>(idx.size()) == k) break;
      bool added = false;
      for (int q = 0; q < k; ++q) {
        if (point[q] >= 0) continue;
        const Eigen::Vector3d predicted = fit.r * cl.shape[q] + fit.t;
        int best = -1;
        double best_d = o_.cluster_gate_m;
        for (int i = 0; i < np_; ++i) {
          const double d = (pts_[i] - predicted).norm();
          if (d < best_d && std::find(point.begin(), point.end(), i) == point.end()) {
            best = i;
            best_d = d;
          }
        }
        if (best >= 0) {
          point[q] = best;
          added = true;
        }
      }
      if (!added) break;
    }
    for (int q = 0; q < k; ++q) {
      if (point[q] < 0) continue;
      const double e = (pts_[point[q]] - (fit.r * cl.shape[q] + fit.t)).norm();
      if (e > o_.cluster_gate_m) return std::nullopt;
      fit.sq_sum += e * e;
      ++fit.count;
    }
    if (std::sqrt(fit.sq_sum / fit.count) > o_.max_cluster_rms_m) return std::nullopt;
    fit.chi2 = fit.sq_sum / (o_.noise_floor_m * o_.noise_floor_m);
    fit.point = std::move(point);
    return fit;
  }

  // Every combination of one fit (or none) per cluster with no point used twice, each fitted
  // cluster agreeing in rotation with at least one other.
  void Combine(const std::vector<std::vector<ClusterFit>>& fits, int c, std::vector<const ClusterFit*>* chosen,
               std::vector<Combination>* out) const {
    const int nc = static_cast<int>(fits.size());
    if (c == nc) {
      Combination combo;
      combo.fits = *chosen;
      for (const ClusterFit* f : *chosen) {
        if (f == nullptr) continue;
        combo.count += f->count;
        combo.penalty += f->chi2;
      }
      // Every two fitted clusters must agree with what was learned: a left/right-swapped twin
      // (the coplanar pelvis fits upside down) is turned ~180 deg against the others, and a
      // chance triangle (the head's three markers) lies far from where the head was.
      for (int a = 0; a < nc; ++a) {
        if ((*chosen)[a] == nullptr) continue;
        for (int b = a + 1; b < nc; ++b) {
          if ((*chosen)[b] == nullptr || s_.relative_rotation_rms(a, b) < 0) continue;
          const Eigen::Matrix3d rel = (*chosen)[a]->r.transpose() * (*chosen)[b]->r;
          const double dev = RotationAngle(s_.relative_rotation[a * nc + b].transpose() * rel);
          if (dev > o_.max_relative_rotation_rad) return;
          const double apart = ((*chosen)[a]->t - (*chosen)[b]->t).norm();
          if (std::abs(apart - s_.centroid_distance(a, b)) > o_.max_cluster_distance_change_m) return;
          combo.penalty += std::pow(dev / (s_.relative_rotation_rms(a, b) + o_.rotation_floor_rad), 2);
        }
      }
      out->push_back(std::move(combo));
      return;
    }
    (*chosen)[c] = nullptr;
    Combine(fits, c + 1, chosen, out);
    for (const ClusterFit& f : fits[c]) {
      bool clash = false;
      for (int a = 0; a < c && !clash; ++a) {
        if ((*chosen)[a] == nullptr) continue;
        for (int p : f.point) {
          if (p >= 0 && std::find((*chosen)[a]->point.begin(), (*chosen)[a]->point.end(), p) !=
                            (*chosen)[a]->point.end()) {
            clash = true;
          }
        }
      }
      if (clash) continue;
      (*chosen)[c] = &f;
      Combine(fits, c + 1, chosen, out);
    }
    (*chosen)[c] = nullptr;
  }

  // The markers outside the combination's clusters, chain by chain.
  Labeling LabelRest(const Combination& combo) {
    const int nc = static_cast<int>(s_.clusters.size());
    Labeling base;
    base.point_of_marker.assign(nm_, -1);
    for (int c = 0; c < nc; ++c) {
      const ClusterFit* f = combo.fits[c];
      if (f == nullptr) continue;
      for (size_t q = 0; q < f->point.size(); ++q) {
        if (f->point[q] >= 0) base.point_of_marker[s_.clusters[c].markers[q]] = f->point[q];
      }
      base.sq_sum += f->sq_sum;
      base.terms += f->count;
    }
    base.count = combo.count;
    base.cost = combo.penalty;
    fits_ = combo.fits;
    PlacePairs(&base);
    fixed_ = base.point_of_marker;
    can_bridge_.assign(nm_, 0);
    for (int m = 0; m < nm_; ++m) can_bridge_[m] = fixed_[m] < 0 && CanBridge(m);
    // Chains: the unlabeled markers joined by steady pairs.
    std::vector<int> chain_of(nm_, -1);
    std::vector<std::vector<int>> chains;
    for (int m = 0; m < nm_; ++m) {
      if (fixed_[m] >= 0 || chain_of[m] >= 0) continue;
      std::vector<int> members{m};
      chain_of[m] = static_cast<int>(chains.size());
      for (size_t q = 0; q < members.size(); ++q) {
        for (int b : steady_[members[q]]) {
          if (fixed_[b] < 0 && chain_of[b] < 0) {
            chain_of[b] = chain_of[m];
            members.push_back(b);
          }
        }
      }
      // Search order: the markers held by what is labeled first, then along the chain.
      std::stable_sort(members.begin(), members.end(),
                       [&](int a, int b) { return AnchorCount(a) > AnchorCount(b); });
      chains.push_back(OrderAlongChain(members));
    }
    // Each chain searched on its own with every point free; then one labeling per chain with
    // no point used twice (so that a chain cannot take another's points unnoticed).
    std::vector<std::vector<Labeling>> leaves;
    for (const std::vector<int>& chain : chains) {
      if (std::none_of(chain.begin(), chain.end(), [&](int m) { return AnchorCount(m) > 0; })) continue;
      leaves.push_back(SearchChain(chain));

    }
    std::vector<Labeling> joint;
    JoinChains(leaves, 0, base, &joint);
    std::optional<Labeling> best = Resolve(joint);
    return best ? *best : base;
  }

  // A cluster with two of its markers left (no triangle to fit) is labeled from them where
  // exactly one way of taking two points for them turns the cluster (about the line through
  // them, as near the learned relative rotations as it goes) no further against every fitted
  // cluster than a combination of fits may, with its centroid as far from theirs: the two front
  // head markers, whose exchange turns the head half round. Two markers that only a few tens
  // of degrees tell apart (a front head marker and the back one) stay unlabeled.
  void PlacePairs(Labeling* base) const {
    const int nc = static_cast<int>(s_.clusters.size());
    std::vector<uint8_t> used(np_, 0);
    for (int p : base->point_of_marker) {
      if (p >= 0) used[p] = 1;
    }
    for (int c = 0; c < nc; ++c) {
      if (fits_[c] != nullptr) continue;
      const SubjectShape::Cluster& cl = s_.clusters[c];
      // The orientations the fitted clusters predict for this one (world_from_cluster).
      std::vector<int> refs;
      std::vector<Eigen::Matrix3d> predicted;  // (refs)
      Eigen::Matrix3d predicted_sum = Eigen::Matrix3d::Zero();
      for (int a = 0; a < nc; ++a) {
        if (fits_[a] == nullptr || s_.relative_rotation_rms(a, c) < 0) continue;
        refs.push_back(a);
        predicted.push_back(fits_[a]->r * s_.relative_rotation[a * nc + c]);
        predicted_sum += predicted.back();
      }
      if (refs.empty()) continue;
      struct Hypothesis {
        int mu, mv, pu, pv;
        double penalty;
      };
      std::vector<Hypothesis> found;
      const int k = static_cast<int>(cl.markers.size());
      for (int u = 0; u < k; ++u) {
        for (int v = u + 1; v < k; ++v) {
          const int mu = cl.markers[u], mv = cl.markers[v];
          const Eigen::Vector3d model = cl.shape[v] - cl.shape[u];
          for (int i = 0; i < np_; ++i) {
            if (used[i]) continue;
            ForNeighbours(i, model.norm(), Gate(mu, mv), [&](int j) {
              if (used[j] || found.size() > 1) return;  // two ways: ambiguous
              const Eigen::Vector3d seen = (pts_[j] - pts_[i]).normalized();
              const Eigen::Matrix3d r0 =
                  Eigen::Quaterniond::FromTwoVectors(model.normalized(), seen).toRotationMatrix();
              // The turn about `seen` that brings r0 nearest the predicted orientations.
              const Eigen::Matrix3d m = r0 * predicted_sum.transpose();
              Eigen::Matrix3d cross;
              cross << 0, -seen.z(), seen.y(), seen.z(), 0, -seen.x(), -seen.y(), seen.x(), 0;
              const double theta = std::atan2((cross * m).trace(), m.trace() - seen.dot(m * seen));
              const Eigen::Matrix3d r = Eigen::AngleAxisd(theta, seen).toRotationMatrix() * r0;
              const Eigen::Vector3d centroid = pts_[i] - r * cl.shape[u];
              double penalty = 0;
              for (size_t q = 0; q < refs.size(); ++q) {
                const int a = refs[q];
                const double dev = RotationAngle(predicted[q].transpose() * r);
                const double apart = (centroid - fits_[a]->t).norm();
                if (dev > o_.max_relative_rotation_rad ||
                    std::abs(apart - s_.centroid_distance(a, c)) > o_.max_cluster_distance_change_m) {
                  return;
                }
                penalty += std::pow(dev / (s_.relative_rotation_rms(a, c) + o_.rotation_floor_rad), 2);
              }
              found.push_back({mu, mv, i, j, penalty});
            });
          }
        }
      }
      if (found.size() != 1) continue;
      base->point_of_marker[found[0].mu] = found[0].pu;
      base->point_of_marker[found[0].mv] = found[0].pv;
      used[found[0].pu] = used[found[0].pv] = 1;
      base->count += 2;
      base->cost += found[0].penalty;
    }
  }

  int AnchorCount(int m) const {
    int k = 0;
    for (int pv : pivots_of_[m]) k += fits_[s_.pivots[pv].cluster] != nullptr;
    for (int b : steady_[m]) k += fixed_[b] >= 0;
    return k;
  }

  std::vector<int> OrderAlongChain(const std::vector<int>& members) const {
    std::vector<int> order;
    std::vector<uint8_t> done(nm_, 0);
    for (int start : members) {
      if (done[start]) continue;
      std::vector<int> queue{start};
      done[start] = 1;
      for (size_t q = 0; q < queue.size(); ++q) {
        order.push_back(queue[q]);
        for (int b : steady_[queue[q]]) {
          if (!done[b] && std::find(members.begin(), members.end(), b) != members.end()) {
            done[b] = 1;
            queue.push_back(b);
          }
        }
      }
    }
    return order;
  }

  Eigen::Vector3d PivotCentre(int pv) const {
    const SubjectShape::Pivot& p = s_.pivots[pv];
    const ClusterFit* f = fits_[p.cluster];
    return f->r * p.centre + f->t;
  }

  double PivotSigma(int pv) const { return std::max(s_.pivots[pv].rms, o_.noise_floor_m); }

  // The distances marker m must keep, given `assigned` (marker -> point).
  std::vector<Constraint> ConstraintsOf(int m, const std::vector<int>& assigned) const {
    std::vector<Constraint> out;
    for (int pv : pivots_of_[m]) {
      if (fits_[s_.pivots[pv].cluster] != nullptr) out.push_back({PivotCentre(pv), s_.pivots[pv].radius, PivotSigma(pv)});
    }
    for (int b : steady_[m]) {
      if (assigned[b] >= 0) out.push_back({pts_[assigned[b]], s_.distance_mean(m, b), Sigma(m, b)});
    }
    return out;
  }

  // False where a handedness learned for m's pair says the assignment is mirrored.
  bool HandednessHolds(int m, const std::vector<int>& assigned) const {
    for (const SubjectShape::Handedness& h : s_.handedness) {
      if (h.a != m && h.b != m) continue;
      const SubjectShape::Pivot& pv = s_.pivots[h.pivot];
      if (fits_[pv.cluster] == nullptr || assigned[h.a] < 0 || assigned[h.b] < 0 || assigned[pv.marker] < 0) continue;
      const Eigen::Vector3d p = pts_[assigned[pv.marker]];
      Eigen::Matrix3d m3;
      m3 << pts_[assigned[h.a]] - p, pts_[assigned[h.b]] - p, PivotCentre(h.pivot) - p;
      const double det = m3.determinant();
      if (std::abs(det) >= o_.handedness_share * h.typical && det * h.sign < 0) return false;
    }
    return true;
  }

  // Whether marker m, hidden, could be placed by three or more distances (its pivots in fitted
  // clusters and its steady partners), none of them twins: two partners as far from it (the
  // elbow's two wrist markers) place it in two mirror images, one for each way round, and
  // what else it would hold (the finger marker) keeps only one distance that says anything.
  bool CanBridge(int m) const {
    int k = static_cast<int>(steady_[m].size());
    for (int pv : pivots_of_[m]) k += fits_[s_.pivots[pv].cluster] != nullptr;
    for (int a : steady_[m]) {
      for (int b : steady_[m]) {
        if (a < b && std::abs(s_.distance_mean(m, a) - s_.distance_mean(m, b)) <= kTwinDistanceM) return false;
      }
    }
    return k >= 3;
  }

  bool IsSteady(int a, int b) const { return std::find(steady_[a].begin(), steady_[a].end(), b) != steady_[a].end(); }

  // Where marker m has no point (hidden), whether three or more of its distances (to its
  // partners' points and pivots) can all hold at one place: the squared spreads by which the
  // best place misses them, or -1 where fewer than three place it or none keeps every gate.
  // Three spheres meet in two points or none; the best place is refined from both.
  double Bridge(int m, const std::vector<int>& assigned) const {
    const std::vector<Constraint> cons = ConstraintsOf(m, assigned);
    if (cons.size() < 3) return -1;
    // Trilateration on the first three spheres.
    const Eigen::Vector3d c0 = cons[0].from, c1 = cons[1].from, c2 = cons[2].from;
    const double d = (c1 - c0).norm();
    if (d < 1e-6) return -1;
    const Eigen::Vector3d ex = (c1 - c0) / d;
    const double i = ex.dot(c2 - c0);
    const Eigen::Vector3d off = c2 - c0 - i * ex;
    const double j = off.norm();
    if (j < 1e-3) return -1;  // the centres in a line: the place is a circle
    const Eigen::Vector3d ey = off / j, ez = ex.cross(ey);
    const double r0 = cons[0].distance, r1 = cons[1].distance, r2 = cons[2].distance;
    const double x = (r0 * r0 - r1 * r1 + d * d) / (2 * d);
    const double y = (r0 * r0 - r2 * r2 + i * i + j * j) / (2 * j) - i * x / j;
    const double z = std::sqrt(std::max(0.0, r0 * r0 - x * x - y * y));
    double best = -1;
    for (const double side : {1.0, -1.0}) {
      Eigen::Vector3d a = c0 + x * ex + y * ey + side * z * ez;
      // Gauss-Newton, damped (the two places merge where the spheres barely meet).
      for (int it = 0; it < 8; ++it) {
        Eigen::Matrix3d jtj = Eigen::Matrix3d::Identity() * 1e-9;
        Eigen::Vector3d jte = Eigen::Vector3d::Zero();
        for (const Constraint& c : cons) {
          const Eigen::Vector3d v = a - c.from;
          const double n = std::max(v.norm(), 1e-9);
          const Eigen::Vector3d g = v / (n * c.sigma);
          const double e = (n - c.distance) / c.sigma;
          jtj += g * g.transpose();
          jte += g * e;
        }
        a -= jtj.ldlt().solve(jte);
      }
      double chi2 = 0;
      bool ok = true;
      for (const Constraint& c : cons) {
        const double e = ((a - c.from).norm() - c.distance) / c.sigma;
        ok = ok && std::abs(e) <= o_.gate_sigmas;
        chi2 += e * e;
      }
      if (ok && (best < 0 || chi2 < best)) best = chi2;
    }
    return best;
  }

  // Depth-first over the chain's markers (each: a point that keeps every distance, or none);
  // the best few labelings after dropping weakly held markers.
  std::vector<Labeling> SearchChain(const std::vector<int>& chain) {
    std::vector<int> assigned = fixed_;
    std::vector<uint8_t> used(np_, 0);
    for (int p : fixed_) {
      if (p >= 0) used[p] = 1;
    }
    std::vector<Labeling> leaves;
    int nodes = 0;
    std::vector<uint8_t> had_candidates(chain.size(), 0);  // on the path searched
    std::function<void(size_t)> dfs = [&](size_t q) {
      if (++nodes > kMaxSearchNodes) return;
      if (q == chain.size()) {
        leaves.push_back(Evaluate(chain, assigned));
        return;
      }
      const int m = chain[q];
      std::vector<Constraint> cons = ConstraintsOf(m, assigned);
      // A marker none of whose partners has a point yet may hang from one left without a point
      // that is itself held: the heel through the hidden ankle marker, from the knee. Its
      // candidates lie within reach of what holds the hidden partner; Evaluate keeps them only
      // where the hidden marker can be placed (Bridge). Only a partner that had no candidate
      // counts as hidden (else every partner left out would double the search).
      std::vector<Constraint> reach;
      had_candidates[q] = 0;
      if (cons.empty()) {
        for (size_t r = 0; r < q; ++r) {
          const int x = chain[r];
          if (assigned[x] >= 0 || had_candidates[r] || !IsSteady(m, x) || !can_bridge_[x]) continue;
          for (const Constraint& c : ConstraintsOf(x, assigned)) {
            reach.push_back({c.from, c.distance, c.sigma + Sigma(m, x)});
            reach.back().reach = s_.distance_mean(m, x);
          }
        }
      }
      if (!cons.empty() || !reach.empty()) {
        std::vector<std::pair<double, int>> cands;
        // Candidates from the first distance's shell in the sorted table when it is a point's.
        for (int i = 0; i < np_; ++i) {
          if (used[i]) continue;
          double cost = 0;
          bool ok = true;
          for (const Constraint& c : cons) {
            const double e = ((pts_[i] - c.from).norm() - c.distance) / c.sigma;
            if (std::abs(e) > o_.gate_sigmas) {
              ok = false;
              break;
            }
            cost += e * e;
          }
          for (const Constraint& c : reach) {
            const double d = (pts_[i] - c.from).norm(), g = o_.gate_sigmas * c.sigma;
            ok = ok && d <= c.distance + c.reach + g && d >= std::abs(c.distance - c.reach) - g;
          }
          if (ok) cands.push_back({cost, i});
        }
        std::sort(cands.begin(), cands.end());
        had_candidates[q] = !cands.empty();
        for (const auto& [cost, i] : cands) {
          assigned[m] = i;
          if (HandednessHolds(m, assigned)) {
            used[i] = 1;
            dfs(q + 1);
            used[i] = 0;
          }
          assigned[m] = -1;
        }
      }
      dfs(q + 1);
    };
    dfs(0);
    std::sort(leaves.begin(), leaves.end(), [](const Labeling& a, const Labeling& b) { return Better(a, b); });
    std::vector<Labeling> kept;
    for (Labeling& l : leaves) {
      if (static_cast<int>(kept.size()) >= kLeavesPerChain) break;
      if (std::none_of(kept.begin(), kept.end(),
                       [&](const Labeling& k) { return k.point_of_marker == l.point_of_marker; })) {
        kept.push_back(std::move(l));
      }
    }
    Labeling none;
    none.point_of_marker.assign(nm_, -1);
    kept.push_back(none);
    return kept;
  }

  // The chain's labeling with markers held by fewer than kMinSupport distances dropped (in
  // turn, as dropping one weakens others); cost and residuals of what is left.
  Labeling Evaluate(const std::vector<int>& chain, std::vector<int> assigned) const {
    // A hidden chain marker that three or more distances place (Bridge) holds each partner it
    // has a distance to, as a seen one would.
    std::vector<double> bridge(nm_, -1);
    auto place_hidden = [&] {
      for (int m : chain) bridge[m] = assigned[m] < 0 && can_bridge_[m] ? Bridge(m, assigned) : -1;
    };
    place_hidden();
    auto support = [&](int m) {
      int k = 0;
      for (int pv : pivots_of_[m]) k += fits_[s_.pivots[pv].cluster] != nullptr;
      for (int b : steady_[m]) k += assigned[b] >= 0 || bridge[b] >= 0;
      return k;
    };
    // A marker held by one distance is a point on a shell, which a ghost (or another marker,
    // when the right one is missing) falls into too easily; it keeps its point only as a short
    // leaf (the toe on the ankle: a small shell) on a marker held by two or more. Dropped in
    // turn, as dropping one weakens others.
    auto held = [&](int m) {
      const int k = support(m);
      if (k >= kMinSupport) return true;
      if (k != 1) return false;
      for (int b : steady_[m]) {
        if (assigned[b] >= 0 && s_.distance_mean(m, b) <= kMaxLeafDistanceM &&
            (fixed_[b] >= 0 || support(b) >= kMinSupport)) {
          return true;
        }
      }
      return false;
    };
    for (bool changed = true; changed;) {
      changed = false;
      for (int m : chain) {
        if (assigned[m] >= 0 && !held(m)) {
          assigned[m] = -1;
          changed = true;
        }
      }
      if (changed) place_hidden();
    }
    Labeling l;
    l.point_of_marker.assign(nm_, -1);
    for (int m : chain) {
      if (assigned[m] < 0) {
        if (bridge[m] > 0) l.cost += bridge[m];
        continue;
      }
      l.point_of_marker[m] = assigned[m];
      ++l.count;
      for (int pv : pivots_of_[m]) {
        if (fits_[s_.pivots[pv].cluster] == nullptr) continue;
        const double e = (pts_[assigned[m]] - PivotCentre(pv)).norm() - s_.pivots[pv].radius;
        l.cost += std::pow(e / PivotSigma(pv), 2);
        l.sq_sum += e * e;
        ++l.terms;
      }
      for (int b : steady_[m]) {
        // Pairs inside the chain counted once; pairs to the clusters' markers every time.
        if (assigned[b] < 0 || (fixed_[b] < 0 && b < m)) continue;
        const double e = (pts_[assigned[m]] - pts_[assigned[b]]).norm() - s_.distance_mean(m, b);
        l.cost += std::pow(e / Sigma(m, b), 2);
        l.sq_sum += e * e;
        ++l.terms;
      }
    }
    return l;
  }

  // One labeling per chain, no point used twice.
  void JoinChains(const std::vector<std::vector<Labeling>>& leaves, size_t c, const Labeling& acc,
                  std::vector<Labeling>* out) const {
    if (out->size() > 4096) return;
    if (c == leaves.size()) {
      out->push_back(acc);
      return;
    }
    for (const Labeling& l : leaves[c]) {
      bool clash = false;
      for (int m = 0; m < nm_ && !clash; ++m) {
        if (l.point_of_marker[m] < 0) continue;
        clash = std::find(acc.point_of_marker.begin(), acc.point_of_marker.end(), l.point_of_marker[m]) !=
                acc.point_of_marker.end();
      }
      if (clash) continue;
      Labeling next = acc;
      for (int m = 0; m < nm_; ++m) {
        if (l.point_of_marker[m] >= 0) next.point_of_marker[m] = l.point_of_marker[m];
      }
      next.count += l.count;
      next.cost += l.cost;
      next.sq_sum += l.sq_sum;
      next.terms += l.terms;
      JoinChains(leaves, c + 1, next, out);
    }
  }

  // More markers first, then the least cost.
  static bool Better(const Labeling& a, const Labeling& b) {
    return a.count != b.count ? a.count > b.count : a.cost < b.cost;
  }

  // The best labeling (Better), less the markers that another as full and nearly as good gives
  // other points.
  std::optional<Labeling> Resolve(const std::vector<Labeling>& all) const {
    if (all.empty()) return std::nullopt;
    const Labeling* best = &all[0];
    for (const Labeling& l : all) {
      if (Better(l, *best)) best = &l;
    }
    Labeling out = *best;
    for (const Labeling& l : all) {
      if (&l == best || l.count < best->count || l.cost > best->cost + o_.ambiguity_margin) continue;
      for (int m = 0; m < nm_; ++m) {
        if (out.point_of_marker[m] >= 0 && l.point_of_marker[m] != out.point_of_marker[m]) {
          out.point_of_marker[m] = -1;
          --out.count;
        }
      }
    }
    return out;
  }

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
  std::vector<int> fixed_;  // marker -> point from the clusters
  std::vector<uint8_t> can_bridge_;  // per marker: CanBridge, for these fits
};

}  // namespace

std::optional<AnyPoseMatch> LabelAnyPose(const std::vector<Eigen::Vector3d>& points, const SubjectShape& shape,
                                         const AnyPoseOptions& options) {
  const std::string problem = options.Validate();
  if (!problem.empty()) throw InputError("any-pose labeler: " + problem);
  if (shape.num_markers == 0 || static_cast<int>(points.size()) < options.min_matched) return std::nullopt;
  return Labeler(points, shape, options).Run();
}

namespace {

// Depth-first search of LabelBySteadyDistances: marker by marker, unlabeled or given a point
// every steady distance to what is labeled so far allows.
class SteadySearch {
 public:
  SteadySearch(const std::vector<std::optional<Eigen::Vector3d>>& known, const std::vector<Eigen::Vector3d>& points,
               const SubjectShape& shape, const AnyPoseOptions& options)
      : known_(known), points_(points), shape_(shape), options_(options) {
    const int n = static_cast<int>(known.size());
    for (int m = 0; m < n; ++m) {
      if (known[m]) continue;
      // Candidates: points every steady distance to a labeled marker allows.
      std::vector<int> candidates;
      bool has_steady = false;
      for (int k = 0; k < n; ++k) has_steady = has_steady || (k != m && Steady(m, k));
      if (!has_steady) continue;
      for (int p = 0; p < static_cast<int>(points.size()); ++p) {
        bool ok = true;
        for (int k = 0; k < n && ok; ++k) {
          if (k != m && known[k] && Steady(m, k)) ok = Holds(m, k, (points[p] - *known[k]).norm());
        }
        if (ok) candidates.push_back(p);
      }
      if (candidates.empty()) continue;
      lost_.push_back(m);
      candidates_.push_back(std::move(candidates));
    }
    choice_.assign(lost_.size(), -1);
    point_taken_.assign(points.size(), false);
    // The clusters' rotations, from their labeled markers (three or more).
    rotation_.resize(shape.clusters.size());
    for (size_t c = 0; c < shape.clusters.size(); ++c) {
      const SubjectShape::Cluster& cl = shape.clusters[c];
      std::vector<int> have;
      for (size_t k = 0; k < cl.markers.size(); ++k) {
        if (known[cl.markers[k]]) have.push_back(static_cast<int>(k));
      }
      if (have.size() < 3) continue;
      Eigen::Matrix3Xd from(3, have.size()), to(3, have.size());
      for (size_t k = 0; k < have.size(); ++k) {
        from.col(k) = cl.shape[have[k]];
        to.col(k) = *known[cl.markers[have[k]]];
      }
      rotation_[c] = RigidFit(from, to).topLeftCorner<3, 3>();
    }
  }

  std::vector<int> Run() {
    if (!lost_.empty()) Search(0, 0);
    std::vector<int> out(known_.size(), -1);
    if (aborted_ || leaves_.empty()) return out;
    // The loosest fit decides last: of the labelings as large and as well turned, the one whose
    // other learned distances (across joints) fit best, by a margin per distance.
    const Leaf* best = &leaves_[0];
    for (const Leaf& l : leaves_) {
      if (l.loose_cost < best->loose_cost) best = &l;
    }
    out = best->labels;
    // Only a pose like those learned says anything by them: where even the best fits worse
    // (a crouch learned from a walk), every labeling as large counts alike.
    const bool loose_fits = best->loose_cost <= kMaxLooseFit;
    for (const Leaf& l : leaves_) {
      if (loose_fits && l.loose_cost > best->loose_cost + kLooseMargin) continue;
      for (size_t m = 0; m < out.size(); ++m) {
        if (l.labels[m] != best->labels[m]) out[m] = -1;
      }
    }
    return out;
  }

 private:
  static constexpr int kMaxNodes = 20000;  // a search this large is a crowd of ghosts: give up (~5 ms)

  bool Steady(int a, int b) const {
    return shape_.distance_mean(a, b) >= 0 && shape_.distance_spread(a, b) <= options_.max_steady_spread_m;
  }
  bool Holds(int a, int b, double d) const {
    const double spread = std::hypot(shape_.distance_spread(a, b), options_.noise_floor_m);
    return std::abs(d - shape_.distance_mean(a, b)) <= options_.gate_sigmas * spread;
  }

  // The labeling so far, of the markers given a point that a steady distance holds (to a
  // labeled marker or to one given a point here); `count` gets how many.
  std::vector<int> Supported(int* count) const {
    std::vector<int> labels(known_.size(), -1);
    *count = 0;
    for (size_t i = 0; i < lost_.size(); ++i) {
      if (choice_[i] < 0) continue;
      bool held = false;
      for (size_t k = 0; k < known_.size() && !held; ++k) held = known_[k] && Steady(lost_[i], static_cast<int>(k));
      for (size_t j = 0; j < lost_.size() && !held; ++j) held = j != i && choice_[j] >= 0 && Steady(lost_[i], lost_[j]);
      if (!held) continue;
      labels[lost_[i]] = choice_[i];
      ++*count;
    }
    return labels;
  }

  // How many steady pairs `labels` (with the labeled markers) turns clearly against their
  // learned direction in some fitted cluster's frame, counting only pairs it labels at least one
  // of. A pair counts once however many clusters see it turned: a pose unlike those learned
  // (the forearm turned across the body) turns a labeling and its mirror twin against different
  // clusters, and neither then goes first. (Counted per cluster, the wrist markers of a 1.5 m
  // subject reaching across were taken for each other: the right labeling was turned against
  // all three clusters, its twin against two.)
  int TurnedAgainst(const std::vector<int>& labels) const {
    int against = 0;
    std::pair<int, int> counted(-1, -1);  // a pair's directions are listed together
    for (const SubjectShape::PairDirection& pd : shape_.pair_directions) {
      if (!rotation_[pd.cluster] || (labels[pd.a] < 0 && labels[pd.b] < 0)) continue;
      if (counted == std::make_pair(pd.a, pd.b)) continue;
      const std::optional<Eigen::Vector3d> a = labels[pd.a] >= 0 ? points_[labels[pd.a]] : known_[pd.a];
      const std::optional<Eigen::Vector3d> b = labels[pd.b] >= 0 ? points_[labels[pd.b]] : known_[pd.b];
      if (!a || !b || (*a - *b).norm() < 1e-9) continue;
      const double cosine = (rotation_[pd.cluster]->transpose() * (*a - *b)).normalized().dot(pd.direction);
      if (cosine < pd.least - kPairDirectionSlackCos) {
        ++against;
        counted = {pd.a, pd.b};
      }
    }
    return against;
  }

  // Mean squared spreads by which the labeled points miss the learned distances to the labeled
  // markers that are not steady (across joints: wide, but a wrist is nearer the shoulder than
  // the fingers are). A mean, not a sum: twins (mirror images) miss them nearly alike, and a
  // sum over a score of distances would tell them apart by its noise.
  double LooseCost(const std::vector<int>& labels) const {
    double cost = 0;
    int count = 0;
    for (size_t m = 0; m < labels.size(); ++m) {
      if (labels[m] < 0) continue;
      for (size_t k = 0; k < known_.size(); ++k) {
        if (!known_[k] || shape_.distance_mean(m, k) < 0 || Steady(static_cast<int>(m), static_cast<int>(k))) continue;
        const double spread = std::hypot(shape_.distance_spread(m, k), options_.noise_floor_m);
        cost += std::pow(((points_[labels[m]] - *known_[k]).norm() - shape_.distance_mean(m, k)) / spread, 2);
        ++count;
      }
    }
    return count > 0 ? cost / count : 0;
  }

  void Search(size_t i, int assigned) {
    if (aborted_ || ++nodes_ > kMaxNodes) {
      aborted_ = true;
      return;
    }
    if (assigned + static_cast<int>(lost_.size() - i) < best_count_) return;
    if (i == lost_.size()) {
      int count = 0;
      const std::vector<int> labels = Supported(&count);
      if (count == 0 || count < best_count_) return;
      const int against = TurnedAgainst(labels);
      if (count > best_count_ || against < best_against_) {
        best_count_ = count;
        best_against_ = against;
        leaves_.clear();
      } else if (against > best_against_) {
        return;
      }
      // Too many as good: a crowd of ghosts; nothing is labeled.
      if (leaves_.size() >= kMaxLeaves) aborted_ = true;
      leaves_.push_back({labels, LooseCost(labels)});
      return;
    }
    const int m = lost_[i];
    for (int p : candidates_[i]) {
      if (point_taken_[p]) continue;
      bool ok = true;
      for (size_t j = 0; j < i && ok; ++j) {
        if (choice_[j] >= 0 && Steady(m, lost_[j])) ok = Holds(m, lost_[j], (points_[p] - points_[choice_[j]]).norm());
      }
      if (!ok) continue;
      choice_[i] = p;
      point_taken_[p] = true;
      Search(i + 1, assigned + 1);
      point_taken_[p] = false;
      choice_[i] = -1;
    }
    Search(i + 1, assigned);
  }

  const std::vector<std::optional<Eigen::Vector3d>>& known_;
  const std::vector<Eigen::Vector3d>& points_;
  const SubjectShape& shape_;
  const AnyPoseOptions& options_;
  std::vector<int> lost_;                      // markers sought
  std::vector<std::vector<int>> candidates_;   // (lost_) points each may take
  std::vector<int> choice_;                    // (lost_) point or -1
  std::vector<bool> point_taken_;
  struct Leaf {
    std::vector<int> labels;  // (markers) point or -1
    double loose_cost = 0;
  };
  static constexpr size_t kMaxLeaves = 256;
  // Mean squared spreads per distance: the best fits within 2 spreads on average, and better
  // than the rest by 2 (twins differ by a few hundredths, a wrist and the finger marker by 3 or
  // more). Margin 1 let a heel take the toe's point in jumping jacks learned from a walk; the
  // sum, not the mean, mislabeled 68 of 9637 in other motions (the any-pose tests).
  static constexpr double kMaxLooseFit = 4.0;
  static constexpr double kLooseMargin = 2.0;
  std::vector<Leaf> leaves_;                   // the largest, best turned labelings found
  std::vector<std::optional<Eigen::Matrix3d>> rotation_;  // (clusters) world_from_cluster, where fitted
  int best_count_ = 0;
  int best_against_ = 0;                       // twin pairs they turn against their direction
  int nodes_ = 0;
  bool aborted_ = false;
};

}  // namespace

std::vector<int> LabelBySteadyDistances(const std::vector<std::optional<Eigen::Vector3d>>& known,
                                        const std::vector<Eigen::Vector3d>& points, const SubjectShape& shape,
                                        const AnyPoseOptions& options) {
  if (static_cast<int>(known.size()) != shape.num_markers) {
    throw InputError("LabelBySteadyDistances: " + std::to_string(known.size()) + " markers for a shape of " +
                     std::to_string(shape.num_markers));
  }
  const std::string problem = options.Validate();
  if (!problem.empty()) throw InputError("any-pose labeling: " + problem);
  return SteadySearch(known, points, shape, options).Run();
}

}  // namespace mocap::recon
