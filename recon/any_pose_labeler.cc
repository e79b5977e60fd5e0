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
#include "recon/any_pose_search.h"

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
constexpr double kSameRadiusM = 0.002;   // pivots this close in radius are the same joint
constexpr double kLearnerSteadySpreadM = 0.003;
// A twin pair's direction in a cluster's frame is learned where it kept within acos of this of
// its mean in every frame (45 degrees); a labeling turns it against that where it leaves the
// cone it kept to by more than the slack (in cosine: about 20 degrees more at the cone's edge).
constexpr double kPairDirectionLeastCos = 0.7;
constexpr double kPairDirectionSlackCos = 0.25;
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

void SubjectShapeLearner::Add(const std::vector<Eigen::Vector3d>& positions,
                              const std::vector<uint8_t>& measured) {
  MOCAP_CHECK(static_cast<int>(positions.size()) == num_markers_ &&
              measured.size() == positions.size());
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

void PairDistances::Add(const std::vector<Eigen::Vector3d>& positions,
                        const std::vector<uint8_t>& measured) {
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

void PairDistances::MeanAndSpread(double min_count, Eigen::MatrixXd* mean,
                                  Eigen::MatrixXd* spread) const {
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
std::vector<SubjectShape::Cluster> LearnClusterShapes(
    const std::vector<LearnedFrame>& frames, const std::vector<std::vector<int>>& clusters) {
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
        e += std::pow(RotationAngleRad(mean.transpose() * pose[a][f].r.transpose() * pose[b][f].r),
                      2);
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
std::optional<SubjectShape::Pivot> FitPivot(const std::vector<Eigen::Vector3d>& path,
                                            double cluster_radius) {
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
    alg += std::pow(
        p.squaredNorm() - Eigen::Vector4d(2 * p.x(), 2 * p.y(), 2 * p.z(), 1.0).dot(sol), 2);
  }
  const double rms = std::sqrt(geo / path.size());
  // Least squares covariance of the centre: sigma^2 (A^T A)^-1. Successive frames are not
  // independent, so the frames are counted as if only every tenth were.
  const double floor_alg = 2 * r * kPivotNoiseM;
  const double sigma2 =
      std::max(alg / std::max<double>(1, path.size() - 4), floor_alg * floor_alg) * 10;
  const Eigen::Matrix4d cov = sigma2 * ata.inverse();
  const double centre_std =
      std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov.topLeftCorner<3, 3>())
                    .eigenvalues()
                    .maxCoeff());
  if (rms > kMaxPivotRmsM || centre_std > kMaxPivotCentreStdM || r > kMaxPivotRadiusM)
    return std::nullopt;
  // A joint that a marker hangs from lies on the segment it hangs from, near that segment's
  // markers (the hip within the pelvis's, the shoulder at the chest's edge). A centre far
  // outside the cluster is a sphere through a nearly flat path seen from a segment that moved a
  // little against the right one: the knee's arc from the chest, bending a few degrees on the
  // pelvis while walking, fits a sphere 0.5 m from the chest, 3 cm wider. (A marker that kept
  // still against the cluster has a pivot of no radius, its own place, wherever that is.)
  if (r > kMaxStillPivotRadiusM && centre.norm() > kMaxPivotReach * cluster_radius)
    return std::nullopt;
  SubjectShape::Pivot pivot;
  pivot.centre = centre;
  pivot.radius = r;
  pivot.rms = rms;
  return pivot;
}

// Pivots: each marker outside a cluster whose path in the cluster's frame fits a sphere.
void LearnPivots(const std::vector<LearnedFrame>& frames,
                 const std::vector<std::vector<Pose>>& pose, SubjectShape* s) {
  const int nc = static_cast<int>(s->clusters.size());
  for (int c = 0; c < nc; ++c) {
    double cluster_radius = 0;
    for (const Eigen::Vector3d& p : s->clusters[c].shape)
      cluster_radius = std::max(cluster_radius, p.norm());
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
    return a != b && s->distance_mean(a, b) > 0 &&
           s->distance_spread(a, b) <= kLearnerSteadySpreadM;
  };
  std::vector<double> nearest(n, 1e9);
  for (const SubjectShape::Pivot& p : s->pivots)
    nearest[p.marker] = std::min(nearest[p.marker], p.radius);
  // Pivots as near as the nearest (clusters that moved as one): the one whose centre is nearest
  // its cluster, where a joint centre lies.
  std::vector<double> closest(n, 1e9);
  for (const SubjectShape::Pivot& p : s->pivots) {
    if (p.radius <= nearest[p.marker] + kSameRadiusM)
      closest[p.marker] = std::min(closest[p.marker], p.centre.norm());
  }
  std::vector<SubjectShape::Pivot> kept;
  std::vector<uint8_t> has(n, 0);
  for (const SubjectShape::Pivot& p : s->pivots) {
    if (p.radius > nearest[p.marker] + kSameRadiusM || p.centre.norm() > closest[p.marker] ||
        has[p.marker])
      continue;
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
void LearnHandedness(const std::vector<LearnedFrame>& frames,
                     const std::vector<std::vector<Pose>>& pose, SubjectShape* s) {
  const int n = s->num_markers;
  auto twins_from = [&](int c, int a, int b) {
    return SteadyPair(*s, c, a) && SteadyPair(*s, c, b) &&
           std::abs(s->distance_mean(c, a) - s->distance_mean(c, b)) <= kTwinDistanceM;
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
          if (!pose[pv.cluster][f].valid || !fr.measured[p] || !fr.measured[a] || !fr.measured[b])
            continue;
          const Eigen::Vector3d centre = pose[pv.cluster][f].r * pv.centre + pose[pv.cluster][f].t;
          Eigen::Matrix3d m3;
          m3 << fr.position[a] - fr.position[p], fr.position[b] - fr.position[p],
              centre - fr.position[p];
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
void LearnPairDirections(const std::vector<LearnedFrame>& frames,
                         const std::vector<std::vector<Pose>>& pose, SubjectShape* s) {
  const int n = s->num_markers, nc = static_cast<int>(s->clusters.size());
  std::vector<int> cluster_of(n, -1);
  for (int c = 0; c < nc; ++c) {
    for (int m : s->clusters[c].markers) cluster_of[m] = c;
  }
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      if (!SteadyPair(*s, a, b) ||
          (cluster_of[a] >= 0 && cluster_of[b] >= 0 && cluster_of[a] != cluster_of[b]))
        continue;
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
          seen.push_back(
              (pose[c][f].r.transpose() * (frames[f].position[a] - frames[f].position[b]))
                  .normalized());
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

std::optional<AnyPoseMatch> LabelAnyPose(const std::vector<Eigen::Vector3d>& points,
                                         const SubjectShape& shape, const AnyPoseOptions& options) {
  const std::string problem = options.Validate();
  if (!problem.empty()) throw InputError("any-pose labeler: " + problem);
  if (shape.num_markers == 0 || static_cast<int>(points.size()) < options.min_matched)
    return std::nullopt;
  return AnyPoseSearch(points, shape, options).Run();
}

namespace {

// Depth-first search of LabelBySteadyDistances: marker by marker, unlabeled or given a point
// every steady distance to what is labeled so far allows.
class SteadySearch {
 public:
  SteadySearch(const std::vector<std::optional<Eigen::Vector3d>>& known,
               const std::vector<Eigen::Vector3d>& points, const SubjectShape& shape,
               const AnyPoseOptions& options)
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
  static constexpr int kMaxNodes =
      20000;  // a search this large is a crowd of ghosts: give up (~5 ms)

  bool Steady(int a, int b) const {
    return shape_.distance_mean(a, b) >= 0 &&
           shape_.distance_spread(a, b) <= options_.max_steady_spread_m;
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
      for (size_t k = 0; k < known_.size() && !held; ++k)
        held = known_[k] && Steady(lost_[i], static_cast<int>(k));
      for (size_t j = 0; j < lost_.size() && !held; ++j)
        held = j != i && choice_[j] >= 0 && Steady(lost_[i], lost_[j]);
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
      const std::optional<Eigen::Vector3d> a =
          labels[pd.a] >= 0 ? points_[labels[pd.a]] : known_[pd.a];
      const std::optional<Eigen::Vector3d> b =
          labels[pd.b] >= 0 ? points_[labels[pd.b]] : known_[pd.b];
      if (!a || !b || (*a - *b).norm() < 1e-9) continue;
      const double cosine =
          (rotation_[pd.cluster]->transpose() * (*a - *b)).normalized().dot(pd.direction);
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
        if (!known_[k] || shape_.distance_mean(m, k) < 0 ||
            Steady(static_cast<int>(m), static_cast<int>(k)))
          continue;
        const double spread = std::hypot(shape_.distance_spread(m, k), options_.noise_floor_m);
        cost += std::pow(
            ((points_[labels[m]] - *known_[k]).norm() - shape_.distance_mean(m, k)) / spread, 2);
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
        if (choice_[j] >= 0 && Steady(m, lost_[j]))
          ok = Holds(m, lost_[j], (points_[p] - points_[choice_[j]]).norm());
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
  std::vector<int> lost_;                     // markers sought
  std::vector<std::vector<int>> candidates_;  // (lost_) points each may take
  std::vector<int> choice_;                   // (lost_) point or -1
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
  std::vector<Leaf> leaves_;  // the largest, best turned labelings found
  std::vector<std::optional<Eigen::Matrix3d>>
      rotation_;  // (clusters) world_from_cluster, where fitted
  int best_count_ = 0;
  int best_against_ = 0;  // twin pairs they turn against their direction
  int nodes_ = 0;
  bool aborted_ = false;
};

}  // namespace

std::vector<int> LabelBySteadyDistances(const std::vector<std::optional<Eigen::Vector3d>>& known,
                                        const std::vector<Eigen::Vector3d>& points,
                                        const SubjectShape& shape, const AnyPoseOptions& options) {
  if (static_cast<int>(known.size()) != shape.num_markers) {
    throw InputError("LabelBySteadyDistances: " + std::to_string(known.size()) +
                     " markers for a shape of " + std::to_string(shape.num_markers));
  }
  const std::string problem = options.Validate();
  if (!problem.empty()) throw InputError("any-pose labeling: " + problem);
  return SteadySearch(known, points, shape, options).Run();
}

}  // namespace mocap::recon
