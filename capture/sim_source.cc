#include "capture/sim_source.h"

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <utility>

namespace mocap::capture {

// One background thread running jobs in order; Wait() returns when all have run.
class SimSource::Worker {
 public:
  Worker() : thread_([this] { Loop(); }) {}
  ~Worker() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  void Submit(std::function<void()> job) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      jobs_.push_back(std::move(job));
      ++pending_;
    }
    cv_.notify_all();
  }
  // Rethrows the first exception a job raised.
  void Wait() {
    std::unique_lock<std::mutex> lock(mutex_);
    done_cv_.wait(lock, [this] { return pending_ == 0; });
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
  }

 private:
  void Loop() {
    for (;;) {
      std::function<void()> job;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        cv_.wait(lock, [this] { return stop_ || !jobs_.empty(); });
        if (jobs_.empty()) return;
        job = std::move(jobs_.front());
        jobs_.pop_front();
      }
      try {
        job();
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!error_) error_ = std::current_exception();
      }
      {
        std::lock_guard<std::mutex> lock(mutex_);
        --pending_;
      }
      done_cv_.notify_all();
    }
  }
  std::mutex mutex_;
  std::condition_variable cv_, done_cv_;
  std::deque<std::function<void()>> jobs_;
  int pending_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
  std::thread thread_;
};

// Exact sight lines through the twin's state: everything but marker spheres.
class SimSource::RayOracle : public sim::OcclusionOracle {
 public:
  RayOracle(const mjModel* m, const mjData* d) : m_(m), d_(d) {}
  void Focus(const Eigen::Vector3d& eye, const Eigen::Vector3d& centre, double radius) override {
    cone_.emplace(m_, d_, eye, centre, radius);
  }
  double FirstHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) override {
    return cone_ ? cone_->FirstHit(origin, dir) : sim::FirstSurfaceHit(m_, d_, origin, dir);
  }

 private:
  const mjModel* m_;
  const mjData* d_;
  std::optional<sim::SightCone> cone_;
};

// One frame set on its way through the pipeline: its state (a copy of the twin's, which has
// moved on), its GL views, its truth, and the frames being formed.
struct SimSource::Slot {
  explicit Slot(const mjModel* m) : model(m), data(mj_makeData(m)), oracle(m, data) {}
  ~Slot() { mj_deleteData(data); }
  const mjModel* model;
  mjData* data;
  RayOracle oracle;
  FrameSet set;
  sim::GroundTruthFrame truth;
  std::vector<sim::GlView> views;
  std::vector<sim::MarkerExposure> exposures;
};

SimSource::SimSource(const sim::HumanoidModel& model, std::unique_ptr<sim::Motion> motion,
                     const recon::Rig& rig, const SimSourceOptions& options)
    : rig_(rig), options_(options), twin_(model, std::move(motion), rig, options.twin) {
  for (const recon::RigCamera& cam : rig.cameras) formers_.emplace_back(cam, options.image);
  renderer_ =
      std::make_unique<sim::SceneRenderer>(model.model(), options.gl, rig, options.image.gl_scale);
  for (auto& slot : slots_) slot = std::make_unique<Slot>(model.model());
  worker_ = std::make_unique<Worker>();
}

SimSource::~SimSource() {
  try {
    worker_->Wait();
  } catch (...) {
  }
}

bool SimSource::Prepare(Slot* slot) {
  if (started_) {
    if (!twin_.Advance()) return false;
  } else {
    while (twin_.time_s() + 1e-9 < options_.start_time_s) {
      if (!twin_.Advance()) return false;
    }
    started_ = true;
  }
  slot->truth = twin_.Truth(/*with_views=*/false);
  FrameSet& set = slot->set;
  set.frame_id = slot->truth.frame_id;
  set.timestamp_s = slot->truth.time_s;
  set.frames.resize(rig_.cameras.size());
  // The sphere sweeps from p - v e/2 to p + v e/2 during the exposure.
  slot->exposures.resize(slot->truth.marker_world.size());
  const double half = 0.5 * options_.exposure_s;
  for (size_t k = 0; k < slot->exposures.size(); ++k) {
    slot->exposures[k].start = slot->truth.marker_world[k] - slot->truth.marker_velocity[k] * half;
    slot->exposures[k].end = slot->truth.marker_world[k] + slot->truth.marker_velocity[k] * half;
    slot->exposures[k].radius_m = twin_.model().marker_radius(static_cast<int>(k));
  }
  renderer_->RenderAll(twin_.data(), &slot->views);
  mj_copyData(slot->data, slot->model, twin_.data());
  return true;
}

void SimSource::Launch(Slot* slot) {
  if (options_.ground_truth_views) {
    worker_->Submit([this, slot] {
      slot->truth.views =
          sim::ObserveMarkers(twin_.model(), slot->data, rig_, slot->truth.marker_world);
    });
  }
  for (size_t c = 0; c < rig_.cameras.size(); ++c) {
    Frame& frame = slot->set.frames[c];
    frame.camera = static_cast<int>(c);
    frame.frame_id = slot->set.frame_id;
    frame.timestamp_s = slot->set.timestamp_s;
    worker_->Submit([this, c, slot, &frame] {
      formers_[c].Form(slot->views[c], slot->exposures,
                       sim::FrameNoiseSeed(options_.seed, frame.frame_id, static_cast<int>(c)),
                       &frame.image, &slot->oracle);
    });
  }
}

std::optional<FrameSet> SimSource::Next() {
  // Pipelined: while the worker forms the images (and truth) of set n, this thread steps the
  // twin and runs the GL pass of set n + 1.
  if (!in_flight_) {
    if (finished_ || !Prepare(slots_[0].get())) return std::nullopt;
    in_flight_ = slots_[0].get();
    Launch(in_flight_);
  }
  Slot* next = in_flight_ == slots_[0].get() ? slots_[1].get() : slots_[0].get();
  const bool have_next = !finished_ && Prepare(next);
  finished_ = !have_next;
  worker_->Wait();
  Slot* done = in_flight_;
  FrameSet out = std::move(done->set);
  truth_ = std::move(done->truth);
  in_flight_ = have_next ? next : nullptr;
  if (in_flight_) Launch(in_flight_);
  return out;
}

}  // namespace mocap::capture
