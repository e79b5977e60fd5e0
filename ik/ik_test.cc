// The figure, the closed-form IK, the refinement and the subject calibration, against the twin's
// own kinematics (MuJoCo forward kinematics of library motions, no rendering).

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/error.h"
#include "ik/figure.h"
#include "ik/figure_solver.h"
#include "ik/subject.h"
#include "scenarios/joint_score.h"
#include "sim/motion.h"
#include "sim/test_support.h"

namespace mocap::ik {
namespace {

constexpr double kRad = M_PI / 180.0;

struct Sample {
  std::vector<double> qpos;
  MarkerFrame frame;
};

// Frames of a motion sequence every `step_s`, markers from MuJoCo's kinematics plus noise.
std::vector<Sample> SampleMotion(const sim::HumanoidModel& model, const std::vector<sim::ClipSpec>& clips,
                                 const sim::StartPlacement& start, double step_s, double noise_m, uint64_t seed,
                                 double from_s = 0) {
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
      s.frame.position.emplace_back(p[0] + noise(rng), p[1] + noise(rng), p[2] + noise(rng));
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

scenarios::JointMetrics Score(const sim::HumanoidModel& model, const Figure& figure, const std::vector<Sample>& samples,
                              const IkOptions& options) {
  FigureSolver solver(figure, options);
  scenarios::JointScorer scorer(model.model(), figure);
  for (const Sample& s : samples) scorer.Add(s.qpos.data(), solver.Solve(s.frame), s.frame);
  return scorer.Metrics();
}

MarkerSet StandardMarkers() { return MarkerSet::Load(sim::RepoRoot() + "/models/markers.yaml"); }

TEST(Figure, IsTheTwinsTreeAndPlacesMarkersWhereMuJoCoDoes) {
  const auto model = sim::StandardModel();
  const mjModel* m = model->model();
  const Figure figure = Figure::Reference(model->markers());
  ASSERT_EQ(figure.segments.size(), 15u);
  EXPECT_EQ(figure.num_dofs(), 34);
  EXPECT_EQ(figure.num_dofs(), m->nv);
  EXPECT_EQ(figure.DofNames().size(), 34u);
  for (size_t s = 1; s < figure.segments.size(); ++s) {
    const Segment& seg = figure.segments[s];
    const int body = mj_name2id(m, mjOBJ_BODY, seg.name.c_str());
    ASSERT_GE(body, 0) << seg.name;
    EXPECT_EQ(m->body_parentid[body], mj_name2id(m, mjOBJ_BODY, figure.segments[seg.parent].name.c_str())) << seg.name;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(m->body_pos[3 * body + k], seg.offset[k], 1e-12) << seg.name;
    const int joint = mj_name2id(m, mjOBJ_JOINT, seg.joint.c_str());
    ASSERT_GE(joint, 0) << seg.joint;
    if (seg.kind == JointKind::kHinge || seg.kind == JointKind::kTwoHinges) {
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(m->jnt_axis[3 * joint + k], seg.axis[k], 1e-12) << seg.joint;
      EXPECT_NEAR(m->jnt_range[2 * joint], seg.lower, 1e-9) << seg.joint;
    }
    EXPECT_NEAR(m->jnt_range[2 * joint + 1], seg.upper, 1e-9) << seg.joint;
  }
  const auto samples = SampleMotion(*model, Library(), {}, 0.05, 0.0, 1);
  double worst = 0;
  for (const Sample& s : samples) {
    const PoseInWorld placed = figure.Place(scenarios::TruePose(m, figure, s.qpos.data()));
    for (size_t i = 0; i < placed.marker.size(); ++i) worst = std::max(worst, (placed.marker[i] - s.frame.position[i]).norm());
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(Figure, DofsUseIntrinsicXyzAnglesAndHingeTwists) {
  const Eigen::Vector3d angles(0.3, -0.5, 1.1);
  EXPECT_LT((XyzAngles(FromXyzAngles(angles)) - angles).norm(), 1e-12);
  EXPECT_NEAR(TwistAngle(Eigen::Quaterniond(Eigen::AngleAxisd(-2.5, Eigen::Vector3d::UnitY())), Eigen::Vector3d::UnitY()), -2.5,
              1e-12);
}

// joints.csv holds Dofs; exporters turn them back into poses.
TEST(Figure, PoseFromDofsInvertsDofs) {
  const auto model = sim::StandardModel();
  const Figure figure = Figure::Reference(model->markers());
  const auto samples = SampleMotion(*model, Library(), {}, 0.2, 0.0, 1);
  ASSERT_GT(samples.size(), 20u);
  double worst = 0;
  for (const Sample& s : samples) {
    const Pose truth = scenarios::TruePose(model->model(), figure, s.qpos.data());
    const Pose back = Pose::FromDofs(figure, truth.Dofs(figure));
    const PoseInWorld a = figure.Place(truth), b = figure.Place(back);
    for (size_t i = 0; i < a.marker.size(); ++i) worst = std::max(worst, (a.marker[i] - b.marker[i]).norm());
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_THROW(Pose::FromDofs(figure, std::vector<double>(33, 0.0)), InputError);
}

TEST(FigureSolver, ClosedFormFollowsTheTwinsJointsFromExactMarkers) {
  const auto model = sim::StandardModel();
  const Figure figure = Figure::Reference(model->markers());
  const auto samples = SampleMotion(*model, Library(), {{0.3, -0.2}, 0.7}, 1.0 / 262, 0.0, 1);
  const scenarios::JointMetrics closed = Score(*model, figure, samples, {});
  IkOptions refine;
  refine.refine = true;
  const scenarios::JointMetrics refined = Score(*model, figure, samples, refine);
  std::cout << "exact markers, " << samples.size() << " frames: closed form mean " << closed.rmse_deg_mean << " deg, max "
            << closed.rmse_deg_max << " (" << closed.worst_joint << "), root " << closed.root_position_rmse_mm
            << " mm, residual rms " << closed.marker_rms_mm << " max " << closed.marker_max_mm << " mm; refined mean "
            << refined.rmse_deg_mean << " max " << refined.rmse_deg_max << " (" << refined.worst_joint << "), residual rms "
            << refined.marker_rms_mm << " max " << refined.marker_max_mm << " mm\n";
  for (const auto& [name, deg] : closed.per_joint_deg) std::cout << "  " << name << " " << deg << "\n";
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
  std::cout << "0.3 mm noise: mean " << noisy.rmse_deg_mean << " deg, max " << noisy.rmse_deg_max << " (" << noisy.worst_joint
            << "), residual rms " << noisy.marker_rms_mm << " mm\n";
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
      worst_gap_deg = std::max(worst_gap_deg, Eigen::AngleAxisd(truth.rotation[foot].conjugate() * r.pose.rotation[foot]).angle() / kRad);
    }
  }
  EXPECT_EQ(refined_gap, 60);
  EXPECT_LT(refined_full, 40);  // exact markers: the closed form is within 5 mm almost always
  // With the toe hidden, heel and ankle (and the knee's axis) still give the foot.
  EXPECT_LT(worst_gap_deg, 5.0);
  std::cout << "refined " << refined_full << " of 340 full frames, " << refined_gap << " of 60 with the toe hidden; foot within "
            << worst_gap_deg << " deg\n";
}

TEST(Subject, StartPoseGivesSegmentLengthsOfEverySize) {
  for (const double height : {1.5, 1.7, 2.0}) {
    const auto model = sim::StandardModel(height);
    const Figure reference = Figure::Reference(model->markers());
    const auto tpose = SampleMotion(*model, {{"walk", 1.0, 1.0, 1}}, {{-0.5, 0.8}, 2.4}, 1.0 / 262, 0.0003, 3);
    std::vector<MarkerFrame> still, rom;
    for (size_t i = 0; i < tpose.size(); ++i) (i < 200 ? still : rom).push_back(tpose[i].frame);
    const SubjectCalibration subject = CalibrateSubject(reference, still, {});
    EXPECT_NEAR(subject.scale, height / 1.70, 0.01);
    const mjModel* m = model->model();
    double worst = 0;
    for (size_t s = 1; s < reference.segments.size(); ++s) {
      const int body = mj_name2id(m, mjOBJ_BODY, reference.segments[s].name.c_str());
      const double truth = Eigen::Vector3d(m->body_pos[3 * body], m->body_pos[3 * body + 1], m->body_pos[3 * body + 2]).norm();
      worst = std::max(worst, std::abs(subject.figure.Length(static_cast<int>(s)) - truth));
    }
    std::cout << height << " m: segment lengths within " << worst * 1000 << " mm\n";
    EXPECT_LT(worst, 0.005) << height;
    // Its IK on a motion it has not seen.
    const auto test = SampleMotion(*model, {{"reach_across", 2.0, 1.0, 4}, {"squat", 2.0, 1.0, 5}}, {{0.2, 0.1}, -1.0}, 1.0 / 262,
                                   0.0003, 4);
    const scenarios::JointMetrics j = Score(*model, subject.figure, test, {});
    std::cout << height << " m: mean " << j.rmse_deg_mean << " max " << j.rmse_deg_max << " (" << j.worst_joint << ") root "
              << j.root_position_rmse_mm << " mm\n";
    EXPECT_LT(j.rmse_deg_mean, 1.0);
    EXPECT_LT(j.rmse_deg_max, 3.0);
    EXPECT_LT(j.root_position_rmse_mm, 5.0);
  }
}

// Markers the start pose did not see (a studio where one camera alone sees them): up to two,
// on different segments, are placed where the fitted reference has them; the figure still
// solves a motion it has not seen within the targets. A third is refused by name. (The twin's
// markers sit where the scaled reference puts them, so this shows the mechanism, not how far a
// real subject's marker placement strays from the reference's.)
TEST(Subject, StartPoseMissingAMarkerOrTwoIsStillMeasured) {
  const auto model = sim::StandardModel(1.8);
  const Figure reference = Figure::Reference(model->markers());
  std::vector<MarkerFrame> tpose;
  for (const auto& s : SampleMotion(*model, {}, {}, 1.0 / 262, 0.0003, 9)) tpose.push_back(s.frame);
  std::mt19937_64 rng(2);
  for (int trial = 0; trial < 5; ++trial) {
    // Two markers of different segments, drawn at random.
    std::uniform_int_distribution<int> pick(0, static_cast<int>(reference.markers.size()) - 1);
    int a = pick(rng), b = pick(rng);
    while (reference.markers[b].segment == reference.markers[a].segment) b = pick(rng);
    std::vector<MarkerFrame> hidden = tpose;
    for (MarkerFrame& f : hidden) f.weight[a] = f.weight[b] = 0;
    const SubjectCalibration subject = CalibrateSubject(reference, hidden, {});
    EXPECT_EQ(subject.placed_from_reference.size(), 2u);
    const auto test = SampleMotion(*model, {{"reach_across", 2.0, 1.0, 4}, {"walk", 2.0, 1.0, 5}}, {{0.2, 0.1}, -1.0}, 1.0 / 262,
                                   0.0003, 4);
    const scenarios::JointMetrics j = Score(*model, subject.figure, test, {});
    std::cout << reference.markers[a].name << " and " << reference.markers[b].name << " hidden: mean " << j.rmse_deg_mean
              << " deg, max " << j.rmse_deg_max << " (" << j.worst_joint << ")\n";
    EXPECT_LT(j.rmse_deg_mean, 1.5);
  }
  std::vector<MarkerFrame> three = tpose;
  for (MarkerFrame& f : three) f.weight[0] = f.weight[10] = f.weight[20] = 0;
  try {
    CalibrateSubject(reference, three, {});
    FAIL() << "measured a start pose missing three markers";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("measured in only 0 of"), std::string::npos) << e.what();
  }
}

TEST(Subject, RangeOfMotionPlacesHipsAndShouldersFunctionally) {
  const auto model = sim::StandardModel(1.85);
  const Figure reference = Figure::Reference(model->markers());
  const auto still = SampleMotion(*model, {}, {}, 1.0 / 262, 0.0003, 5);
  const auto moving = SampleMotion(*model, {{"range_of_motion", 4.0, 1.0, 1}}, {}, 2.0 / 262, 0.0003, 6,
                                   sim::kStartPoseHoldS);
  std::vector<MarkerFrame> tpose, rom;
  for (const auto& s : still) tpose.push_back(s.frame);
  for (const auto& s : moving) rom.push_back(s.frame);
  const SubjectCalibration subject = CalibrateSubject(reference, tpose, rom);
  for (const char* joint : {"hip_l", "hip_r", "shoulder_l", "shoulder_r"}) {
    EXPECT_NE(std::find(subject.functional.begin(), subject.functional.end(), joint), subject.functional.end()) << joint;
  }
  const double scale = 1.85 / 1.70;
  for (const char* seg : {"thigh_l", "upperarm_r", "shank_l", "forearm_r"}) {
    const int s = reference.Find(seg);
    EXPECT_NEAR(subject.figure.Length(s), reference.Length(s) * scale, 0.005) << seg;
  }
}

TEST(Subject, FileRoundTripsAndRefusesAnotherMarkerSet) {
  const auto model = sim::StandardModel(1.6);
  const Figure reference = Figure::Reference(model->markers());
  std::vector<MarkerFrame> tpose;
  for (const auto& s : SampleMotion(*model, {}, {}, 1.0 / 262, 0.0003, 7)) tpose.push_back(s.frame);
  const SubjectCalibration subject = CalibrateSubject(reference, tpose, {});
  const std::string dir = ::testing::TempDir();
  const std::string path = dir + "/subject.yaml";
  SaveSubject(subject, path);
  const SubjectCalibration back = LoadSubject(path, model->markers());
  for (size_t s = 0; s < reference.segments.size(); ++s) {
    EXPECT_LT((back.figure.segments[s].offset - subject.figure.segments[s].offset).norm(), 1e-8);
  }
  for (size_t m = 0; m < reference.markers.size(); ++m) {
    EXPECT_LT((back.figure.markers[m].offset - subject.figure.markers[m].offset).norm(), 1e-8);
  }
  MarkerSet other = model->markers();
  other.name = "other_set";
  try {
    LoadSubject(path, other);
    FAIL() << "accepted a subject of another marker set";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'mocap27', not 'other_set'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("subject.yaml:"), std::string::npos) << e.what();
  }
  MarkerSet renamed = model->markers();
  renamed.markers[19].name = "LKNEE";
  try {
    LoadSubject(path, renamed);
    FAIL() << "accepted a subject whose markers differ";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("marker 'LKNE' is not in marker set"), std::string::npos) << e.what();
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
  std::erase_if(markers.markers, [](const MarkerSpec& m) { return m.body == "pelvis" && m.name != "LASI"; });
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
