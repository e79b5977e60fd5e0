// The closed-form IK and its refinement against the twin's own kinematics of library motions;
// marker sets it cannot solve.

#include "ik/figure_solver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/error.h"
#include "ik/figure.h"
#include "ik/subject.h"
#include "ik/test_motion_samples.h"
#include "sim/test_support.h"

namespace mocap::ik {
namespace {

TEST(FigureSolver, ClosedFormFollowsTheTwinsJointsFromExactMarkers) {
  const auto model = sim::StandardModel();
  const Figure figure = Figure::Reference(model->markers());
  const auto samples = SampleMotion(*model, Library(), {{0.3, -0.2}, 0.7}, 1.0 / 262, 0.0, 1);
  const scenarios::JointMetrics closed = Score(*model, figure, samples, {});
  IkOptions refine;
  refine.refine = true;
  const scenarios::JointMetrics refined = Score(*model, figure, samples, refine);
  std::cout << "exact markers, " << samples.size() << " frames: closed form mean "
            << closed.rmse_deg_mean << " deg, max " << closed.rmse_deg_max << " ("
            << closed.worst_joint << "), root " << closed.root_position_rmse_mm
            << " mm, residual rms " << closed.marker_rms_mm << " max " << closed.marker_max_mm
            << " mm; refined mean " << refined.rmse_deg_mean << " max " << refined.rmse_deg_max
            << " (" << refined.worst_joint << "), residual rms " << refined.marker_rms_mm << " max "
            << refined.marker_max_mm << " mm\n";
  for (const auto& [name, deg] : closed.per_joint_deg)
    std::cout << "  " << name << " " << deg << "\n";
  EXPECT_LT(closed.rmse_deg_mean, 1.0);
  EXPECT_LT(closed.rmse_deg_max, 3.0);
  EXPECT_LT(closed.root_position_rmse_mm, 5.0);
  EXPECT_LT(closed.marker_rms_mm, 2.0);
  EXPECT_LT(closed.marker_max_mm, 10.0);
  EXPECT_LT(refined.rmse_deg_mean, 0.05);
  EXPECT_LT(refined.marker_rms_mm, 0.01);
  EXPECT_EQ(closed.held_joints, 0);
}

TEST(FigureSolver, NoisyAndMissingMarkers) {
  const auto model = sim::StandardModel();
  const Figure figure = Figure::Reference(model->markers());
  auto samples = SampleMotion(*model, Library(), {}, 1.0 / 262, 0.0003, 2);
  const scenarios::JointMetrics noisy = Score(*model, figure, samples, {});
  // Each limb loses its end's markers for a while: the joint holds, the figure stays whole.
  const int fin = model->markers().Find("LFIN");
  ASSERT_GE(fin, 0);
  for (size_t i = 100; i < 160; ++i) samples[i].frame.weight[fin] = 0;
  FigureSolver solver(figure, {});
  int held = 0;
  for (size_t i = 0; i < 200; ++i) held += solver.Solve(samples[i].frame).held_joints;
  std::cout << "0.3 mm noise: mean " << noisy.rmse_deg_mean << " deg, max " << noisy.rmse_deg_max
            << " (" << noisy.worst_joint << "), residual rms " << noisy.marker_rms_mm << " mm\n";
  EXPECT_LT(noisy.rmse_deg_mean, 1.0);
  EXPECT_LT(noisy.rmse_deg_max, 3.0);
  EXPECT_EQ(held, 60);
}

TEST(FigureSolver, RefinesOnlyFramesThatNeedIt) {
  const auto model = sim::StandardModel();
  const Figure figure = Figure::Reference(model->markers());
  auto samples = SampleMotion(*model, Library(), {}, 1.0 / 262, 0.0, 3);
  samples.resize(400);
  const int toe = model->markers().Find("RTOE");
  for (size_t i = 200; i < 260; ++i) samples[i].frame.weight[toe] = 0;
  IkOptions options;
  options.refine = true;
  options.refine_only_when_needed = true;
  FigureSolver solver(figure, options);
  int refined_full = 0, refined_gap = 0;
  double worst_gap_deg = 0;
  for (size_t i = 0; i < samples.size(); ++i) {
    const IkResult r = solver.Solve(samples[i].frame);
    const bool gap = i >= 200 && i < 260;
    (gap ? refined_gap : refined_full) += r.iterations > 0;
    if (gap) {
      const Pose truth = scenarios::TruePose(model->model(), figure, samples[i].qpos.data());
      const int foot = figure.Find("foot_r");
      worst_gap_deg = std::max(
          worst_gap_deg,
          Eigen::AngleAxisd(truth.rotation[foot].conjugate() * r.pose.rotation[foot]).angle() /
              kRad);
    }
  }
  EXPECT_EQ(refined_gap, 60);
  EXPECT_LT(refined_full, 40);  // exact markers: the closed form is within 5 mm almost always
  // With the toe hidden, heel and ankle (and the knee's axis) still give the foot.
  EXPECT_LT(worst_gap_deg, 5.0);
  std::cout << "refined " << refined_full << " of 340 full frames, " << refined_gap
            << " of 60 with the toe hidden; foot within " << worst_gap_deg << " deg\n";
}

// The placement spread against the spread itself: seen markers shaken by noise, the figure
// refined on them, every marker's place (seen and hidden) scattering as the spread says, in
// random frames with random markers hidden. A hand without its markers: no bound at all.
TEST(FigureSolver, PlacementSpreadIsHowFarNoiseMovesEachMarkersPlace) {
  const auto model = sim::StandardModel();
  const Figure figure = Figure::Reference(model->markers());
  const auto samples = SampleMotion(*model, Library(), {}, 0.1, 0.0, 3);
  IkOptions options;
  options.refine = true;
  options.max_iterations = 50;  // converged, to compare with the linearized spread
  // The joints' limits opened: at a limit (a straight knee) the refinement is no longer the
  // plain least squares the spread linearizes.
  Figure open = figure;
  for (Segment& s : open.segments) {
    s.lower = s.lower2 = -M_PI;
    s.upper = s.upper2 = M_PI;
  }
  FigureSolver solver(open, options);
  std::mt19937 rng(14);
  constexpr double kNoiseM = 0.0001;
  constexpr int kTrials = 200;
  const int markers = static_cast<int>(figure.markers.size());
  double worst_ratio = 1, best_ratio = 1;
  for (int draw = 0; draw < 8; ++draw) {
    const size_t pick = std::uniform_int_distribution<size_t>(0, samples.size() - 1)(rng);
    MarkerFrame frame = samples[pick].frame;
    const int hidden = std::uniform_int_distribution<int>(1, 3)(rng);
    for (int h = 0; h < hidden; ++h)
      frame.weight[std::uniform_int_distribution<int>(0, markers - 1)(rng)] = 0;
    solver.Reset();
    const Pose pose = solver.Solve(frame).pose;
    const PoseInWorld placed = open.Place(pose);
    const std::vector<double> spread = PlacementSpread(open, pose, frame);
    std::vector<double> sum2(markers, 0);
    std::normal_distribution<double> noise(0, kNoiseM);
    for (int t = 0; t < kTrials; ++t) {
      MarkerFrame shaken = frame;
      for (Eigen::Vector3d& p : shaken.position) {
        const double dx = noise(rng), dy = noise(rng), dz = noise(rng);
        p += Eigen::Vector3d(dx, dy, dz);
      }
      const PoseInWorld again = open.Place(solver.Refine(pose, shaken));
      for (int m = 0; m < markers; ++m)
        sum2[m] += (again.marker[m] - placed.marker[m]).squaredNorm();
    }
    for (int m = 0; m < markers; ++m) {
      if (spread[m] > 100) continue;  // no seen marker moves its joints: the refinement holds it
      const double ratio = std::sqrt(sum2[m] / kTrials) / (kNoiseM * spread[m]);
      worst_ratio = std::max(worst_ratio, ratio);
      best_ratio = std::min(best_ratio, ratio);
      EXPECT_NEAR(ratio, 1.0, 0.3)
          << "draw " << draw << ", " << figure.markers[m].name
          << (frame.weight[m] > 0 ? " seen" : " hidden") << ", spread " << spread[m];
    }
  }
  std::cout << "scatter against noise x spread: " << best_ratio << " to " << worst_ratio << "\n";
  MarkerFrame handless = samples[0].frame;
  handless.weight[model->markers().Find("LFIN")] = 0;
  solver.Reset();
  const std::vector<double> spread = PlacementSpread(open, solver.Solve(handless).pose, handless);
  EXPECT_GT(spread[model->markers().Find("LFIN")], 100.0);
  EXPECT_LT(spread[model->markers().Find("RFIN")], 2.0);
}

// A rotation prior on a joint: where no seen marker holds it (the hand without its marker), the
// refinement takes the prior's angle and the spread is the prior's; where its marker is seen
// and the prior is loose, the markers win. Random frames, random prior angles.
TEST(FigureSolver, RotationPriorHoldsAJointOnlyWhereNoMarkerDoes) {
  const auto model = sim::StandardModel();
  const Figure figure = Figure::Reference(model->markers());
  const auto samples = SampleMotion(*model, Library(), {}, 0.1, 0.0, 5);
  IkOptions options;
  options.refine = true;
  options.max_iterations = 30;
  FigureSolver solver(figure, options);
  const int hand = figure.Find("hand_l");
  const int fin = model->markers().Find("LFIN");
  ASSERT_GE(hand, 0);
  ASSERT_EQ(figure.segments[hand].kind, JointKind::kHinge);
  const Eigen::Vector3d axis = figure.segments[hand].axis;
  std::mt19937 rng(15);
  constexpr double kNoiseM = 0.0002, kSigmaRad = 0.01;
  for (int draw = 0; draw < 6; ++draw) {
    const MarkerFrame seen =
        samples[std::uniform_int_distribution<size_t>(0, samples.size() - 1)(rng)].frame;
    solver.Reset();
    const Pose solved = solver.Solve(seen).pose;
    const double angle = TwistAngle(solved.rotation[hand], axis);
    RotationPrior prior{solved, std::vector<double>(figure.segments.size(), 0)};
    const double target = angle + std::uniform_real_distribution<double>(-0.3, 0.3)(rng);
    prior.target.rotation[hand] = Eigen::Quaterniond(Eigen::AngleAxisd(target, axis));
    prior.weight[hand] = kNoiseM * kNoiseM / (kSigmaRad * kSigmaRad);
    MarkerFrame handless = seen;
    handless.weight[fin] = 0;
    const Pose held = solver.Refine(solved, handless, nullptr, &prior);
    EXPECT_NEAR(TwistAngle(held.rotation[hand], axis), target, 1e-4) << "draw " << draw;
    const PoseSpread spread = SpreadOfPose(figure, held, handless, &prior);
    EXPECT_NEAR(kNoiseM * spread.rotation[hand], kSigmaRad, 0.1 * kSigmaRad) << "draw " << draw;
    EXPECT_GT(SpreadOfPose(figure, held, handless).rotation[hand], 100.0);  // no prior: unheld
    prior.weight[hand] = kNoiseM * kNoiseM;                                 // a prior of one radian
    const Pose marked = solver.Refine(solved, seen, nullptr, &prior);
    EXPECT_NEAR(TwistAngle(marked.rotation[hand], axis), angle, 0.01) << "draw " << draw;
  }
}

TEST(FigureSolver, NamesTheJointAMarkerSetCannotDetermine) {
  MarkerSet markers = StandardMarkers();
  std::erase_if(markers.markers, [](const MarkerSpec& m) { return m.name == "LFIN"; });
  try {
    FigureSolver solver(Figure::Reference(markers), {});
    FAIL() << "accepted a hand without markers";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("joint wrist_l"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'hand_l' has 0 markers"), std::string::npos) << e.what();
  }
  markers = StandardMarkers();
  std::erase_if(markers.markers,
                [](const MarkerSpec& m) { return m.body == "pelvis" && m.name != "LASI"; });
  EXPECT_THROW(FigureSolver(Figure::Reference(markers), {}), InputError);
  markers = StandardMarkers();
  markers.markers[0].body = "tail";
  try {
    Figure::Reference(markers);
    FAIL() << "accepted a marker on a body the figure lacks";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("LASI sits on 'tail'"), std::string::npos) << e.what();
  }
  IkOptions bad;
  bad.filled_weight = 2;
  EXPECT_NE(bad.Validate(), "");
}

}  // namespace
}  // namespace mocap::ik
