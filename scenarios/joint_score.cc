#include "scenarios/joint_score.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace mocap::scenarios {
namespace {

constexpr double kDeg = 180.0 / M_PI;

Eigen::Quaterniond HingeRotation(const mjModel* model, int joint, double angle) {
  const Eigen::Vector3d axis(model->jnt_axis[3 * joint], model->jnt_axis[3 * joint + 1],
                             model->jnt_axis[3 * joint + 2]);
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis.normalized()));
}

double WrapAngle(double a) { return std::remainder(a, 2 * M_PI); }

// A joint's name for reports: two hinges are one joint (ankle_flex_l + ankle_inv_l: ankle_l).
std::string JointName(const ik::Segment& s) {
  if (s.kind != ik::JointKind::kTwoHinges) return s.joint;
  const size_t cut = s.joint.find('_');
  return s.joint.substr(0, cut) + s.joint.substr(s.joint.rfind('_'));
}

}  // namespace

ik::Pose TruePose(const mjModel* model, const ik::Figure& figure, const double* qpos,
                  const std::string& prefix) {
  ik::Pose pose = figure.ZeroPose();
  for (size_t s = 0; s < figure.segments.size(); ++s) {
    const ik::Segment& seg = figure.segments[s];
    const int body = mj_name2id(model, mjOBJ_BODY, (prefix + seg.name).c_str());
    if (body < 0)
      throw InputError("twin model has no body '" + prefix + seg.name + "' of the figure");
    const mjtNum* bq = model->body_quat + 4 * body;
    Eigen::Quaterniond rotation(bq[0], bq[1], bq[2], bq[3]);
    for (const std::string& name : {seg.joint, seg.joint2}) {
      if (name.empty()) continue;
      const int joint = mj_name2id(model, mjOBJ_JOINT, (prefix + name).c_str());
      if (joint < 0)
        throw InputError("twin model has no joint '" + prefix + name + "' of the figure");
      const double* q = qpos + model->jnt_qposadr[joint];
      switch (model->jnt_type[joint]) {
        case mjJNT_FREE:
          pose.root_position = Eigen::Vector3d(q[0], q[1], q[2]);
          rotation = rotation * Eigen::Quaterniond(q[3], q[4], q[5], q[6]).normalized();
          break;
        case mjJNT_BALL:
          rotation = rotation * Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
          break;
        case mjJNT_HINGE:
          rotation = rotation * HingeRotation(model, joint, q[0]);
          break;
        default:
          throw InputError("twin joint '" + name + "' is a slide; the figure has none");
      }
    }
    pose.rotation[s] = rotation;
  }
  return pose;
}

JointScorer::JointScorer(const mjModel* model, const ik::Figure& figure, std::string prefix)
    : model_(model),
      figure_(figure),
      prefix_(std::move(prefix)),
      joint_sq_(figure.segments.size(), 0.0),
      dof_sq_(figure.num_dofs(), 0.0) {}

void JointScorer::Add(const double* true_qpos, const ik::IkResult& result,
                      const ik::MarkerFrame& frame) {
  const ik::Pose truth = TruePose(model_, figure_, true_qpos, prefix_);
  for (size_t s = 0; s < figure_.segments.size(); ++s) {
    const double angle =
        Eigen::AngleAxisd(truth.rotation[s].conjugate() * result.pose.rotation[s]).angle();
    joint_sq_[s] += angle * angle;
  }
  root_sq_ += (truth.root_position - result.pose.root_position).squaredNorm();
  const std::vector<double> a = truth.Dofs(figure_), b = result.pose.Dofs(figure_);
  for (size_t k = 0; k < a.size(); ++k) {
    const double d = k < 3 ? (b[k] - a[k]) : WrapAngle(b[k] - a[k]);
    dof_sq_[k] += d * d;
  }
  for (size_t m = 0; m < frame.position.size(); ++m) {
    if (frame.weight[m] < 1) continue;
    const double d = (result.placed.marker[m] - frame.position[m]).norm();
    marker_sq_ += d * d;
    if (d > marker_max_) {
      marker_max_ = d;
      worst_marker_ = static_cast<int>(m);
      worst_frame_ = frames_;
    }
    ++marker_count_;
  }
  held_ += result.held_joints;
  ++frames_;
}

JointMetrics JointScorer::Metrics() const {
  JointMetrics m;
  m.frames = frames_;
  if (frames_ == 0) return m;
  const double n = static_cast<double>(frames_);
  double sum = 0;
  m.rmse_deg_max = 0;
  for (size_t s = 0; s < figure_.segments.size(); ++s) {
    const double rmse = std::sqrt(joint_sq_[s] / n) * kDeg;
    m.per_joint_deg.emplace_back(s == 0 ? "root_orientation" : JointName(figure_.segments[s]),
                                 rmse);
    sum += rmse;
    if (rmse > m.rmse_deg_max) {
      m.rmse_deg_max = rmse;
      m.worst_joint = m.per_joint_deg.back().first;
    }
  }
  m.rmse_deg_mean = sum / static_cast<double>(figure_.segments.size());
  m.root_position_rmse_mm = std::sqrt(root_sq_ / n) * 1000;
  const std::vector<std::string> names = figure_.DofNames();
  for (size_t k = 0; k < names.size(); ++k)
    m.per_dof.emplace_back(names[k], std::sqrt(dof_sq_[k] / n) * (k < 3 ? 1000 : kDeg));
  if (marker_count_ > 0) {
    m.marker_rms_mm = std::sqrt(marker_sq_ / static_cast<double>(marker_count_)) * 1000;
    m.marker_max_mm = marker_max_ * 1000;
  }
  m.marker_samples = marker_count_;
  m.worst_marker = worst_marker_;
  m.worst_marker_frame = worst_frame_;
  m.held_joints = held_;
  return m;
}

JointMetrics JointScorer::Combine(const std::vector<JointMetrics>& subjects) {
  JointMetrics m;
  const JointMetrics* first = nullptr;
  double marker_sq = 0;
  for (const JointMetrics& s : subjects) {
    if (s.frames == 0) continue;
    if (!first) first = &s;
    m.frames += s.frames;
    m.held_joints += s.held_joints;
    if (s.marker_samples > 0) {
      marker_sq += s.marker_rms_mm * s.marker_rms_mm * static_cast<double>(s.marker_samples);
      m.marker_samples += s.marker_samples;
      if (!(s.marker_max_mm <= m.marker_max_mm)) {
        m.marker_max_mm = s.marker_max_mm;
        m.worst_marker = s.worst_marker;
        m.worst_marker_frame = s.worst_marker_frame;
      }
    }
  }
  if (!first) return m;
  // Squared RMSEs pooled by frames: each subject's sum of squares over its frames.
  auto pooled = [&](auto field, size_t i) {
    double sq = 0;
    for (const JointMetrics& s : subjects) {
      if (s.frames > 0)
        sq += (s.*field)[i].second * (s.*field)[i].second * static_cast<double>(s.frames);
    }
    return std::sqrt(sq / static_cast<double>(m.frames));
  };
  double sum = 0;
  m.rmse_deg_max = 0;
  for (size_t i = 0; i < first->per_joint_deg.size(); ++i) {
    m.per_joint_deg.emplace_back(first->per_joint_deg[i].first,
                                 pooled(&JointMetrics::per_joint_deg, i));
    sum += m.per_joint_deg.back().second;
    if (m.per_joint_deg.back().second > m.rmse_deg_max) {
      m.rmse_deg_max = m.per_joint_deg.back().second;
      m.worst_joint = m.per_joint_deg.back().first;
    }
  }
  m.rmse_deg_mean = sum / static_cast<double>(first->per_joint_deg.size());
  for (size_t i = 0; i < first->per_dof.size(); ++i)
    m.per_dof.emplace_back(first->per_dof[i].first, pooled(&JointMetrics::per_dof, i));
  double root_sq = 0;
  for (const JointMetrics& s : subjects) {
    if (s.frames > 0)
      root_sq += s.root_position_rmse_mm * s.root_position_rmse_mm * static_cast<double>(s.frames);
  }
  m.root_position_rmse_mm = std::sqrt(root_sq / static_cast<double>(m.frames));
  if (m.marker_samples > 0)
    m.marker_rms_mm = std::sqrt(marker_sq / static_cast<double>(m.marker_samples));
  return m;
}

}  // namespace mocap::scenarios
