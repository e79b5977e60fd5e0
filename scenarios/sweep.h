#pragma once
// The robustness sweep: cases drawn at random (studio, lenses, sensor, subject, motion) and each
// run end to end as a user would run it: the wand session and its calibration, the capture,
// tracking and the figure, judged against fixed targets. Draws that cannot be captured (a
// point of the capture volume seen by fewer than 3 cameras) are drawn again, and counted.
//
// What is drawn:
//  - studio: 4-16 cameras as a ring, in the corners of a room, along its walls, or mixed, at
//    1.5-4 m; 480-1280 px wide (4:3 or 16:9), each focal length covering the volume from where
//    the camera hangs; pixel_radial or brown_conrady lenses; the usual lens and aim spreads
//    (focal 1%, principal point 3 px, distortion 10%, aim 0.1 m); 100-262 fps;
//  - sensor: read noise 0.5-4 DN, black level 0-16 DN, markers 80-250 DN (rendered cases; the
//    analytic observation computes the detections with the default sensor's centroid noise);
//  - subject: 1.4-2.1 m tall, anywhere in the volume (its motion's path inside it), any
//    heading, one library motion after the start pose.
// Targets: calibration centres within 2 mm and rotations within 0.05 deg of the truth, the world
// trusted; labeling 99.9% or better, no swap; joints 1.5 deg mean at most.

#include <atomic>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "scenarios/scenario.h"

namespace mocap::scenarios {

struct SweepOptions {
  int cases = 20;
  uint64_t seed = 1;
  int rendered = 0;  // the first `rendered` cases are rendered and detected; the rest analytic
  int threads = 1;   // analytic cases run side by side
  const std::atomic<bool>* stop = nullptr;  // set from outside (Ctrl-C): no case starts after it,
                                            // a case running stops; the rest are not run
  std::string Validate() const;             // empty when valid, else the flag and what is wrong
};

struct SweepCase {
  int index = 0;
  uint64_t seed = 0;
  bool rendered = false;
  int redrawn = 0;       // draws thrown away before this one (uncapturable)
  nlohmann::json drawn;  // what was drawn
  bool pass = false;
  std::string stage;  // where it failed: calibration, labeling, joints, error
  std::string reason;
  nlohmann::json figures;  // the judged figures
  double wall_s = 0;
};

// Whether every sample point of the capture volume is in the image of 3 cameras or more (the
// sweep's test of a draw; the body's own shadowing is the case's to survive).
bool SeenByThreeCameras(const recon::Rig& rig);

// Draws case `index` of a sweep seeded `seed` on `base` (its models, marker set and defaults):
// the scenario and what was drawn; `redrawn` counts the uncapturable draws thrown away.
Scenario DrawCase(const Scenario& base, uint64_t seed, int index, bool rendered, int* redrawn,
                  nlohmann::json* drawn);

// Judges a run's metrics.json against the targets (pass, or the stage and reason).
SweepCase JudgeCase(const nlohmann::json& metrics);

// Runs one drawn case end to end and judges it (`stop`: see SweepOptions).
SweepCase RunCase(const Scenario& scenario, int index, uint64_t seed, bool rendered, int redrawn,
                  const nlohmann::json& drawn, const std::atomic<bool>* stop = nullptr);

// The whole sweep; `on_case` after each case (in the order they finish). Stopped, it holds the
// cases finished (summary.interrupted true, summary.cases the cases run).
nlohmann::json RunSweep(const Scenario& base, const SweepOptions& options,
                        const std::function<void(const SweepCase&, int done)>& on_case = {});

}  // namespace mocap::scenarios
