#include "ik/figure_solver.h"

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace mocap::ik {
namespace {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

constexpr double kUnseenSpread = 1e4;  // a DOF no seen marker moves, per unit of noise

// Weighted point (or vector) pairs, solved for the rotation that best turns `local` into
// `world` (Kabsch). Centred: the translation is free and found too; anchored: the pairs are
// vectors from a known common point.
class RotationFit {
 public:
  void Add(const Vector3d& local, const Vector3d& world, double weight) {
    if (weight <= 0) return;
    local_.push_back(local);
    world_.push_back(world);
    weight_.push_back(weight);
  }
  int size() const { return static_cast<int>(weight_.size()); }
  // The rotation world_from_local; with `centred`, `translation` receives the local origin's
  // place in the world.
  Matrix3d Solve(bool centred, Vector3d* translation = nullptr) const {
    Vector3d local_mean = Vector3d::Zero(), world_mean = Vector3d::Zero();
    double total = 0;
    if (centred) {
      for (int i = 0; i < size(); ++i) {
        local_mean += weight_[i] * local_[i];
        world_mean += weight_[i] * world_[i];
        total += weight_[i];
      }
      local_mean /= total;
      world_mean /= total;
    }
    Matrix3d h = Matrix3d::Zero();
    for (int i = 0; i < size(); ++i)
      h += weight_[i] * (world_[i] - world_mean) * (local_[i] - local_mean).transpose();
    const Eigen::JacobiSVD<Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Matrix3d d = Matrix3d::Identity();
    d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
    const Matrix3d r = svd.matrixU() * d * svd.matrixV().transpose();
    if (translation != nullptr) *translation = world_mean - r * local_mean;
    return r;
  }

 private:
  std::vector<Vector3d> local_, world_;
  std::vector<double> weight_;
};

Quaterniond AxisRotation(const Vector3d& axis, double angle) {
  return Quaterniond(Eigen::AngleAxisd(angle, axis));
}

// A two-hinge rotation Rot(a1, first) Rot(a2, second) taken apart (a1 perpendicular to a2).
Eigen::Vector2d TwoHingeAngles(const Segment& s, const Quaterniond& rotation) {
  const Vector3d v = rotation * s.axis2;
  const Vector3d across = v - v.dot(s.axis) * s.axis;
  const double first = std::atan2(s.axis.dot(s.axis2.cross(across)), s.axis2.dot(across));
  const double second = TwistAngle(AxisRotation(s.axis, -first) * rotation, s.axis2);
  return {first, second};
}

Quaterniond Normalized(const Matrix3d& r) { return Quaterniond(r).normalized(); }

// Each segment's first DOF in the pose's DOF vector.
std::vector<int> FirstDofs(const Figure& figure) {
  std::vector<int> first(figure.segments.size());
  for (size_t i = 0, k = 0; i < figure.segments.size(); ++i) {
    first[i] = static_cast<int>(k);
    k += static_cast<size_t>(figure.segments[i].dofs());
  }
  return first;
}

// How marker m's place (in `w`, the figure placed) moves with each DOF: 3 x num_dofs. Every
// joint from the marker's segment up to the root moves it.
Eigen::Matrix3Xd MarkerJacobian(const Figure& figure, const std::vector<int>& first_dof,
                                const PoseInWorld& w, int m) {
  Eigen::Matrix3Xd jac = Eigen::Matrix3Xd::Zero(3, figure.num_dofs());
  const Vector3d x = w.marker[m];
  for (int s = figure.markers[m].segment; s >= 0; s = figure.segments[s].parent) {
    const Segment& seg = figure.segments[s];
    const int k = first_dof[s];
    const Vector3d arm = x - w.joint_centre[s];
    switch (seg.kind) {
      case JointKind::kFree:
        jac.block<3, 3>(0, k) = Matrix3d::Identity();
        for (int a = 0; a < 3; ++a) jac.col(k + 3 + a) = Vector3d::Unit(a).cross(arm);
        break;
      case JointKind::kBall:
        for (int a = 0; a < 3; ++a) jac.col(k + a) = (w.rotation[s] * Vector3d::Unit(a)).cross(arm);
        break;
      case JointKind::kHinge:
        jac.col(k) = (w.rotation[s] * seg.axis).cross(arm);
        break;
      case JointKind::kTwoHinges:
        jac.col(k) = (w.rotation[seg.parent] * seg.axis).cross(arm);
        jac.col(k + 1) = (w.rotation[s] * seg.axis2).cross(arm);
        break;
    }
  }
  return jac;
}

// How far `rotation` is turned from `target` in the segment's DOF (radians; the tangent the
// refinement steps in): a ball's rotation vector in its frame, a hinge's angle or angles.
Eigen::VectorXd RotationOffset(const Segment& seg, const Quaterniond& rotation,
                               const Quaterniond& target) {
  const auto wrapped = [](double a) { return std::remainder(a, 2 * M_PI); };
  switch (seg.kind) {
    case JointKind::kHinge:
      return Eigen::VectorXd::Constant(
          1, wrapped(TwistAngle(rotation, seg.axis) - TwistAngle(target, seg.axis)));
    case JointKind::kTwoHinges: {
      const Eigen::Vector2d a = TwoHingeAngles(seg, rotation) - TwoHingeAngles(seg, target);
      return Eigen::Vector2d(wrapped(a[0]), wrapped(a[1]));
    }
    default: {
      const Eigen::AngleAxisd turn(target.conjugate() * rotation);
      return turn.angle() * turn.axis();
    }
  }
}

// The prior's pulls added to a normal matrix and its gradient (the root never).
void AddRotationPrior(const Figure& figure, const std::vector<int>& first_dof, const Pose& pose,
                      const RotationPrior& prior, Eigen::MatrixXd* normal,
                      Eigen::VectorXd* gradient) {
  for (size_t s = 1; s < figure.segments.size(); ++s) {
    const double w = prior.weight[s];
    if (!(w > 0)) continue;
    const Segment& seg = figure.segments[s];
    const int k = first_dof[s], d = seg.dofs();
    normal->block(k, k, d, d) += w * Eigen::MatrixXd::Identity(d, d);
    if (gradient != nullptr)
      gradient->segment(k, d) +=
          w * RotationOffset(seg, pose.rotation[s], prior.target.rotation[s]);
  }
}

}  // namespace

const OptionTable<IkOptions>& IkOptionKeys() {
  static const OptionTable<IkOptions> kKeys = {
      {"refine", &IkOptions::refine},
      {"refine_only_when_needed", &IkOptions::refine_only_when_needed},
      {"filled_weight", &IkOptions::filled_weight, Closed(0, 1)},
  };
  return kKeys;
}

std::string IkOptions::Validate() const {
  if (const std::string r = CheckRanges(IkOptionKeys(), *this); !r.empty()) return r;
  if (!(prior_weight > 0 && prior_weight <= 1)) return "prior_weight must be in (0, 1]";
  if (max_iterations < 1 || max_iterations > 100) return "max_iterations must be 1 to 100";
  if (!(step_tolerance > 0)) return "step_tolerance must be positive";
  if (!(refine_residual_m > 0)) return "refine_residual_m must be positive";
  return "";
}

FigureSolver::FigureSolver(Figure figure, const IkOptions& options)
    : figure_(std::move(figure)), options_(options) {
  if (const std::string why = options_.Validate(); !why.empty())
    throw InputError("ik options: " + why);
  const int n = static_cast<int>(figure_.segments.size());
  markers_on_.assign(n, {});
  for (size_t m = 0; m < figure_.markers.size(); ++m)
    markers_on_[figure_.markers[m].segment].push_back(static_cast<int>(m));
  auto cannot = [&](int segment, const std::string& why) {
    const Segment& s = figure_.segments[segment];
    throw InputError("marker set '" + figure_.marker_set + "' cannot determine joint " + s.joint +
                     ": " + why);
  };
  std::vector<int> children_count(n, 0);
  for (const Segment& s : figure_.segments) {
    if (s.parent >= 0) ++children_count[s.parent];
  }
  // A branch with no marker anywhere on it is not worn (a lower-body marker set leaves the
  // chest, head and arms): it is not solved and holds the zero pose. Parents come first, so
  // walking back up marks every segment a marker's segment hangs from.
  worn_.assign(n, 0);
  for (const FigureMarker& m : figure_.markers) {
    for (int s = m.segment; s >= 0 && !worn_[s]; s = figure_.segments[s].parent) worn_[s] = 1;
  }
  for (int i = 0; i < n; ++i) {
    const Segment& s = figure_.segments[i];
    if (!worn_[i] && s.kind != JointKind::kFree) continue;
    if (s.kind == JointKind::kFree) {
      if (markers_on_[i].size() < 3)
        cannot(i, "'" + s.name + "' has " + std::to_string(markers_on_[i].size()) +
                      " markers, needs 3");
      trunk_.push_back(i);
    } else if (s.kind == JointKind::kBall) {
      // A ball joint either starts a limb (its only child a hinge) or is a trunk joint whose
      // segment carries two or more markers of its own (with the joint centre, three points).
      int child = -1;
      for (int c = 0; c < n; ++c) {
        if (figure_.segments[c].parent == i && figure_.segments[c].kind == JointKind::kHinge)
          child = c;
      }
      if (child >= 0 && children_count[i] == 1) {
        int end = -1;
        for (int c = 0; c < n; ++c) {
          if (figure_.segments[c].parent == child) end = c;
        }
        if (end < 0)
          cannot(child, "'" + figure_.segments[child].name +
                            "' ends the limb; a limb needs an end segment");
        if (markers_on_[i].empty()) cannot(i, "no marker on '" + s.name + "'");
        if (markers_on_[child].empty())
          cannot(child, "no marker on '" + figure_.segments[child].name + "'");
        const size_t need = figure_.segments[end].kind == JointKind::kTwoHinges ? 2 : 1;
        if (markers_on_[end].size() < need) {
          cannot(end, "'" + figure_.segments[end].name + "' has " +
                          std::to_string(markers_on_[end].size()) + " markers, needs " +
                          std::to_string(need));
        }
        // The middle segment's attitude: its own markers, the upper segment's (on the hinge
        // axis) and the end's must give three points.
        if (markers_on_[child].size() + markers_on_[i].size() + markers_on_[end].size() < 3) {
          cannot(child, "too few markers around '" + figure_.segments[child].name + "'");
        }
        limbs_.push_back({i, child, end});
      } else {
        if (markers_on_[i].size() < 2) {
          cannot(i, "'" + s.name + "' has " + std::to_string(markers_on_[i].size()) +
                        " markers, needs 2");
        }
        trunk_.push_back(i);
      }
    }
  }
  // Every segment must be solved by one rule.
  std::vector<int> covered(n, 0);
  for (int t : trunk_) covered[t] = 1;
  for (const Limb& l : limbs_) covered[l.upper] = covered[l.middle] = covered[l.end] = 1;
  for (int i = 0; i < n; ++i) {
    if (!covered[i] && worn_[i])
      cannot(i, "'" + figure_.segments[i].name + "' is neither a trunk segment nor part of a limb");
  }
  Reset();
}

void FigureSolver::Reset() { prior_ = figure_.ZeroPose(); }

std::vector<std::string> FigureSolver::UnwornSegments() const {
  std::vector<std::string> out;
  for (size_t i = 0; i < worn_.size(); ++i) {
    if (!worn_[i]) out.push_back(figure_.segments[i].name);
  }
  return out;
}

void FigureSolver::ClampToLimits(int segment, Quaterniond* rotation) const {
  const Segment& s = figure_.segments[segment];
  switch (s.kind) {
    case JointKind::kFree:
      break;
    case JointKind::kBall: {
      Eigen::AngleAxisd aa(*rotation);
      if (aa.angle() > s.upper) *rotation = Quaterniond(Eigen::AngleAxisd(s.upper, aa.axis()));
      break;
    }
    case JointKind::kHinge:
      *rotation = AxisRotation(s.axis, std::clamp(TwistAngle(*rotation, s.axis), s.lower, s.upper));
      break;
    case JointKind::kTwoHinges: {
      const Eigen::Vector2d a = TwoHingeAngles(s, *rotation);
      *rotation = AxisRotation(s.axis, std::clamp(a[0], s.lower, s.upper)) *
                  AxisRotation(s.axis2, std::clamp(a[1], s.lower2, s.upper2));
      break;
    }
  }
}

void FigureSolver::SolveTrunkSegment(int segment, const MarkerFrame& frame, PoseInWorld* world,
                                     Pose* pose, int* held) const {
  const Segment& s = figure_.segments[segment];
  RotationFit fit;
  for (int m : markers_on_[segment])
    fit.Add(figure_.markers[m].offset, frame.position[m], frame.weight[m]);
  const bool root = s.parent < 0;
  Vector3d origin;
  if (!root) {
    origin = world->joint_centre[s.parent] + world->rotation[s.parent] * s.offset;
    fit.Add(Vector3d::Zero(), origin, 1.0);  // the joint centre holds it to its parent
  }
  if (fit.size() < 3) {
    ++*held;
    pose->rotation[segment] = prior_.rotation[segment];
    if (root) {
      // Keep the attitude; move with whatever marker is left.
      Vector3d shift = Vector3d::Zero();
      double total = 0;
      for (int m : markers_on_[segment]) {
        if (frame.weight[m] <= 0) continue;
        shift += frame.weight[m] *
                 (frame.position[m] -
                  (prior_.root_position + prior_.rotation[segment] * figure_.markers[m].offset));
        total += frame.weight[m];
      }
      pose->root_position =
          prior_.root_position + (total > 0 ? Vector3d(shift / total) : Vector3d::Zero());
    }
  } else {
    Vector3d translation;
    const Matrix3d r = fit.Solve(/*centred=*/true, &translation);
    if (root) {
      pose->rotation[segment] = Normalized(r);
      pose->root_position = translation;
    } else {
      Quaterniond local = world->rotation[s.parent].conjugate() * Normalized(r);
      ClampToLimits(segment, &local);
      pose->rotation[segment] = local;
    }
  }
  if (root) {
    world->rotation[segment] = pose->rotation[segment];
    world->joint_centre[segment] = pose->root_position;
  } else {
    world->rotation[segment] = world->rotation[s.parent] * pose->rotation[segment];
    world->joint_centre[segment] = origin;
  }
}

void FigureSolver::SolveLimb(const Limb& limb, const MarkerFrame& frame, PoseInWorld* world,
                             Pose* pose, int* held) const {
  const Segment& up = figure_.segments[limb.upper];
  const Segment& mid = figure_.segments[limb.middle];
  const Segment& end = figure_.segments[limb.end];
  const Quaterniond parent_rotation = world->rotation[up.parent];
  const Vector3d proximal = world->joint_centre[up.parent] + parent_rotation * up.offset;

  // 1. The middle segment's attitude and origin.
  const Quaterniond hinge_prior = prior_.rotation[limb.middle];
  RotationFit middle_fit;
  for (int m : markers_on_[limb.middle])
    middle_fit.Add(figure_.markers[m].offset, frame.position[m], frame.weight[m]);
  for (int m : markers_on_[limb.upper]) {
    middle_fit.Add(hinge_prior.conjugate() * (figure_.markers[m].offset - mid.offset),
                   frame.position[m], frame.weight[m]);
  }
  middle_fit.Add(hinge_prior.conjugate() * (-mid.offset), proximal, options_.prior_weight);
  for (int m : markers_on_[limb.end]) {
    middle_fit.Add(end.offset + prior_.rotation[limb.end] * figure_.markers[m].offset,
                   frame.position[m], options_.prior_weight * frame.weight[m]);
  }
  // Enough only with two measured points besides the low-weight prior ones.
  int strong = 0;
  for (int m : markers_on_[limb.middle]) strong += frame.weight[m] > 0;
  for (int m : markers_on_[limb.upper]) strong += frame.weight[m] > 0;
  if (strong < 2) {
    *held += 3;
    for (int s : {limb.upper, limb.middle, limb.end}) pose->rotation[s] = prior_.rotation[s];
  } else {
    Vector3d middle_origin;
    const Matrix3d middle_world = middle_fit.Solve(/*centred=*/true, &middle_origin);

    // 2. The upper segment: from the proximal joint centre to the hinge's centre, the hinge's
    // axis, and its own markers.
    RotationFit upper_fit;
    const double length = mid.offset.norm();
    upper_fit.Add(mid.offset, middle_origin - proximal, 1.0);
    upper_fit.Add(mid.axis * length, middle_world * mid.axis * length, 1.0);
    for (int m : markers_on_[limb.upper])
      upper_fit.Add(figure_.markers[m].offset, frame.position[m] - proximal, frame.weight[m]);
    Quaterniond upper_local =
        parent_rotation.conjugate() * Normalized(upper_fit.Solve(/*centred=*/false));
    ClampToLimits(limb.upper, &upper_local);
    pose->rotation[limb.upper] = upper_local;
    const Quaterniond upper_world = parent_rotation * upper_local;
    Quaterniond hinge = upper_world.conjugate() * Normalized(middle_world);
    ClampToLimits(limb.middle, &hinge);
    pose->rotation[limb.middle] = hinge;

    // 3. The end's angles, in the middle segment's frame.
    const Quaterniond middle_rotation = upper_world * hinge;
    const Vector3d end_origin = proximal + upper_world * mid.offset + middle_rotation * end.offset;
    Quaterniond end_rotation = prior_.rotation[limb.end];
    if (end.kind == JointKind::kHinge) {
      double across = 0, along = 0;
      int used = 0;
      for (int m : markers_on_[limb.end]) {
        if (frame.weight[m] <= 0) continue;
        Vector3d l = figure_.markers[m].offset,
                 r = middle_rotation.conjugate() * (frame.position[m] - end_origin);
        l -= l.dot(end.axis) * end.axis;
        r -= r.dot(end.axis) * end.axis;
        across += frame.weight[m] * end.axis.dot(l.cross(r));
        along += frame.weight[m] * l.dot(r);
        ++used;
      }
      if (used > 0) {
        end_rotation = AxisRotation(end.axis, std::atan2(across, along));
      } else {
        ++*held;
      }
    } else {
      RotationFit end_fit;
      for (int m : markers_on_[limb.end]) {
        end_fit.Add(figure_.markers[m].offset,
                    middle_rotation.conjugate() * (frame.position[m] - end_origin),
                    frame.weight[m]);
      }
      if (end_fit.size() >= 2) {
        end_rotation = Normalized(end_fit.Solve(/*centred=*/false));
      } else {
        ++*held;
      }
    }
    ClampToLimits(limb.end, &end_rotation);
    pose->rotation[limb.end] = end_rotation;
  }
  for (int s : {limb.upper, limb.middle, limb.end}) {
    const Segment& seg = figure_.segments[s];
    world->rotation[s] = world->rotation[seg.parent] * pose->rotation[s];
    world->joint_centre[s] =
        world->joint_centre[seg.parent] + world->rotation[seg.parent] * seg.offset;
  }
}

Pose FigureSolver::SolveClosedForm(const MarkerFrame& frame, int* held_joints) const {
  MOCAP_CHECK(frame.position.size() == figure_.markers.size() &&
              frame.weight.size() == figure_.markers.size());
  Pose pose = prior_;
  PoseInWorld world;
  const size_t n = figure_.segments.size();
  world.rotation.assign(n, Quaterniond::Identity());
  world.joint_centre.assign(n, Vector3d::Zero());
  int held = 0;
  // The trunk first (parents before children), then the limbs hanging from it.
  for (int t : trunk_) SolveTrunkSegment(t, frame, &world, &pose, &held);
  for (const Limb& limb : limbs_) SolveLimb(limb, frame, &world, &pose, &held);
  if (held_joints != nullptr) *held_joints = held;
  return pose;
}

Pose FigureSolver::Refine(const Pose& start, const MarkerFrame& frame, int* iterations,
                          const RotationPrior* prior) const {
  const int n_seg = static_cast<int>(figure_.segments.size());
  const int n = figure_.num_dofs();
  const std::vector<int> first_dof = FirstDofs(figure_);
  std::vector<int> used;
  for (size_t m = 0; m < figure_.markers.size(); ++m) {
    if (frame.weight[m] > 0) used.push_back(static_cast<int>(m));
  }
  Pose pose = start;
  int it = 0;
  Eigen::MatrixXd jac(3 * used.size(), n);
  Eigen::VectorXd res(3 * used.size());
  for (; it < options_.max_iterations; ++it) {
    const PoseInWorld w = figure_.Place(pose);
    jac.setZero();
    for (size_t u = 0; u < used.size(); ++u) {
      const int m = used[u];
      const double sw = std::sqrt(frame.weight[m]);
      res.segment<3>(3 * u) = sw * (w.marker[m] - frame.position[m]);
      jac.middleRows<3>(3 * u) = sw * MarkerJacobian(figure_, first_dof, w, m);
    }
    Eigen::MatrixXd normal = jac.transpose() * jac;
    Eigen::VectorXd gradient = jac.transpose() * res;
    if (prior != nullptr) AddRotationPrior(figure_, first_dof, pose, *prior, &normal, &gradient);
    for (int i = 0; i < n; ++i)
      normal(i, i) += 1e-6 * normal(i, i) + 1e-9;  // DOF no marker moves stays
    const Eigen::VectorXd step = -normal.ldlt().solve(gradient);
    for (int s = 0; s < n_seg; ++s) {
      const Segment& seg = figure_.segments[s];
      const int k = first_dof[s];
      Quaterniond& q = pose.rotation[s];
      switch (seg.kind) {
        case JointKind::kFree: {
          pose.root_position += step.segment<3>(k);
          const Vector3d turn = step.segment<3>(k + 3);
          if (turn.norm() > 0)
            q = Quaterniond(Eigen::AngleAxisd(turn.norm(), turn.normalized())) * q;
          break;
        }
        case JointKind::kBall: {
          const Vector3d turn = step.segment<3>(k);
          if (turn.norm() > 0)
            q = q * Quaterniond(Eigen::AngleAxisd(turn.norm(), turn.normalized()));
          break;
        }
        case JointKind::kHinge:
          q = AxisRotation(seg.axis, TwistAngle(q, seg.axis) + step[k]);
          break;
        case JointKind::kTwoHinges: {
          const Eigen::Vector2d a = TwoHingeAngles(seg, q);
          q = AxisRotation(seg.axis, a[0] + step[k]) * AxisRotation(seg.axis2, a[1] + step[k + 1]);
          break;
        }
      }
      q.normalize();
      ClampToLimits(s, &q);
    }
    if (step.lpNorm<Eigen::Infinity>() < options_.step_tolerance) {
      ++it;
      break;
    }
  }
  if (iterations != nullptr) *iterations = it;
  return pose;
}

IkResult FigureSolver::Solve(const MarkerFrame& frame) {
  IkResult result;
  result.pose = SolveClosedForm(frame, &result.held_joints);
  result.placed = figure_.Place(result.pose);
  bool refine = options_.refine;
  if (refine && options_.refine_only_when_needed) {
    // Every marker measured and every one where the figure puts it: nothing to refine.
    refine = false;
    for (size_t m = 0; m < figure_.markers.size() && !refine; ++m) {
      refine = frame.weight[m] < 1 ||
               (result.placed.marker[m] - frame.position[m]).norm() > options_.refine_residual_m;
    }
  }
  if (refine) {
    result.pose = Refine(result.pose, frame, &result.iterations);
    result.placed = figure_.Place(result.pose);
  }
  double sum = 0;
  int count = 0;
  for (size_t m = 0; m < figure_.markers.size(); ++m) {
    if (frame.weight[m] <= 0) continue;
    const double d = (result.placed.marker[m] - frame.position[m]).norm();
    sum += d * d;
    ++count;
    result.marker_max_m = std::max(result.marker_max_m, d);
  }
  result.marker_rms_m = count > 0 ? std::sqrt(sum / count) : 0;
  prior_ = result.pose;
  return result;
}

PoseSpread SpreadOfPose(const Figure& figure, const Pose& pose, const MarkerFrame& frame,
                        const RotationPrior* prior) {
  const std::vector<int> first_dof = FirstDofs(figure);
  const PoseInWorld w = figure.Place(pose);
  const int n = figure.num_dofs();
  std::vector<Eigen::Matrix3Xd> jac;
  for (size_t m = 0; m < figure.markers.size(); ++m)
    jac.push_back(MarkerJacobian(figure, first_dof, w, static_cast<int>(m)));
  Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(n, n);
  for (size_t m = 0; m < figure.markers.size(); ++m) {
    if (frame.weight[m] > 0) normal += frame.weight[m] * jac[m].transpose() * jac[m];
  }
  if (prior != nullptr) AddRotationPrior(figure, first_dof, pose, *prior, &normal, nullptr);
  // A DOF no seen marker moves: a spread of kUnseenSpread radians (or metres) a unit of noise.
  for (int i = 0; i < n; ++i) normal(i, i) += 1 / (kUnseenSpread * kUnseenSpread);
  const Eigen::MatrixXd covariance = normal.ldlt().solve(Eigen::MatrixXd::Identity(n, n));
  PoseSpread spread;
  for (size_t m = 0; m < figure.markers.size(); ++m)
    spread.marker.push_back(std::sqrt((jac[m] * covariance * jac[m].transpose()).trace()));
  for (size_t s = 0; s < figure.segments.size(); ++s) {
    const int d = figure.segments[s].dofs(), k = first_dof[s] + (s == 0 ? 3 : 0);
    const int turns = s == 0 ? 3 : d;  // the root's position is not a rotation
    spread.rotation.push_back(std::sqrt(covariance.diagonal().segment(k, turns).sum()));
  }
  return spread;
}

std::vector<double> PlacementSpread(const Figure& figure, const Pose& pose,
                                    const MarkerFrame& frame) {
  return SpreadOfPose(figure, pose, frame).marker;
}

}  // namespace mocap::ik
