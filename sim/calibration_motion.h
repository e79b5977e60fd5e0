#pragma once
// The calibration session the twin films with the calibration tools (Subject::kCalibrationTools):
// first the L-frame lies still on the floor at the world origin while the wand is away, then the
// L-frame is taken away and the wand is waved through the whole capture volume, turning as it
// goes. "Away" is under the floor, where no camera sees it.

#include <mujoco/mujoco.h>

#include <cstdint>
#include <memory>

#include "sim/motion.h"

namespace mocap::sim {

struct CalibrationMotionSpec {
  double lframe_s = 0.5;  // L-frame phase
  double wand_s = 10.0;   // wand phase
  double speed = 1.0;     // tempo of the wave (1: the wand's centre peaks near 2.5 m/s)
  uint64_t seed = 1;      // phases and tempo of the path and of the turning

  std::string Validate() const;  // empty when valid
};

// Gap between the phases, when neither tool is in the volume.
inline constexpr double kCalibrationPhaseGapS = 0.05;

// The motion; InputError when the model has no wand_free / lframe_free joints or the spec is bad.
std::unique_ptr<Motion> MakeCalibrationMotion(const mjModel* model,
                                              const CalibrationMotionSpec& spec);

}  // namespace mocap::sim
