#include "ik/test_motion_samples.h"

#include <random>

#include "core/random_draws.h"
#include "sim/test_support.h"

namespace mocap::ik {

std::vector<Sample> SampleMotion(const sim::HumanoidModel& model,
                                 const std::vector<sim::ClipSpec>& clips,
                                 const sim::StartPlacement& start, double step_s, double noise_m,
                                 uint64_t seed, double from_s) {
  const mjModel* m = model.model();
  mjData* d = mj_makeData(m);
  const auto motion = sim::MakeMotionSequence(m, clips, start);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, noise_m);
  std::vector<Sample> out;
  for (double t = from_s; t <= motion->duration_s(); t += step_s) {
    motion->Sample(t, d->qpos);
    mj_kinematics(m, d);
    Sample s;
    s.qpos.assign(d->qpos, d->qpos + m->nq);
    for (int i = 0; i < model.markers().size(); ++i) {
      const mjtNum* p = d->geom_xpos + 3 * model.marker_geom(i);
      s.frame.position.push_back(Eigen::Vector3d(p[0], p[1], p[2]) + Draw3(noise, rng));
      s.frame.weight.push_back(1.0);
    }
    out.push_back(std::move(s));
  }
  mj_deleteData(d);
  return out;
}

std::vector<sim::ClipSpec> Library() {
  return {{"walk", 2.0, 1.2, 3},  {"arm_circles", 2.0, 1.0, 4}, {"reach_across", 2.0, 1.0, 5},
          {"squat", 2.0, 1.0, 6}, {"turn", 2.0, 1.0, 7},        {"jumping_jacks", 2.0, 1.0, 8},
          {"crouch", 2.0, 1.0, 9}};
}

scenarios::JointMetrics Score(const sim::HumanoidModel& model, const Figure& figure,
                              const std::vector<Sample>& samples, const IkOptions& options) {
  FigureSolver solver(figure, options);
  scenarios::JointScorer scorer(model.model(), figure);
  for (const Sample& s : samples) scorer.Add(s.qpos.data(), solver.Solve(s.frame), s.frame);
  return scorer.Metrics();
}

MarkerSet StandardMarkers() { return MarkerSet::Load(sim::RepoRoot() + "/models/markers.yaml"); }

}  // namespace mocap::ik
