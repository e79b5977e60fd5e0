#include "plan/planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <sstream>

#include "core/error.h"

namespace mocap::plan {
namespace {

// One camera's free parameters: which mount, where on it (plan/room.h's MountPoint), where in
// the volume's bounding box it aims (0..1 per axis), which lens.
struct Gene {
  int mount = 0;
  Eigen::Vector3d where = Eigen::Vector3d::Constant(0.5);
  Eigen::Vector3d aim = Eigen::Vector3d::Constant(0.5);
  int lens = 0;
};

// The refinement's schedule: steps in the genes' 0..1 units.
constexpr double kFirstStep = 0.25, kLastStep = 0.008, kShrink = 0.7;
constexpr int kTriesPerCamera = 4, kMaxRounds = 40;
constexpr double kLensSwitch = 0.15, kMountSwitch = 0.08;  // chances per move

PlannedCamera CameraOf(const Room& room, const Gene& g, int index) {
  PlannedCamera c;
  c.name = "cam" + std::to_string(index);
  c.lens = g.lens;
  c.position = MountPoint(room, room.mounts[g.mount], g.where);
  const CaptureVolume& v = room.volume;
  c.look_at = v.centre + v.half_size.cwiseProduct(2 * g.aim - Eigen::Vector3d::Ones());
  return c;
}

// Walls and trusses wrap round; other coordinates stop at their ends.
Eigen::Vector3d Move(const Mount& mount, const Eigen::Vector3d& where,
                     const Eigen::Vector3d& step) {
  Eigen::Vector3d w = where + step;
  const bool loop = mount.kind == Mount::Kind::kWalls || mount.kind == Mount::Kind::kTruss;
  if (loop && mount.walls.empty()) {
    w.x() -= std::floor(w.x());
  }
  return w.cwiseMax(0).cwiseMin(1);
}

std::string Summary(const Prediction& p) {
  std::ostringstream s;
  s.precision(3);
  s << "coverage " << 100 * p.coverage_share << "% (" << p.uncovered << " of " << p.volume_points
    << " points under the views needed), markers seen " << 100 * p.marker_share << "%, bound p99 "
    << p.worst_rmse_mm << " mm, max " << p.max_rmse_mm << " mm, RMS " << p.mean_rmse_mm << " mm";
  return s.str();
}

class Search {
 public:
  Search(const Room& room, const Samples& samples, int cameras, uint64_t seed)
      : room_(room), evaluator_(room, samples, cameras), genes_(cameras), rng_(seed) {}

  // A start: the cameras evenly over the mounts' lengths (random phase, heights high in their
  // range), aimed near the volume's centre, lenses drawn.
  void Start() {
    std::uniform_real_distribution<double> unit(0, 1);
    const int n = static_cast<int>(genes_.size()), mounts = static_cast<int>(room_.mounts.size());
    const double phase = unit(rng_);
    for (int i = 0; i < n; ++i) {
      Gene& g = genes_[i];
      const double slot = (i + phase) / n * mounts;  // mounts share the cameras evenly
      g.mount = std::min(mounts - 1, static_cast<int>(slot));
      g.where = Eigen::Vector3d(slot - g.mount, 0.5 + 0.5 * unit(rng_), unit(rng_));
      g.aim = Eigen::Vector3d(0.5, 0.5, 0.4) +
              0.1 * Eigen::Vector3d(unit(rng_) - 0.5, unit(rng_) - 0.5, unit(rng_) - 0.5);
      g.lens = static_cast<int>(unit(rng_) * room_.lenses.size()) %
               static_cast<int>(room_.lenses.size());
      for (int tries = 0; tries < 50 && !Allowed(g); ++tries)
        g.where = Eigen::Vector3d(unit(rng_), unit(rng_), unit(rng_));
      evaluator_.Set(i, CameraOf(room_, g, i));
    }
    best_ = evaluator_.Evaluate();
  }

  // Moves one camera at a time while moves pay, shrinking the step.
  void Refine(double first_step) {
    std::normal_distribution<double> normal(0, 1);
    std::uniform_real_distribution<double> unit(0, 1);
    const int n = static_cast<int>(genes_.size());
    double step = first_step;
    for (int round = 0; round < kMaxRounds && step >= kLastStep; ++round) {
      int kept = 0;
      for (int i = 0; i < n; ++i) {
        for (int t = 0; t < kTriesPerCamera; ++t) {
          Gene g = genes_[i];
          if (room_.mounts.size() > 1 && unit(rng_) < kMountSwitch) {
            g.mount = static_cast<int>(unit(rng_) * room_.mounts.size()) %
                      static_cast<int>(room_.mounts.size());
            g.where = Eigen::Vector3d(unit(rng_), unit(rng_), unit(rng_));
          } else {
            g.where = Move(room_.mounts[g.mount], g.where,
                           step * Eigen::Vector3d(normal(rng_), normal(rng_), normal(rng_)));
          }
          g.aim = (g.aim + step * Eigen::Vector3d(normal(rng_), normal(rng_), normal(rng_)))
                      .cwiseMax(0)
                      .cwiseMin(1);
          if (room_.lenses.size() > 1 && unit(rng_) < kLensSwitch) {
            g.lens = static_cast<int>(unit(rng_) * room_.lenses.size()) %
                     static_cast<int>(room_.lenses.size());
          }
          if (!Allowed(g)) continue;
          evaluator_.Set(i, CameraOf(room_, g, i));
          ++tried_;
          const Prediction p = evaluator_.Evaluate();
          if (p.Better(best_)) {
            best_ = p;
            genes_[i] = g;
            ++kept;
          } else {
            evaluator_.Undo();
          }
        }
      }
      if (kept < std::max(1, n / 4)) step *= kShrink;
    }
  }

  bool Allowed(const Gene& g) const {
    return CameraPlaceAllowed(room_, MountPoint(room_, room_.mounts[g.mount], g.where));
  }
  const Prediction& best() const { return best_; }
  std::vector<PlannedCamera> Cameras() const {
    std::vector<PlannedCamera> c;
    for (size_t i = 0; i < genes_.size(); ++i)
      c.push_back(CameraOf(room_, genes_[i], static_cast<int>(i)));
    return c;
  }
  int64_t tried() const { return tried_; }

 private:
  const Room& room_;
  LayoutEvaluator evaluator_;
  std::vector<Gene> genes_;
  std::mt19937_64 rng_;
  Prediction best_;
  int64_t tried_ = 0;
};

}  // namespace

std::vector<PlannedCamera> RingBaseline(const Room& room, const Samples& samples, int cameras,
                                        RingLayout* layout) {
  const Eigen::Vector3d centre = room.volume.centre;
  RingLayout ring;
  ring.radius_m = DistanceToWalls(room, centre.head<2>()) - 0.05;
  double low = room.height_m, high = 0;
  for (const Mount& m : room.mounts) {
    low = std::min(low, m.low_m);
    high = std::max(high, m.high_m);
  }
  std::vector<PlannedCamera> best;
  Prediction best_p;
  for (int lens = 0; lens < static_cast<int>(room.lenses.size()); ++lens) {
    for (int k = 0; k <= 8; ++k) {
      const double h = low + (high - low) * k / 8;
      for (double phase : {0.0, 0.5}) {
        std::vector<PlannedCamera> ringed;
        for (int i = 0; i < cameras; ++i) {
          const double a = 2 * M_PI * (i + phase) / cameras;
          PlannedCamera c;
          c.name = "ring" + std::to_string(i);
          c.lens = lens;
          c.position = Eigen::Vector3d(centre.x() + ring.radius_m * std::cos(a),
                                       centre.y() + ring.radius_m * std::sin(a), h);
          c.look_at = centre;
          ringed.push_back(c);
        }
        const Prediction p = Predict(room, samples, ringed);
        if (best.empty() || p.Better(best_p)) {
          best = ringed;
          best_p = p;
          ring.height_m = h;
          ring.lens = lens;
        }
      }
    }
  }
  if (layout) *layout = ring;
  return best;
}

StudioPlan PlanStudio(const Room& room, const PlanOptions& options) {
  if (options.cameras < 2 || options.cameras > 64)
    throw InputError("--cameras: expected 2 to 64 cameras");
  if (options.starts < 1 || options.starts > 100) throw InputError("starts: expected 1 to 100");
  const auto t0 = std::chrono::steady_clock::now();
  StudioPlan plan;
  plan.samples = SampleRoom(room);
  const Samples& samples = plan.samples;
  if (samples.volume.empty())
    throw InputError(room.file + ": volume: no grid point of it lies clear of the obstacles");
  auto say = [&](const std::string& line) {
    if (options.progress) options.progress(line);
  };
  say("sampled " + std::to_string(samples.volume.size()) + " volume points and " +
      std::to_string(samples.markers.size()) + " markers on subjects; " +
      std::to_string(options.starts) + " starts of " + std::to_string(options.cameras) +
      " cameras");
  Search search(room, samples, options.cameras, options.seed);
  std::vector<PlannedCamera> best;
  Prediction best_p;
  for (int s = 0; s < options.starts; ++s) {
    search.Start();
    search.Refine(kFirstStep);
    say("start " + std::to_string(s + 1) + "/" + std::to_string(options.starts) + ": " +
        Summary(search.best()));
    if (best.empty() || search.best().Better(best_p)) {
      best = search.Cameras();
      best_p = search.best();
    }
  }
  plan.cameras = best;
  plan.predicted = Predict(room, samples, plan.cameras, true);
  plan.layouts_tried = search.tried();
  plan.ring = RingBaseline(room, samples, options.cameras, &plan.ring_layout);
  plan.ring_predicted = Predict(room, samples, plan.ring, true);
  say("plan: " + Summary(plan.predicted));
  say("ring: " + Summary(plan.ring_predicted));
  plan.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return plan;
}

}  // namespace mocap::plan
