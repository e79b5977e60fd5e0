// Several subjects in the start pose at once (recon/subjects_tracker.h), on random draws: each
// labeled at its own mark from its own points, none of its labels on another's marker, and then
// followed as they sway.

#include "recon/subjects_tracker.h"

#include <gtest/gtest.h>

#include <random>

#include "recon/test_scene.h"

namespace mocap::recon {
namespace {

struct Placed {
  Eigen::Vector2d at;
  double heading = 0, scale = 1;
};

// The template of a subject of `scale` at `at`, facing `heading`, swayed `sway` m along x.
std::vector<Eigen::Vector3d> StartPose(const std::vector<Eigen::Vector3d>& tmpl, const Placed& p,
                                       double sway) {
  const Eigen::Matrix3d turn =
      Eigen::AngleAxisd(p.heading, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  std::vector<Eigen::Vector3d> out;
  for (const Eigen::Vector3d& m : tmpl)
    out.push_back(turn * (p.scale * m) + Eigen::Vector3d(p.at.x() + sway, p.at.y(), 0));
  return out;
}

TEST(SubjectsTracker, EachIsLabeledAtItsMarkAndNeverTakesAnothersMarkers) {
  const Scene& scene = TheScene();
  const int n = scene.set.size();
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> unit(0, 1);
  for (int draw = 0; draw < 4; ++draw) {
    // Two or three subjects 1.4 - 2.1 m tall, any heading, on marks 2.6 m apart about the
    // volume's centre; each mark as an operator gives it, within 0.2 m.
    const int subjects = 2 + draw % 2;
    const double turn = 2 * M_PI * unit(rng);
    std::vector<Placed> placed;
    std::vector<TrackerOptions> options(static_cast<size_t>(subjects));
    for (int k = 0; k < subjects; ++k) {
      const double angle = turn + 2 * M_PI * k / subjects;
      const double radius = subjects == 2 ? 1.3 : 1.5;
      Placed p{radius * Eigen::Vector2d(std::cos(angle), std::sin(angle)), 2 * M_PI * unit(rng),
               (1.4 + 0.7 * unit(rng)) / 1.70};
      placed.push_back(p);
      const double off = 0.2 * unit(rng), towards = 2 * M_PI * unit(rng);
      options[k].start_mark_m = p.at + off * Eigen::Vector2d(std::cos(towards), std::sin(towards));
      options[k].fps = scene.rig.fps;
    }
    SubjectsTracker tracker(scene.rig, scene.set, scene.tmpl, options);
    int labeled_right = 0, wrong = 0, frames = 0;
    for (int f = 0; f < 60; ++f) {
      std::vector<Eigen::Vector3d> truth;
      for (const Placed& p : placed) {
        const std::vector<Eigen::Vector3d> one = StartPose(scene.tmpl, p, 0.03 * std::sin(f * 0.1));
        truth.insert(truth.end(), one.begin(), one.end());
      }
      ObservationFrame frame = Observe(scene.rig, truth, 2, 100 * draw + f);
      frame.frame_id = f;
      const SubjectsFrame out = tracker.Track(frame);
      ASSERT_EQ(out.all.markers.size(), truth.size());
      ++frames;
      for (size_t i = 0; i < truth.size(); ++i) {
        const TrackedMarker& m = out.all.markers[i];
        if (m.state != MarkerState::kMeasured) continue;
        // Its own marker, or (wrong) any other's.
        size_t nearest = 0;
        for (size_t j = 1; j < truth.size(); ++j)
          if ((truth[j] - m.position).norm() < (truth[nearest] - m.position).norm()) nearest = j;
        if (nearest == i && (truth[i] - m.position).norm() < 0.005) {
          ++labeled_right;
        } else {
          ++wrong;
          ADD_FAILURE() << "draw " << draw << " frame " << f << ": subject " << i / n
                        << "'s marker " << i % n << " on subject " << nearest / n << "'s marker "
                        << nearest % n;
        }
      }
    }
    EXPECT_EQ(wrong, 0) << "draw " << draw;
    // Every subject labeled from the first frame (all markers in sight of every camera).
    EXPECT_GE(labeled_right, static_cast<int>(0.98 * frames * subjects * n)) << "draw " << draw;
  }
}

}  // namespace
}  // namespace mocap::recon
