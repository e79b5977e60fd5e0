#pragma once
// The main job on the twin, stage by stage: film (SimSource), detect (BlobDetector), apply the
// scenario's detection stressors, reconstruct and label (MarkerTracker), and score every frame
// against the truth. The command line and the acceptance tests both run it.

#include <atomic>
#include <functional>
#include <string>

#include "scenarios/reconstruction_score.h"
#include "scenarios/scenario.h"

namespace mocap::scenarios {

struct PipelineOptions {
  int64_t max_frames = 0;                  // 0: the whole scenario
  const std::atomic<bool>* stop = nullptr; // set from outside (Ctrl-C): stop after this frame
  std::function<void(int64_t done, int64_t total)> progress;  // called after each frame
  // Called after each frame with its truth and the tracker's output (writers of per-frame files).
  std::function<void(const sim::GroundTruthFrame&, const recon::TrackedFrame&)> on_frame;
};

struct PipelineResult {
  int64_t frames = 0;
  int cameras = 0, markers = 0;
  bool interrupted = false;
  std::string gl;
  double render_fps = 0;       // camera frames per second of filming
  double detect_ms_median = 0; // all cameras of a frame set
  double recon_ms_median = 0;  // correspondence + triangulation + labeling of a frame set
  int64_t first_labeled_frame = -1;  // index of the first frame the tracker held labels
  ReconstructionMetrics recon;
};

// InputError for a scenario the pipeline cannot run (e.g. the calibration tools).
PipelineResult RunPipeline(const Scenario& scenario, const PipelineOptions& options = {});

}  // namespace mocap::scenarios
