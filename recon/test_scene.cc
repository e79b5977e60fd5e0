#include "recon/test_scene.h"

#include <random>

#include "core/random_draws.h"
#include "sim/studio.h"
#include "sim/test_support.h"

namespace mocap::recon {

const Scene& TheScene() {
  static const Scene scene = [] {
    Scene s;
    s.rig = sim::MakeRingRig({});
    s.set = MarkerSet::Load(sim::RepoRoot() + "/models/markers.yaml");
    s.tmpl = sim::StartPoseMarkerTemplate(sim::RepoRoot() + "/models", s.set);
    return s;
  }();
  return scene;
}

ObservationFrame Observe(const Rig& rig, const std::vector<Eigen::Vector3d>& points, int ghosts, uint64_t seed,
                         double noise_px) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, noise_px);
  std::uniform_real_distribution<double> u(0, 511);
  ObservationFrame f;
  f.cameras.resize(rig.cameras.size());
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    for (const Eigen::Vector3d& p : points) {
      const auto px = rig.cameras[c].Project(p);
      if (px && px->x() >= 0 && px->y() >= 0 && px->x() < 511 && px->y() < 511) {
        f.cameras[c].push_back({*px + Draw2(noise, rng), false, 1.0f});
      }
    }
    for (int k = 0; k < ghosts; ++k) f.cameras[c].push_back({Draw2(u, rng), false, 1.0f});
  }
  return f;
}

}  // namespace mocap::recon
