#include "recon/test_scene.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "core/random_draws.h"
#include "recon/image_light.h"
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

ObservationFrame Observe(const Rig& rig, const std::vector<Eigen::Vector3d>& points, int ghosts,
                         uint64_t seed, double noise_px) {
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

void GiveLight(const Rig& rig, const std::vector<Eigen::Vector3d>& markers, ObservationFrame* obs,
               const std::vector<std::pair<int, int>>& dim, double share) {
  for (size_t c = 0; c < obs->cameras.size(); ++c) {
    for (ImagePoint& p : obs->cameras[c]) {
      int nearest = -1;
      double best = 1e9;
      for (size_t m = 0; m < markers.size(); ++m) {
        const auto px = rig.cameras[c].Project(markers[m]);
        if (px && (*px - p.pixel).norm() < best) {
          best = (*px - p.pixel).norm();
          nearest = static_cast<int>(m);
        }
      }
      const bool is_dim =
          std::count(dim.begin(), dim.end(), std::make_pair(static_cast<int>(c), nearest)) > 0;
      p.intensity = static_cast<float>(1e-3 * ImageMagnification(rig.cameras[c], markers[nearest]) *
                                       (is_dim ? share : 1));
    }
  }
}

std::vector<TwoViewFrame> TrackTwoViewMarker(
    MarkerTracker* tracker, int lone, const Eigen::Vector3d& step_m, int frames, int from_frame,
    double noise_px, uint64_t seed,
    const std::function<ImagePoint(int camera, const Eigen::Vector2d& pixel)>& image) {
  const Scene& s = TheScene();
  std::vector<TwoViewFrame> out;
  for (int f = 0; f < frames; ++f) {
    std::vector<Eigen::Vector3d> pos;
    for (const auto& t : s.tmpl) pos.push_back(t + std::max(0, f - 100) * step_m);
    std::vector<Eigen::Vector3d> shown = pos;
    const bool two_views = f >= from_frame;
    if (two_views) shown.erase(shown.begin() + lone);
    ObservationFrame obs = Observe(s.rig, shown, 0, seed + f, noise_px);
    obs.frame_id = f;
    std::vector<RayView> views;
    for (int c = 0; two_views && c < 2; ++c) {
      const auto px = s.rig.cameras[c].Project(pos[lone]);
      if (!px) {
        ADD_FAILURE() << "camera " << c << " does not see marker " << lone << " at frame " << f;
        return out;
      }
      views.push_back({c, static_cast<int>(obs.cameras[c].size())});
      obs.cameras[c].push_back(image(c, *px));
    }
    TwoViewFrame frame;
    frame.tracked = tracker->Track(obs);
    frame.truth = pos[lone];
    if (two_views) frame.triangulated = TriangulateViews(PreparedFrame(s.rig, obs), views);
    out.push_back(std::move(frame));
  }
  return out;
}

}  // namespace mocap::recon
