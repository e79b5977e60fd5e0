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
  double FirstHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const override {
    return sim::FirstSurfaceHit(m_, d_, origin, dir);
  }

 private:
  const mjModel* m_;
  const mjData* d_;
};

SimSource::SimSource(const sim::HumanoidModel& model, std::unique_ptr<sim::Motion> motion,
                     const recon::Rig& rig, const SimSourceOptions& options)
    : rig_(rig), options_(options), twin_(model, std::move(motion), rig, options.twin) {
  int max_w = 0, max_h = 0;
  for (const recon::RigCamera& cam : rig.cameras) {
    max_w = std::max(max_w, cam.intrinsics.width);
    max_h = std::max(max_h, cam.intrinsics.height);
    formers_.emplace_back(cam, options.image);
  }
  renderer_ = std::make_unique<sim::SceneRenderer>(model.model(), options.gl, max_w, max_h);
  views_.resize(rig.cameras.size());
  worker_ = std::make_unique<Worker>();
  oracle_ = std::make_unique<RayOracle>(model.model(), twin_.data());
}

SimSource::~SimSource() {
  try {
    worker_->Wait();
  } catch (...) {
  }
}

std::optional<FrameSet> SimSource::Next() {
  if (started_ && !twin_.Advance()) return std::nullopt;
  if (!started_) {
    while (twin_.time_s() + 1e-9 < options_.start_time_s) {
      if (!twin_.Advance()) return std::nullopt;
    }
  }
  started_ = true;
  truth_ = twin_.Truth(/*with_views=*/false);
  FrameSet set;
  set.frame_id = truth_.frame_id;
  set.timestamp_s = truth_.time_s;
  set.frames.resize(rig_.cameras.size());
  // The sphere sweeps from p - v e/2 to p + v e/2 during the exposure.
  std::vector<sim::MarkerExposure> exposures(truth_.marker_world.size());
  const double half = 0.5 * options_.exposure_s;
  for (size_t k = 0; k < exposures.size(); ++k) {
    exposures[k].start = truth_.marker_world[k] - truth_.marker_velocity[k] * half;
    exposures[k].end = truth_.marker_world[k] + truth_.marker_velocity[k] * half;
    exposures[k].radius_m = twin_.model().marker_radius();
  }
  // The visibility truth (ray casting) overlaps the GL pass; both only read the state.
  if (options_.ground_truth_views) {
    worker_->Submit([this] {
      truth_.views = sim::ObserveMarkers(twin_.model(), twin_.data(), rig_, truth_.marker_world);
    });
  }
  for (size_t c = 0; c < rig_.cameras.size(); ++c) {
    renderer_->Render(twin_.data(), rig_.cameras[c], &views_[c]);
    Frame& frame = set.frames[c];
    frame.camera = static_cast<int>(c);
    frame.frame_id = set.frame_id;
    frame.timestamp_s = set.timestamp_s;
    worker_->Submit([this, c, &frame, &exposures] {
      formers_[c].Form(views_[c], exposures,
                       sim::FrameNoiseSeed(options_.seed, frame.frame_id, static_cast<int>(c)),
                       &frame.image, oracle_.get());
    });
  }
  worker_->Wait();
  return set;
}

}  // namespace mocap::capture
