#include "apps/run_pictures.h"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "report/charts.h"
#include "report/frame_overlay.h"
#include "scenarios/joint_score.h"

namespace mocap::apps {
namespace {

constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();

// A camera's view of a marker, best first (a heatmap bin shows the worst it holds).
enum ViewKind : uint8_t { kWhole = 0, kPartlyHidden = 1, kHidden = 2, kOutOfView = 3 };

ViewKind KindOf(const sim::MarkerView& v) {
  if (!v.in_view) return kOutOfView;
  if (!v.visible) return kHidden;
  return v.visible_fraction < 0.999f ? kPartlyHidden : kWhole;
}

std::vector<double> ToDoubles(const std::vector<float>& v) { return {v.begin(), v.end()}; }

}  // namespace

RunPictures::RunPictures(const sim::HumanoidModel& model, const recon::Rig& rig, double fps,
                         int64_t overlay_frame)
    : model_(model), rig_(rig), fps_(fps), overlay_frame_(overlay_frame) {
  for (const auto& m : model.markers().markers) marker_names_.push_back(m.name);
  marker_error_mm_.resize(marker_names_.size());
  view_.resize(rig.cameras.size() * marker_names_.size());
}

void RunPictures::AddFrame(const sim::GroundTruthFrame& truth, const recon::TrackedFrame& tracked) {
  if (first_frame_ < 0) first_frame_ = truth.frame_id;
  for (size_t m = 0; m < marker_names_.size(); ++m) {
    const recon::TrackedMarker& tm = tracked.markers[m];
    marker_error_mm_[m].push_back(
        tm.state == recon::MarkerState::kMissing
            ? kNaNf
            : static_cast<float>((tm.position - truth.marker_world[m]).norm() * 1000));
  }
  for (size_t c = 0; c < rig_.cameras.size() && c < truth.views.size(); ++c) {
    for (size_t m = 0; m < marker_names_.size(); ++m) {
      view_[c * marker_names_.size() + m].push_back(KindOf(truth.views[c][m]));
    }
  }
  pending_qpos_.emplace_back(truth.frame_id, truth.qpos);
  if (truth.frame_id == overlay_frame_) overlay_tracked_ = tracked;
}

void RunPictures::AddImages(const capture::FrameSet& set,
                            const recon::ObservationFrame& detections) {
  if (set.frame_id != overlay_frame_ || set.frames.empty()) return;
  overlay_image_ = set.frames.front();
  overlay_detections_ = detections;
}

void RunPictures::AddPose(int64_t frame_id, const ik::IkResult& result, const ik::Figure& figure) {
  while (!pending_qpos_.empty() && pending_qpos_.front().first < frame_id)
    pending_qpos_.pop_front();
  if (pending_qpos_.empty() || pending_qpos_.front().first != frame_id) return;
  const ik::Pose truth =
      scenarios::TruePose(model_.model(), figure, pending_qpos_.front().second.data());
  pending_qpos_.pop_front();
  if (joint_names_.empty()) {
    for (const ik::Segment& s : figure.segments) joint_names_.push_back(s.joint);
    joint_error_deg_.resize(figure.segments.size());
  }
  // Frames before the first pose are gaps in the joints' rows.
  const size_t column = static_cast<size_t>(frame_id - first_frame_);
  for (size_t s = 0; s < joint_error_deg_.size(); ++s) {
    std::vector<float>& row = joint_error_deg_[s];
    if (row.size() < column) row.resize(column, kNaNf);
    const double angle = result.pose.rotation[s].angularDistance(truth.rotation[s]) * 180 / M_PI;
    row.push_back(static_cast<float>(angle));
  }
}

std::vector<std::string> RunPictures::Write(const std::string& dir) const {
  std::vector<std::string> written = {WriteMarkerError(dir)};
  if (!joint_names_.empty()) written.push_back(WriteJointError(dir));
  written.push_back(WriteVisibility(dir));
  if (overlay_image_ && overlay_tracked_) written.push_back(WriteCameraFrame(dir));
  return written;
}

double RunPictures::StartS() const { return first_frame_ < 0 ? 0 : first_frame_ * (1.0 / fps_); }

// Markers: the error of each over time, and the mean of those reconstructed.
std::string RunPictures::WriteMarkerError(const std::string& dir) const {
  const double step = 1.0 / fps_;
  const double start = StartS();
  const size_t frames = marker_error_mm_.empty() ? 0 : marker_error_mm_.front().size();
  report::Heatmap markers;
  markers.title = "Marker error against the truth (measured and filled markers; grey: missing)";
  markers.row_labels = marker_names_;
  for (const auto& row : marker_error_mm_) markers.values.push_back(ToDoubles(row));
  markers.column_start = start;
  markers.column_step = step;
  markers.unit = "error (mm)";
  markers.clip_percentile = 99.5;
  report::LineChart mean_error;
  mean_error.title = "Mean and worst marker error per frame";
  mean_error.y_label = "error (mm)";
  mean_error.clip_percentile = 99.5;
  report::Series mean{"mean", {}, {}}, worst{"worst", {}, {}};
  for (size_t f = 0; f < frames; ++f) {
    mean_error.x.push_back(start + f * step);
    double sum = 0, max = 0;
    int n = 0;
    for (const auto& row : marker_error_mm_) {
      if (std::isnan(row[f])) continue;
      sum += row[f];
      max = std::max(max, static_cast<double>(row[f]));
      ++n;
    }
    mean.y.push_back(n > 0 ? sum / n : report::kNaN);
    worst.y.push_back(n > 0 ? max : report::kNaN);
  }
  mean_error.series = {mean, worst};
  report::WritePanels(dir + "/marker_error.png", {"Markers", {mean_error, markers}, 1400});
  return dir + "/marker_error.png";
}

// Joints: each joint's rotation error (angle between the solved and the true rotation of the
// segment against its parent).
std::string RunPictures::WriteJointError(const std::string& dir) const {
  const size_t frames = marker_error_mm_.empty() ? 0 : marker_error_mm_.front().size();
  report::Heatmap joints;
  joints.title = "Joint rotation error against the truth (grey: not solved)";
  joints.row_labels = joint_names_;
  for (const auto& row : joint_error_deg_) {
    std::vector<double> v = ToDoubles(row);
    v.resize(frames, report::kNaN);
    joints.values.push_back(std::move(v));
  }
  joints.column_start = StartS();
  joints.column_step = 1.0 / fps_;
  joints.unit = "error (deg)";
  joints.clip_percentile = 99.5;
  report::WritePanels(dir + "/joint_error.png", {"Joints", {joints}, 1400});
  return dir + "/joint_error.png";
}

// Visibility: one panel per camera.
std::string RunPictures::WriteVisibility(const std::string& dir) const {
  report::Panels visibility{"Each camera's view of every marker", {}, 1400};
  for (size_t c = 0; c < rig_.cameras.size(); ++c) {
    report::Heatmap h;
    h.title = rig_.cameras[c].name;
    h.row_labels = marker_names_;
    for (size_t m = 0; m < marker_names_.size(); ++m) {
      const auto& row = view_[c * marker_names_.size() + m];
      h.values.emplace_back(row.begin(), row.end());
    }
    h.column_start = StartS();
    h.column_step = 1.0 / fps_;
    h.categories = {{"whole", report::Rgb{60, 170, 90}},
                    {"partly hidden", report::Rgb{240, 200, 60}},
                    {"hidden", report::Rgb{220, 70, 60}},
                    {"out of view", report::Rgb{90, 90, 90}}};
    h.row_height = 9;
    visibility.panels.push_back(std::move(h));
  }
  report::WritePanels(dir + "/visibility.png", visibility);
  return dir + "/visibility.png";
}

// One camera frame: its blobs, and the markers reconstructed then, reprojected.
std::string RunPictures::WriteCameraFrame(const std::string& dir) const {
  const int c = overlay_image_->camera;
  report::FrameOverlay o;
  o.title = rig_.cameras[c].name + ", frame " + std::to_string(overlay_frame_) + " (" +
            std::to_string(overlay_frame_ * (1.0 / fps_)).substr(0, 5) + " s)";
  o.gain = 1.5;
  if (c < static_cast<int>(overlay_detections_.cameras.size())) {
    for (const recon::ImagePoint& p : overlay_detections_.cameras[c])
      o.detections.push_back({p.pixel.x(), p.pixel.y()});
  }
  for (size_t m = 0; m < marker_names_.size(); ++m) {
    const recon::TrackedMarker& tm = overlay_tracked_->markers[m];
    if (tm.state == recon::MarkerState::kMissing) continue;
    const auto pixel = rig_.cameras[c].Project(tm.position);
    if (!pixel) continue;
    report::ProjectedMarker pm;
    pm.label = marker_names_[m];
    pm.pixel = {pixel->x(), pixel->y()};
    pm.state = tm.state == recon::MarkerState::kFilled ? report::MarkerState::kFilled
                                                       : report::MarkerState::kMeasured;
    o.markers.push_back(pm);
  }
  report::WriteFrameOverlay(dir + "/camera_frame.png", overlay_image_->image, o);
  return dir + "/camera_frame.png";
}

}  // namespace mocap::apps
