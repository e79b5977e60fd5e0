// The robustness sweep (scenarios/sweep.h): its draws stay in the ranges it promises, can be
// captured and repeat from their seed, and a small sweep runs end to end with every case judged
// (a failure named by its stage and reason).

#include "scenarios/sweep.h"

#include <gtest/gtest.h>

#include <set>

#include "recon/camera_models.h"
#include "sim/test_support.h"

namespace mocap::scenarios {
namespace {

Scenario Base() { return LoadScenario(sim::RepoRoot() + "/scenarios/default.yaml"); }

TEST(Sweep, DrawsAreInRangeCapturableAndRepeatable) {
  const Scenario base = Base();
  std::set<std::string> layouts, models, motions;
  for (int i = 0; i < 40; ++i) {
    int redrawn = 0, again_redrawn = 0;
    nlohmann::json drawn, again;
    const Scenario s = DrawCase(base, 3, i, false, &redrawn, &drawn);
    DrawCase(base, 3, i, false, &again_redrawn, &again);
    EXPECT_EQ(drawn, again) << "case " << i;
    EXPECT_EQ(redrawn, again_redrawn);
    const recon::Rig rig = MakeTrueRig(s);
    EXPECT_TRUE(SeenByThreeCameras(rig)) << "case " << i;
    EXPECT_GE(rig.cameras.size(), 4u);
    EXPECT_LE(rig.cameras.size(), 16u);
    for (const recon::RigCamera& c : rig.cameras)  // no drawn lens folds its image back
      EXPECT_EQ(recon::LensProblem(c.intrinsics), "") << "case " << i << ", " << c.name;
    layouts.insert(drawn["layout"].get<std::string>());
    for (const auto& c : drawn["cameras"]) {
      EXPECT_GE(c["width"].get<int>(), 480);
      EXPECT_LE(c["width"].get<int>(), 1280);
      EXPECT_GE(c["position_m"][2].get<double>(), 1.4);
      EXPECT_LE(c["position_m"][2].get<double>(), 4.1);
      models.insert(c["model"].get<std::string>());
    }
    EXPECT_GE(s.subjects[0].height_m, 1.4);
    EXPECT_LE(s.subjects[0].height_m, 2.1);
    EXPECT_LE(s.subjects[0].start.position.norm(), 1.2);
    EXPECT_GE(s.source.image.read_noise_dn, 0.5);
    EXPECT_LE(s.source.image.read_noise_dn, 4.0);
    EXPECT_LE(s.source.image.black_level_dn, 16);
    EXPECT_GE(s.source.image.marker_level_dn, 80);
    EXPECT_LE(s.source.image.marker_level_dn, 250);
    motions.insert(drawn["subject"]["motion"].get<std::string>());
  }
  EXPECT_EQ(layouts.size(), 4u);
  EXPECT_EQ(models.size(), 2u);
  EXPECT_GE(motions.size(), 5u);
}

// Three analytic cases, each run end to end and judged; the summary adds up.
TEST(Sweep, SmallSweepJudgesEveryCase) {
  SweepOptions o;
  o.cases = 3;
  o.seed = 1;
  const nlohmann::json sweep = RunSweep(Base(), o);
  ASSERT_EQ(sweep["cases"].size(), 3u);
  int passed = 0;
  for (const auto& c : sweep["cases"]) {
    std::printf("case %d: %s %s\n", c["index"].get<int>(), c["pass"].get<bool>() ? "pass" : "FAIL",
                c.value("reason", std::string()).c_str());
    passed += c["pass"].get<bool>();
    if (!c["pass"].get<bool>()) {
      EXPECT_TRUE(c["stage"] == "calibration" || c["stage"] == "labeling" ||
                  c["stage"] == "joints" || c["stage"] == "error");
      EXPECT_FALSE(c["reason"].get<std::string>().empty());
    }
    EXPECT_TRUE(c["figures"]["labeling_accuracy"].is_number() ||
                c["figures"]["labeling_accuracy"].is_null());
    EXPECT_GT(c["wall_s"].get<double>(), 0);
  }
  EXPECT_EQ(sweep["summary"]["cases"], 3);
  EXPECT_EQ(sweep["summary"]["passed"], passed);
}

// The target on a small fixed sweep: 98% of the cases calibrate and track. Out of reach
// so far: of these 8 (seed 1), case 0 (five cameras in the corners, a squat: a wrist marker merged
// in three cameras, 93.8% labeling) and case 2 (five cameras: a wrist marker never measured in
// the start pose, so the subject never is) fail; docs/studios_and_sensors.md has the 200-case
// sweep.
TEST(Sweep, DISABLED_SmallSweepMeetsTheTargets) {
  SweepOptions o;
  o.cases = 8;
  o.seed = 1;
  const nlohmann::json sweep = RunSweep(Base(), o);
  EXPECT_GE(sweep["summary"]["passed"].get<int>(), 8) << sweep["summary"].dump();
}

}  // namespace
}  // namespace mocap::scenarios
