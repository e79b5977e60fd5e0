#include "recon/calibration.h"

#include <ceres/ceres.h>
#include <ceres/manifold.h>
#include <ceres/product_manifold.h>
#include <ceres/sphere_manifold.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <optional>
#include <sstream>

#include "core/error.h"
#include "core/number_text.h"
#include "recon/calibration_residuals.h"
#include "recon/lframe_fit.h"
#include "recon/triangulation.h"

namespace mocap::recon {
namespace {

using WandPixels = std::array<Eigen::Vector2d, 3>;
using LFramePixels = std::array<Eigen::Vector2d, 4>;

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  return v[mid];
}

// One frame's labeled wand images, per camera.
struct WandFrame {
  int64_t frame_id = 0;
  std::vector<std::optional<WandPixels>> cameras;
  int num_views() const {
    return static_cast<int>(
        std::count_if(cameras.begin(), cameras.end(), [](const auto& c) { return c.has_value(); }));
  }
};

// The solver's state of one camera.
struct CameraState {
  bool active = false;  // still a candidate
  bool posed = false;   // has a pose estimate
  std::vector<double> intrinsics;
  double rotation[4] = {1, 0, 0, 0};  // w, x, y, z
  double translation[3] = {0, 0, 0};

  void SetPose(const Rigid3d& cam_from_world) {
    const Eigen::Quaterniond q = cam_from_world.rotation.normalized();
    rotation[0] = q.w();
    rotation[1] = q.x();
    rotation[2] = q.y();
    rotation[3] = q.z();
    for (int k = 0; k < 3; ++k) translation[k] = cam_from_world.translation[k];
  }
  Rigid3d Pose() const {
    Rigid3d t;
    t.rotation =
        Eigen::Quaterniond(rotation[0], rotation[1], rotation[2], rotation[3]).normalized();
    t.translation = Eigen::Vector3d(translation[0], translation[1], translation[2]);
    return t;
  }
};

class Calibrator {
 public:
  Calibrator(const CalibrationInput& input, const CalibrationOptions& options)
      : in_(input), opt_(options), n_(static_cast<int>(input.initial.cameras.size())) {}

  CalibrationResult Run();

 private:
  RigCamera AsRigCamera(int c) const {
    RigCamera cam = in_.initial.cameras[c];
    cam.intrinsics.params = state_[c].intrinsics;
    cam.cam_from_world = state_[c].Pose();
    return cam;
  }
  void Fail(int c, const std::string& why) {
    state_[c].active = false;
    report_.cameras[c].calibrated = false;
    report_.cameras[c].problem = why;
  }
  void LabelFrames();
  void InitializeFromPairs();
  std::optional<Rigid3d> RelativePose(int a, int b, int* inliers) const;
  void InitializeWandPoses();
  // One adjustment with a Huber loss of scale `huber_px`; returns the final cost.
  void Adjust(double huber_px);
  // Calls fn(wand frame, camera, marker, pixel error or -1) for every wand image of an active
  // camera in a frame that has a wand pose.
  template <typename Fn>
  void ForEachWandImage(Fn fn) const;
  // Drops what the solution cannot explain and solves again with the loss scaled to the noise
  // found (a robust sigma from the median residual), twice.
  void RefineRounds();
  void ScoreCameras();
  void AlignToLFrame();
  void MeasureWandLength();

  const CalibrationInput& in_;
  const CalibrationOptions& opt_;
  const int n_;
  std::vector<CameraState> state_;
  std::vector<WandFrame> wand_frames_;
  std::vector<std::vector<LFramePixels>> lframe_views_;  // per camera, each L-frame image
  int reference_ = -1;                                   // the camera that fixes the gauge
  // Per wand frame: pose block (W0 xyz, direction xyz) and whether it is in the adjustment.
  std::vector<std::array<double, 6>> wand_pose_;
  std::vector<bool> wand_ok_;
  // Observations rejected as outliers: (wand frame, camera, marker).
  std::vector<std::vector<std::array<bool, 3>>> rejected_;
  CalibrationResult report_;
};

void Calibrator::LabelFrames() {
  lframe_views_.assign(n_, {});
  for (const ObservationFrame& f : in_.frames) {
    if (static_cast<int>(f.cameras.size()) > n_) {
      throw InputError("frame " + std::to_string(f.frame_id) + ": points for " +
                       std::to_string(f.cameras.size()) + " cameras, but the rig has " +
                       std::to_string(n_));
    }
    WandFrame w;
    w.frame_id = f.frame_id;
    w.cameras.resize(n_);
    int lframe_views = 0;
    std::vector<std::optional<LFramePixels>> lf(n_);
    for (size_t c = 0; c < f.cameras.size(); ++c) {
      w.cameras[c] = LabelWand(f.cameras[c], in_.tools, opt_.wand_labels);
      if (!w.cameras[c]) {
        lf[c] = LabelLFrame(f.cameras[c], in_.tools);
        if (lf[c]) ++lframe_views;
      }
    }
    if (w.num_views() >= 2) wand_frames_.push_back(std::move(w));
    if (lframe_views >= 2) {
      ++report_.lframe_frames;
      for (int c = 0; c < n_; ++c) {
        if (lf[c]) lframe_views_[c].push_back(*lf[c]);
      }
    }
  }
  report_.wand_frames_found = static_cast<int>(wand_frames_.size());
  if (report_.wand_frames_found < opt_.min_wand_frames) {
    throw InputError("too few wand frames: the wand was seen by two or more cameras in " +
                     std::to_string(report_.wand_frames_found) + " of " +
                     std::to_string(in_.frames.size()) + " frames; calibration needs at least " +
                     std::to_string(opt_.min_wand_frames) +
                     " (wave the wand longer, through the whole volume)");
  }
  for (int c = 0; c < n_; ++c) {
    int seen = 0;
    for (const WandFrame& w : wand_frames_) seen += w.cameras[c].has_value();
    report_.cameras[c].wand_frames = seen;
    report_.cameras[c].saw_lframe = !lframe_views_[c].empty();
    if (seen == 0) {
      Fail(c, "never sees the wand");
    } else if (seen < opt_.min_camera_wand_frames) {
      Fail(c, "sees the wand in only " + std::to_string(seen) + " frames (needs " +
                  std::to_string(opt_.min_camera_wand_frames) + ")");
    }
  }
}

std::optional<Rigid3d> Calibrator::RelativePose(int a, int b, int* inliers) const {
  std::vector<cv::Point2d> pa, pb;
  std::vector<std::pair<int, int>> origin;  // (wand frame, marker) of each correspondence
  for (size_t f = 0; f < wand_frames_.size(); ++f) {
    const auto& wa = wand_frames_[f].cameras[a];
    const auto& wb = wand_frames_[f].cameras[b];
    if (!wa || !wb) continue;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector2d xa = CamFromImg(in_.initial.cameras[a].intrinsics, (*wa)[k]);
      const Eigen::Vector2d xb = CamFromImg(in_.initial.cameras[b].intrinsics, (*wb)[k]);
      pa.emplace_back(xa.x(), xa.y());
      pb.emplace_back(xb.x(), xb.y());
      origin.emplace_back(static_cast<int>(f), k);
    }
  }
  *inliers = 0;
  if (static_cast<int>(pa.size()) < 3 * opt_.min_shared_frames) return std::nullopt;
  // Normalized coordinates: identity camera matrix, threshold of about 2 px.
  const double threshold = 2.0 / in_.initial.cameras[a].intrinsics.fx();
  cv::Mat mask;
  const cv::Mat e =
      cv::findEssentialMat(pa, pb, 1.0, cv::Point2d(0, 0), cv::RANSAC, 0.9999, threshold, mask);
  if (e.rows != 3 || e.cols != 3) return std::nullopt;
  cv::Mat r, t;
  *inliers = cv::recoverPose(e, pa, pb, r, t, 1.0, cv::Point2d(0, 0), mask);
  if (*inliers < 3 * opt_.min_shared_frames) return std::nullopt;
  Eigen::Matrix3d rot;
  Eigen::Vector3d tr;
  for (int i = 0; i < 3; ++i) {
    tr[i] = t.at<double>(i);
    for (int j = 0; j < 3; ++j) rot(i, j) = r.at<double>(i, j);
  }
  // Scale: the wand's length, triangulated in this pair's unit-baseline frame.
  RigCamera ca = in_.initial.cameras[a], cb = in_.initial.cameras[b];
  ca.cam_from_world = Rigid3d();
  cb.cam_from_world.rotation = Eigen::Quaterniond(rot);
  cb.cam_from_world.translation = tr;
  std::vector<double> lengths;
  for (const WandFrame& w : wand_frames_) {
    if (!w.cameras[a] || !w.cameras[b]) continue;
    const auto x0 = TriangulateDlt({{&ca, (*w.cameras[a])[0]}, {&cb, (*w.cameras[b])[0]}});
    const auto x2 = TriangulateDlt({{&ca, (*w.cameras[a])[2]}, {&cb, (*w.cameras[b])[2]}});
    if (x0 && x2) lengths.push_back((*x2 - *x0).norm());
  }
  if (lengths.size() < 3) return std::nullopt;
  const double scale = in_.tools.wand_length_m() / Median(lengths);
  Rigid3d b_from_a = cb.cam_from_world;
  b_from_a.translation *= scale;
  return b_from_a;
}

void Calibrator::InitializeFromPairs() {
  // Pair edges among the active cameras.
  struct Edge {
    int inliers = 0;
    Rigid3d b_from_a;
  };
  std::map<std::pair<int, int>, Edge> edges;
  std::vector<int> best_shared(n_, 0);
  for (int a = 0; a < n_; ++a) {
    for (int b = a + 1; b < n_; ++b) {
      if (!state_[a].active || !state_[b].active) continue;
      int inliers = 0;
      const auto pose = RelativePose(a, b, &inliers);
      best_shared[a] = std::max(best_shared[a], inliers / 3);
      best_shared[b] = std::max(best_shared[b], inliers / 3);
      if (pose) {
        edges[{a, b}] = {inliers, *pose};
        edges[{b, a}] = {inliers, pose->Inverse()};
      }
    }
  }
  // Spanning tree of the strongest pairs, grown from the camera that sees the wand most.
  reference_ = -1;
  for (int c = 0; c < n_; ++c) {
    if (state_[c].active && (reference_ < 0 || report_.cameras[c].wand_frames >
                                                   report_.cameras[reference_].wand_frames)) {
      reference_ = c;
    }
  }
  if (reference_ < 0) return;
  state_[reference_].SetPose(Rigid3d());
  state_[reference_].posed = true;
  while (true) {
    int best_from = -1, best_to = -1, best_inliers = 0;
    for (const auto& [key, edge] : edges) {
      if (state_[key.first].posed && !state_[key.second].posed && state_[key.second].active &&
          edge.inliers > best_inliers) {
        best_from = key.first;
        best_to = key.second;
        best_inliers = edge.inliers;
      }
    }
    if (best_to < 0) break;
    state_[best_to].SetPose(edges[{best_from, best_to}].b_from_a * state_[best_from].Pose());
    state_[best_to].posed = true;
  }
  for (int c = 0; c < n_; ++c) {
    if (state_[c].active && !state_[c].posed) {
      Fail(c, "shares too few wand frames with the other cameras for a first pose (at most " +
                  std::to_string(best_shared[c]) +
                  " consistent frames with any one camera; needs " +
                  std::to_string(opt_.min_shared_frames) + ")");
    }
  }
}

void Calibrator::InitializeWandPoses() {
  wand_pose_.assign(wand_frames_.size(), {});
  wand_ok_.assign(wand_frames_.size(), false);
  std::vector<RigCamera> cams(n_);
  for (int c = 0; c < n_; ++c) cams[c] = AsRigCamera(c);
  for (size_t f = 0; f < wand_frames_.size(); ++f) {
    std::array<Eigen::Vector3d, 3> x;
    bool ok = true;
    for (int k = 0; k < 3 && ok; ++k) {
      std::vector<PointView> views;
      for (int c = 0; c < n_; ++c) {
        if (state_[c].active && wand_frames_[f].cameras[c])
          views.push_back({&cams[c], (*wand_frames_[f].cameras[c])[k]});
      }
      const auto p = TriangulateDlt(views);
      if (p) x[k] = *p;
      ok = p.has_value();
    }
    if (!ok || (x[2] - x[0]).norm() < 1e-6) continue;
    const Eigen::Vector3d d = (x[2] - x[0]).normalized();
    // W0 from all three markers: each says where W0 is along the fitted direction.
    Eigen::Vector3d w0 = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) w0 += x[k] - in_.tools.wand_offsets_m[k] * d;
    w0 /= 3;
    wand_pose_[f] = {w0.x(), w0.y(), w0.z(), d.x(), d.y(), d.z()};
    wand_ok_[f] = true;
  }
}

void Calibrator::Adjust(double huber_px) {
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  ceres::QuaternionManifold quaternion;
  ceres::ProductManifold<ceres::EuclideanManifold<3>, ceres::SphereManifold<3>> wand_manifold{
      ceres::EuclideanManifold<3>(), ceres::SphereManifold<3>()};
  ceres::HuberLoss* loss = new ceres::HuberLoss(huber_px);  // shared; the problem owns one
  auto* ordering = new ceres::ParameterBlockOrdering;
  bool any = false;
  for (size_t f = 0; f < wand_frames_.size(); ++f) {
    if (!wand_ok_[f]) continue;
    int residuals = 0;
    for (int c = 0; c < n_; ++c) {
      if (!state_[c].active || !wand_frames_[f].cameras[c]) continue;
      for (int k = 0; k < 3; ++k) {
        if (rejected_[f][c][k]) continue;
        ceres::CostFunction* cost =
            MakeWandReprojectionCost(in_.initial.cameras[c].intrinsics.model_id,
                                     (*wand_frames_[f].cameras[c])[k], in_.tools.wand_offsets_m[k]);
        problem.AddResidualBlock(cost, loss, state_[c].intrinsics.data(), state_[c].rotation,
                                 state_[c].translation, wand_pose_[f].data());
        ++residuals;
      }
    }
    if (residuals == 0) continue;
    any = true;
    problem.SetManifold(wand_pose_[f].data(), &wand_manifold);
    ordering->AddElementToGroup(wand_pose_[f].data(), 0);
  }
  if (!any) {
    delete ordering;
    return;
  }
  for (int c = 0; c < n_; ++c) {
    if (!state_[c].active || !problem.HasParameterBlock(state_[c].rotation)) continue;
    problem.SetManifold(state_[c].rotation, &quaternion);
    ordering->AddElementToGroup(state_[c].intrinsics.data(), 1);
    ordering->AddElementToGroup(state_[c].rotation, 1);
    ordering->AddElementToGroup(state_[c].translation, 1);
  }
  // The gauge: one camera's pose stays where it is (the wand fixes the scale; the L-frame later
  // moves the whole rig into the world).
  if (problem.HasParameterBlock(state_[reference_].rotation)) {
    problem.SetParameterBlockConstant(state_[reference_].rotation);
    problem.SetParameterBlockConstant(state_[reference_].translation);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.linear_solver_ordering.reset(ordering);
  so.max_num_iterations = opt_.max_iterations;
  so.function_tolerance = 1e-12;
  so.gradient_tolerance = 1e-14;
  so.parameter_tolerance = 1e-12;
  so.num_threads = opt_.threads;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  const auto t0 = std::chrono::steady_clock::now();
  ceres::Solve(so, &problem, &summary);
  report_.solve_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  report_.iterations += static_cast<int>(summary.iterations.size());
}

// Residual norm of one observation under the current state; negative when it cannot project.
// Marker `offset` metres along a wand pose (W0, direction).
Eigen::Vector3d WandMarker(const std::array<double, 6>& w, double offset) {
  return Eigen::Vector3d(w[0], w[1], w[2]) + offset * Eigen::Vector3d(w[3], w[4], w[5]);
}

double ObservationError(const CameraState& cam, int model_id, const std::array<double, 6>& wand,
                        double offset, const Eigen::Vector2d& pixel) {
  // The residual's own projection (camera_models.h), evaluated directly: no cost function to
  // build per call on the adjustment's hot loops.
  const Eigen::Vector3d p = cam.Pose() * WandMarker(wand, offset);
  if (p.z() < 1e-6) return -1;
  return (ImgFromCam(Camera{model_id, 0, 0, cam.intrinsics}, p) - pixel).norm();
}

template <typename Fn>
void Calibrator::ForEachWandImage(Fn fn) const {
  for (size_t f = 0; f < wand_frames_.size(); ++f) {
    if (!wand_ok_[f]) continue;
    for (int c = 0; c < n_; ++c) {
      if (!state_[c].active || !wand_frames_[f].cameras[c]) continue;
      for (int k = 0; k < 3; ++k) {
        fn(f, c, k,
           ObservationError(state_[c], in_.initial.cameras[c].intrinsics.model_id, wand_pose_[f],
                            in_.tools.wand_offsets_m[k], (*wand_frames_[f].cameras[c])[k]));
      }
    }
  }
}

void Calibrator::RefineRounds() {
  struct Image {
    size_t frame;
    int camera, marker;
    double error;
  };
  std::vector<Image> images;
  std::vector<double> errors;
  for (int round = 0; round < 2; ++round) {
    // One evaluation per image serves both the noise estimate and the rejection.
    images.clear();
    errors.clear();
    ForEachWandImage([&](size_t f, int c, int k, double e) {
      images.push_back({f, c, k, e});
      if (e >= 0) errors.push_back(e);
    });
    // The median length of a 2D Gaussian error is 1.177 sigma.
    const double sigma = std::max(Median(errors) / 1.177, 1e-3);
    const double threshold = std::max(6 * sigma, 0.05);
    for (const Image& im : images)
      rejected_[im.frame][im.camera][im.marker] = im.error < 0 || im.error > threshold;
    Adjust(/*huber_px=*/3 * sigma);
  }
}

void Calibrator::ScoreCameras() {
  std::vector<RigCamera> cams(n_);
  for (int c = 0; c < n_; ++c) cams[c] = AsRigCamera(c);
  std::vector<double> sum(n_, 0), sum_world(n_, 0);
  std::vector<int> count(n_, 0);
  std::vector<bool> frame_used(wand_frames_.size(), false);
  ForEachWandImage([&](size_t f, int c, int k, double e) {
    if (rejected_[f][c][k]) return;
    const Eigen::Vector2d& px = (*wand_frames_[f].cameras[c])[k];
    sum[c] += e * e;
    sum_world[c] += std::pow(
        RayDistance(cams[c], px, WandMarker(wand_pose_[f], in_.tools.wand_offsets_m[k])), 2);
    ++count[c];
    frame_used[f] = true;
  });
  double sum_all = 0;
  int n_all = 0;
  for (int c = 0; c < n_; ++c) {
    if (!state_[c].active) continue;
    CameraCalibrationReport& r = report_.cameras[c];
    r.observations_used = count[c];
    r.reprojection_rms_px = count[c] > 0 ? std::sqrt(sum[c] / count[c]) : 0;
    r.world_residual_mm = count[c] > 0 ? 1000 * std::sqrt(sum_world[c] / count[c]) : 0;
    sum_all += sum[c];
    n_all += count[c];
  }
  report_.reprojection_rms_px = n_all > 0 ? std::sqrt(sum_all / n_all) : 0;
  report_.wand_frames_used =
      static_cast<int>(std::count(frame_used.begin(), frame_used.end(), true));
}

void Calibrator::AlignToLFrame() {
  // Each camera's L-frame image: the median over the static frames (robust to a frame caught
  // while the frame was being laid down or lifted).
  std::vector<RigCamera> cams(n_);
  std::vector<std::optional<LFrameImage>> median(n_);
  for (int c = 0; c < n_; ++c) {
    cams[c] = AsRigCamera(c);
    if (!state_[c].active || lframe_views_[c].empty()) continue;
    LFrameImage m;
    for (int k = 0; k < 4; ++k) {
      std::vector<double> u, v;
      for (const LFramePixels& p : lframe_views_[c]) {
        u.push_back(p[k].x());
        v.push_back(p[k].y());
      }
      m[k] = Eigen::Vector2d(Median(u), Median(v));
    }
    median[c] = m;
  }
  const LFrameFit fit = FitLFrame(cams, median, in_.tools.lframe_m);
  if (!fit.fitted) {
    report_.world_frame = "camera " + in_.initial.cameras[reference_].name;
    return;
  }
  for (int c = 0; c < n_; ++c) report_.cameras[c].lframe_reprojection_px = fit.reprojection_px[c];
  for (int c : fit.relabeled) report_.lframe_relabeled.push_back(in_.initial.cameras[c].name);
  for (int c : fit.left_out) report_.lframe_left_out.push_back(in_.initial.cameras[c].name);
  report_.lframe_residual_mm = fit.residual_mm;
  report_.lframe_angle_error_deg = fit.angle_error_deg;
  report_.world_problem = fit.problem;
  report_.world_frame = "lframe";
  const Rigid3d solve_from_world = fit.world_from_solve.Inverse();
  for (int c = 0; c < n_; ++c) {
    if (state_[c].active) state_[c].SetPose(state_[c].Pose() * solve_from_world);
  }
  const Eigen::Matrix3d r = fit.world_from_solve.rotation.toRotationMatrix();
  const Eigen::Vector3d t = fit.world_from_solve.translation;
  for (auto& w : wand_pose_) {
    const Eigen::Vector3d p = r * Eigen::Vector3d(w[0], w[1], w[2]) + t;
    const Eigen::Vector3d d = r * Eigen::Vector3d(w[3], w[4], w[5]);
    w = {p.x(), p.y(), p.z(), d.x(), d.y(), d.z()};
  }
}

void Calibrator::MeasureWandLength() {
  std::vector<RigCamera> cams(n_);
  for (int c = 0; c < n_; ++c) cams[c] = AsRigCamera(c);
  std::vector<double> lengths;
  for (const WandFrame& w : wand_frames_) {
    std::vector<PointView> v0, v2;
    for (int c = 0; c < n_; ++c) {
      if (!state_[c].active || !w.cameras[c]) continue;
      v0.push_back({&cams[c], (*w.cameras[c])[0]});
      v2.push_back({&cams[c], (*w.cameras[c])[2]});
    }
    const auto x0 = TriangulateDlt(v0), x2 = TriangulateDlt(v2);
    if (x0 && x2) lengths.push_back(1000 * (*x2 - *x0).norm());
  }
  report_.wand_length_frames = static_cast<int>(lengths.size());
  if (lengths.empty()) return;
  const double mean = std::accumulate(lengths.begin(), lengths.end(), 0.0) / lengths.size();
  double var = 0;
  for (double l : lengths) var += (l - mean) * (l - mean);
  report_.wand_length_mean_mm = mean;
  report_.wand_length_std_mm = std::sqrt(var / std::max<size_t>(1, lengths.size() - 1));
}

CalibrationResult Calibrator::Run() {
  report_.cameras.resize(n_);
  state_.resize(n_);
  for (int c = 0; c < n_; ++c) {
    const RigCamera& cam = in_.initial.cameras[c];
    report_.cameras[c].name = cam.name;
    if (CameraModelNumParams(cam.intrinsics.model_id) !=
        static_cast<int>(cam.intrinsics.params.size())) {
      throw InputError(
          "camera " + cam.name + ": model " + CameraModelName(cam.intrinsics.model_id) + " needs " +
          std::to_string(CameraModelNumParams(cam.intrinsics.model_id)) + " parameters");
    }
    state_[c].active = true;
    state_[c].intrinsics = cam.intrinsics.params;
  }
  LabelFrames();
  if (in_.use_initial_poses) {
    report_.initialization = "initial poses";
    for (int c = 0; c < n_; ++c) {
      state_[c].SetPose(in_.initial.cameras[c].cam_from_world);
      state_[c].posed = true;
      if (state_[c].active && (reference_ < 0 || report_.cameras[c].wand_frames >
                                                     report_.cameras[reference_].wand_frames)) {
        reference_ = c;
      }
    }
  } else {
    report_.initialization = "wand pairs";
    InitializeFromPairs();
  }
  if (reference_ < 0) throw InputError("no camera sees the wand often enough to be calibrated");
  rejected_.assign(wand_frames_.size(),
                   std::vector<std::array<bool, 3>>(n_, {false, false, false}));

  InitializeWandPoses();
  // Round 1 from the first guess: a wide loss so that a poor guess is pulled in, not cut off.
  Adjust(/*huber_px=*/4.0);
  RefineRounds();
  ScoreCameras();
  // A camera that does not fit (its images disagree with the others', or its first pose was
  // wrong beyond repair) is named and left out, and the rest solved again without it.
  bool dropped = false;
  for (int c = 0; c < n_; ++c) {
    if (!state_[c].active) continue;
    const CameraCalibrationReport& r = report_.cameras[c];
    const int images = 3 * r.wand_frames;
    if (r.reprojection_rms_px > opt_.max_reprojection_rms_px) {
      Fail(c, "diverged: reprojection RMS " + Significant(r.reprojection_rms_px) +
                  " px after adjustment (limit " + Significant(opt_.max_reprojection_rms_px) + ")");
      dropped = true;
    } else if (r.observations_used < images / 2) {
      Fail(c, "diverged: only " + std::to_string(r.observations_used) + " of its " +
                  std::to_string(images) + " wand images fit the solution");
      dropped = true;
    }
  }
  if (!state_[reference_].active) {
    throw RuntimeFailure("calibration diverged: the reference camera " +
                         in_.initial.cameras[reference_].name + " does not fit the others (" +
                         report_.cameras[reference_].problem + ")");
  }
  if (dropped) {
    for (auto& frame : rejected_) {
      for (auto& cam : frame) cam = {false, false, false};
    }
    InitializeWandPoses();
    Adjust(/*huber_px=*/4.0);
    RefineRounds();
    ScoreCameras();
  }
  AlignToLFrame();
  MeasureWandLength();
  report_.rig.fps = in_.initial.fps;
  for (int c = 0; c < n_; ++c) {
    if (!state_[c].active) continue;
    report_.cameras[c].calibrated = true;
    report_.rig.cameras.push_back(AsRigCamera(c));
  }
  return report_;
}

}  // namespace

std::string CalibrationOptions::Validate() const {
  if (min_wand_frames < 10) return "min_wand_frames must be at least 10";
  if (min_camera_wand_frames < 5) return "min_camera_wand_frames must be at least 5";
  if (min_shared_frames < 5) return "min_shared_frames must be at least 5";
  if (!(max_reprojection_rms_px > 0)) return "max_reprojection_rms_px must be positive";
  if (max_iterations < 1) return "max_iterations must be at least 1";
  if (threads < 1) return "threads must be at least 1";
  return "";
}

CalibrationResult CalibrateRig(const CalibrationInput& input, const CalibrationOptions& options) {
  const std::string problem = options.Validate();
  if (!problem.empty()) throw InputError("calibration options: " + problem);
  if (input.initial.cameras.empty()) throw InputError("calibration: the rig has no cameras");
  return Calibrator(input, options).Run();
}

std::vector<CameraError> CompareWithTruth(const Rig& estimated, const Rig& truth) {
  std::vector<CameraError> out;
  for (const RigCamera& e : estimated.cameras) {
    const auto t = std::find_if(truth.cameras.begin(), truth.cameras.end(),
                                [&](const RigCamera& c) { return c.name == e.name; });
    if (t == truth.cameras.end()) continue;
    CameraError err;
    err.name = e.name;
    err.center_error_mm = 1000 * (e.CenterInWorld() - t->CenterInWorld()).norm();
    err.rotation_error_deg =
        t->cam_from_world.rotation.angularDistance(e.cam_from_world.rotation) * 180 / M_PI;
    const auto& pe = e.intrinsics.params;
    const auto& pt = t->intrinsics.params;
    if (e.intrinsics.model_id == t->intrinsics.model_id && pe.size() == pt.size()) {
      err.focal_error_pct =
          100 * std::max(std::abs(pe[0] / pt[0] - 1), std::abs(pe[1] / pt[1] - 1));
      err.principal_error_px = std::hypot(pe[2] - pt[2], pe[3] - pt[3]);
      for (size_t k = 4; k < pt.size(); ++k) {
        if (pt[k] != 0)
          err.distortion_error_pct =
              std::max(err.distortion_error_pct, 100 * std::abs(pe[k] / pt[k] - 1));
      }
    }
    out.push_back(err);
  }
  return out;
}

std::optional<WorldPlacementError> CompareWorldPlacement(const Rig& estimated, const Rig& truth) {
  std::vector<Eigen::Vector3d> from, to;
  for (const RigCamera& e : estimated.cameras) {
    for (const RigCamera& t : truth.cameras) {
      if (t.name != e.name) continue;
      from.push_back(e.CenterInWorld());
      to.push_back(t.CenterInWorld());
    }
  }
  if (from.size() < 3) return std::nullopt;
  Eigen::Matrix3Xd src(3, from.size()), dst(3, to.size());
  for (size_t i = 0; i < from.size(); ++i) {
    src.col(i) = from[i];
    dst.col(i) = to[i];
  }
  const Eigen::Matrix4d similarity = Eigen::umeyama(src, dst, true);
  const Eigen::Matrix3d scaled = similarity.topLeftCorner<3, 3>();
  const double scale = std::cbrt(scaled.determinant());
  WorldPlacementError out;
  out.rotation_deg = Eigen::AngleAxisd(scaled / scale).angle() * 180 / M_PI;
  out.translation_mm = 1000 * similarity.topRightCorner<3, 1>().norm();
  out.scale_error_pct = 100 * std::abs(scale - 1);
  for (size_t i = 0; i < from.size(); ++i) {
    const Eigen::Vector3d placed = scaled * src.col(i) + similarity.topRightCorner<3, 1>();
    out.shape_error_mm_max = std::max(out.shape_error_mm_max, 1000 * (placed - dst.col(i)).norm());
  }
  return out;
}

}  // namespace mocap::recon
