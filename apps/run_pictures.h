#pragma once
// The pictures `mocap run` draws (report/): error over time per marker and per joint, each
// camera's view of every marker over time, and one camera frame with its detections and the
// reconstructed markers reprojected. Per frame it keeps a few hundred bytes (floats and bytes),
// so a long session's memory grows slowly and stays far below the frames themselves.

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "capture/frame_set.h"
#include "ik/figure.h"
#include "ik/figure_solver.h"
#include "recon/marker_tracker.h"
#include "recon/observations.h"
#include "recon/rig.h"
#include "sim/humanoid_model.h"
#include "sim/twin.h"

namespace mocap::apps {

class RunPictures {
 public:
  // `model` (the twin's, for the true joint angles) and `rig` must outlive this.
  // `overlay_frame`: the frame index whose camera image is drawn.
  RunPictures(const sim::HumanoidModel& model, const recon::Rig& rig, double fps,
              int64_t overlay_frame);

  void AddFrame(const sim::GroundTruthFrame& truth, const recon::TrackedFrame& tracked);
  void AddImages(const capture::FrameSet& set, const recon::ObservationFrame& detections);
  void AddPose(int64_t frame_id, const ik::IkResult& result, const ik::Figure& figure);

  // Writes marker_error.png, joint_error.png, visibility.png and camera_frame.png into `dir`;
  // returns the files written.
  std::vector<std::string> Write(const std::string& dir) const;

 private:
  double StartS() const;  // the first frame's time
  std::string WriteMarkerError(const std::string& dir) const;
  std::string WriteJointError(const std::string& dir) const;
  std::string WriteVisibility(const std::string& dir) const;
  std::string WriteCameraFrame(const std::string& dir) const;
  const sim::HumanoidModel& model_;
  const recon::Rig& rig_;
  double fps_;
  int64_t overlay_frame_;
  int64_t first_frame_ = -1;
  std::vector<std::string> marker_names_;
  std::vector<std::vector<float>> marker_error_mm_;  // (markers x frames), NaN: not measured/filled
  std::vector<std::vector<uint8_t>> view_;           // (cameras * markers x frames): a ViewKind
  // The truth of frames whose pose has not come yet (the figure lags at the start).
  std::deque<std::pair<int64_t, std::vector<double>>> pending_qpos_;
  std::vector<std::string> joint_names_;
  std::vector<std::vector<float>> joint_error_deg_;  // (segments x frames)
  std::optional<capture::Frame> overlay_image_;
  recon::ObservationFrame overlay_detections_;
  std::optional<recon::TrackedFrame> overlay_tracked_;
};

}  // namespace mocap::apps
