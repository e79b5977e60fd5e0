#include "capture/frame_set_detector.h"

#include "core/error.h"

namespace mocap::capture {

FrameSetDetector::FrameSetDetector(int num_cameras, const DetectionSettings& settings)
    : settings_(settings),
      detectors_(num_cameras),
      chosen_(num_cameras),
      frames_since_estimate_(num_cameras, 0) {
  if (const std::string problem = settings.options.Validate(); !problem.empty())
    throw InputError("detector: " + problem);
  if (settings.reestimate_frames < 1)
    throw InputError("detector: reestimate_frames must be at least 1");
}

recon::ObservationFrame FrameSetDetector::Detect(const FrameSet& set) {
  const int n = num_cameras();
  recon::ObservationFrame out;
  out.frame_id = set.frame_id;
  out.cameras.resize(n);
  for (const Frame& f : set.frames) {
    if (f.camera < 0 || f.camera >= n) {
      throw InputError("frame set " + std::to_string(set.frame_id) + ": camera index " +
                       std::to_string(f.camera) + " is outside the rig's " + std::to_string(n) +
                       " cameras");
    }
    const int c = f.camera;
    if (!settings_.adaptive) {
      if (!detectors_[c]) {
        detectors_[c].emplace(settings_.options);
        chosen_[c] = CameraThresholds{false, {}, settings_.options};
      }
    } else if (!detectors_[c] || ++frames_since_estimate_[c] >= settings_.reestimate_frames) {
      const BackgroundEstimate background = EstimateBackground(f.image);
      const DetectorOptions options = ThresholdsFor(background, settings_.options);
      detectors_[c].emplace(options);
      chosen_[c] = CameraThresholds{true, background, options};
      frames_since_estimate_[c] = 0;
    }
    for (const Blob& b : detectors_[c]->Detect(f.image)) {
      out.cameras[c].push_back({b.centroid, b.merged, static_cast<float>(b.roundness),
                                b.split.cast<float>(), static_cast<float>(b.intensity)});
    }
  }
  return out;
}

nlohmann::json DetectionJson(const std::vector<std::optional<CameraThresholds>>& cameras,
                             const recon::Rig& rig) {
  nlohmann::json block;
  block["cameras"] = nlohmann::json::array();
  for (size_t c = 0; c < cameras.size(); ++c) {
    nlohmann::json cj = {
        {"camera", c < rig.cameras.size() ? rig.cameras[c].name : std::to_string(c)}};
    if (const auto& t = cameras[c]) {
      cj.update({{"seed_threshold", t->options.seed_threshold},
                 {"grow_threshold", t->options.grow_threshold},
                 {"black_level", t->options.black_level},
                 {"estimated", t->estimated}});
      if (t->estimated) {
        cj["background"] = {{"black_dn", t->background.black_dn},
                            {"noise_dn", t->background.noise_dn},
                            {"background_dn", t->background.background_dn},
                            {"marker_peak_dn", t->background.marker_peak_dn}};
      }
    } else {
      cj["reason"] = "the camera delivered no frame";
    }
    block["cameras"].push_back(cj);
  }
  return block;
}

}  // namespace mocap::capture
