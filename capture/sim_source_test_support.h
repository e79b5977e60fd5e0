#pragma once
// Shared by the capture tests: the standard model and rig filmed by a SimSource.

#include <memory>
#include <vector>

#include "capture/sim_source.h"
#include "sim/studio.h"
#include "sim/test_support.h"

namespace mocap::capture {

// The standard humanoid on the default rig, playing `clips` from `start_s`.
struct SimFixture {
  std::unique_ptr<sim::HumanoidModel> model = sim::StandardModel();
  recon::Rig rig = sim::MakeRingRig({});
  std::unique_ptr<SimSource> source;

  SimFixture(std::vector<sim::ClipSpec> clips, bool noise, double start_s,
             double body_gain = 0.06) {
    SimSourceOptions o;
    o.image.noise = noise;
    o.image.body_gain = body_gain;
    o.start_time_s = start_s;
    source = std::make_unique<SimSource>(*model, sim::MakeMotionSequence(model->model(), clips, {}),
                                         rig, o);
  }
};

}  // namespace mocap::capture
