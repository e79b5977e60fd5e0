#pragma once
// SimSource: the twin as a camera backend. Steps the twin, renders every camera through the
// headless GL pass, forms the sensor images, and keeps the ground truth of the last frame set.
// Pipelined: the GL pass of the next frame set (this thread) overlaps image formation and the
// visibility truth of the current one (a worker thread).

#include <memory>
#include <thread>

#include "capture/frame_set.h"
#include "recon/rig.h"
#include "sim/image_formation.h"
#include "sim/renderer.h"
#include "sim/twin.h"

namespace mocap::capture {

struct SimSourceOptions {
  sim::TwinOptions twin;
  sim::ImageFormationOptions image;
  sim::GlBackend gl = sim::GlBackend::kAuto;
  double exposure_s = 0.001;       // shutter (strobe) time, centred on the frame's timestamp
  uint64_t seed = 1;               // sensor noise
  bool ground_truth_views = true;  // compute per-camera visibility truth (ray casting)
  double start_time_s = 0;         // frames before this are simulated but not rendered
};

class SimSource : public FrameSource {
 public:
  // Keeps references to `model` and `rig`. Throws RuntimeFailure when no GL can be had.
  SimSource(const sim::HumanoidModel& model, std::unique_ptr<sim::Motion> motion,
            const recon::Rig& rig, const SimSourceOptions& options);
  ~SimSource() override;

  std::optional<FrameSet> Next() override;
  int num_cameras() const override { return static_cast<int>(rig_.cameras.size()); }
  // Ground truth of the frame set last returned by Next().
  const sim::GroundTruthFrame& truth() const { return truth_; }
  int64_t num_frames() const { return twin_.num_frames(); }
  // The twin; it runs one frame ahead of the last set returned (the pipeline).
  const sim::Twin& twin() const { return twin_; }
  std::string gl_description() const { return renderer_->description(); }

 private:
  class Worker;
  class RayOracle;
  struct Slot;
  // Steps the twin to the next frame and runs its GL pass into `slot`; false at the end.
  bool Prepare(Slot* slot);
  // Queues image formation and truth of `slot` on the worker.
  void Launch(Slot* slot);
  const recon::Rig& rig_;
  SimSourceOptions options_;
  sim::Twin twin_;
  std::unique_ptr<sim::SceneRenderer> renderer_;
  std::vector<sim::ImageFormer> formers_;
  std::unique_ptr<Slot> slots_[2];
  Slot* in_flight_ = nullptr;  // the slot the worker is forming
  std::unique_ptr<Worker> worker_;
  sim::GroundTruthFrame truth_;
  bool started_ = false;
  bool finished_ = false;
};

}  // namespace mocap::capture
