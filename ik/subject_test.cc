// The subject calibration: segment lengths of every size from the start pose, missing markers,
// functional hips and shoulders from a range of motion, the subject file.

#include "ik/subject.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/error.h"
#include "ik/figure.h"
#include "ik/figure_solver.h"
#include "ik/test_motion_samples.h"
#include "sim/test_support.h"

namespace mocap::ik {
namespace {

TEST(Subject, StartPoseGivesSegmentLengthsOfEverySize) {
  for (const double height : {1.5, 1.7, 2.0}) {
    const auto model = sim::StandardModel(height);
    const Figure reference = Figure::Reference(model->markers());
    const auto tpose =
        SampleMotion(*model, {{"walk", 1.0, 1.0, 1}}, {{-0.5, 0.8}, 2.4}, 1.0 / 262, 0.0003, 3);
    std::vector<MarkerFrame> still, rom;
    for (size_t i = 0; i < tpose.size(); ++i) (i < 200 ? still : rom).push_back(tpose[i].frame);
    const SubjectCalibration subject = CalibrateSubject(reference, still, {});
    EXPECT_NEAR(subject.scale, height / 1.70, 0.01);
    const mjModel* m = model->model();
    double worst = 0;
    for (size_t s = 1; s < reference.segments.size(); ++s) {
      const int body = mj_name2id(m, mjOBJ_BODY, reference.segments[s].name.c_str());
      const double truth = Eigen::Vector3d(m->body_pos[3 * body], m->body_pos[3 * body + 1],
                                           m->body_pos[3 * body + 2])
                               .norm();
      worst = std::max(worst, std::abs(subject.figure.Length(static_cast<int>(s)) - truth));
    }
    std::cout << height << " m: segment lengths within " << worst * 1000 << " mm\n";
    EXPECT_LT(worst, 0.005) << height;
    // Its IK on a motion it has not seen.
    const auto test = SampleMotion(*model, {{"reach_across", 2.0, 1.0, 4}, {"squat", 2.0, 1.0, 5}},
                                   {{0.2, 0.1}, -1.0}, 1.0 / 262, 0.0003, 4);
    const scenarios::JointMetrics j = Score(*model, subject.figure, test, {});
    std::cout << height << " m: mean " << j.rmse_deg_mean << " max " << j.rmse_deg_max << " ("
              << j.worst_joint << ") root " << j.root_position_rmse_mm << " mm\n";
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
    const auto test = SampleMotion(*model, {{"reach_across", 2.0, 1.0, 4}, {"walk", 2.0, 1.0, 5}},
                                   {{0.2, 0.1}, -1.0}, 1.0 / 262, 0.0003, 4);
    const scenarios::JointMetrics j = Score(*model, subject.figure, test, {});
    std::cout << reference.markers[a].name << " and " << reference.markers[b].name
              << " hidden: mean " << j.rmse_deg_mean << " deg, max " << j.rmse_deg_max << " ("
              << j.worst_joint << ")\n";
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
  const auto moving = SampleMotion(*model, {{"range_of_motion", 4.0, 1.0, 1}}, {}, 2.0 / 262,
                                   0.0003, 6, sim::kStartPoseHoldS);
  std::vector<MarkerFrame> tpose, rom;
  for (const auto& s : still) tpose.push_back(s.frame);
  for (const auto& s : moving) rom.push_back(s.frame);
  const SubjectCalibration subject = CalibrateSubject(reference, tpose, rom);
  for (const char* joint : {"hip_l", "hip_r", "shoulder_l", "shoulder_r"}) {
    EXPECT_NE(std::find(subject.functional.begin(), subject.functional.end(), joint),
              subject.functional.end())
        << joint;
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
    EXPECT_NE(std::string(e.what()).find("'mocap27', not 'other_set'"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("subject.yaml:"), std::string::npos) << e.what();
  }
  MarkerSet renamed = model->markers();
  renamed.markers[19].name = "LKNEE";
  try {
    LoadSubject(path, renamed);
    FAIL() << "accepted a subject whose markers differ";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("marker 'LKNE' is not in marker set"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace mocap::ik
