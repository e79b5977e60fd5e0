#pragma once
// The scenario's stressors (Stressors in scenarios/scenario.h) as the pipeline applies them:
// to each frame set's detections, to which frame sets arrive, and to the tracker's
// calibration. Soft tissue is the twin's (sim::SoftTissueOptions). Every draw is seeded.

#include <cstdint>
#include <random>

#include "recon/observations.h"
#include "recon/rig.h"
#include "scenarios/scenario.h"
#include "sim/twin.h"

namespace mocap::scenarios {

// Changes one frame set's detections as the stressors say, in the order they would happen: a
// blackout; cameras exposing off the rig's instant; failed and bumped cameras; reflections;
// blobs lost at random; centroid noise; bright spots added at random. `rig` is the true one.
void ApplyDetectionStressors(const Stressors& s, const recon::Rig& rig,
                             const sim::GroundTruthFrame& truth, std::mt19937_64* rng,
                             recon::ObservationFrame* frame);

// Which frame sets are lost on the way (Stressors::dropped_frames, in bursts), frame by frame,
// from its own seeded stream (dropping frames changes no other stressor's draws).
class FrameDropper {
 public:
  FrameDropper(const Stressors& s, uint64_t seed);
  bool Drop();  // the next frame set is lost

 private:
  double rate_;
  int burst_;
  int left_ = 0;  // sets left in the current run of lost ones
  std::mt19937_64 rng_;
};

// The tracker's rig with the scenario's calibration error applied (seeded by `seed`); the rig
// itself when there is none.
recon::Rig WithCalibrationError(const recon::Rig& rig, const Stressors::CalibrationError& error,
                                uint64_t seed);

}  // namespace mocap::scenarios
