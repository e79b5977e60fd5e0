// Labeling in any pose from learned geometry: the subject's shape is learned from the twin's
// walk and arm circles (forward kinematics, no rendering), then frames of other motions are
// labeled anywhere in the volume, facing anywhere, shuffled, noisy, with markers missing and
// ghosts added.

#include "recon/any_pose_labeler.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <numeric>
#include <random>

#include "core/error.h"
#include "core/random_draws.h"
#include "recon/any_pose_test_support.h"
#include "sim/humanoid_model.h"
#include "sim/motion.h"
#include "sim/test_support.h"

namespace mocap::recon {
namespace {

constexpr double kFps = kAnyPoseTestFps;

struct Trial {
  std::vector<Eigen::Vector3d> points;
  std::vector<int> marker_of_point;  // -1 for a ghost
  int present = 0;
};

// The markers moved to a random place (inside the 1.5 m radius of the volume) and heading,
// with noise, `missing` markers removed, `ghosts` points added near the body, shuffled.
Trial Disturb(const std::vector<Eigen::Vector3d>& markers, int missing, int ghosts,
              std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0, 0.001);
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : markers) centre += p;
  centre /= static_cast<double>(markers.size());
  centre.z() = 0;
  const double radius = 1.5 * std::sqrt(u(*rng)), angle = 2 * M_PI * u(*rng);
  const Eigen::Vector3d place(radius * std::cos(angle), radius * std::sin(angle), 0);
  const Eigen::Matrix3d turn =
      Eigen::AngleAxisd(2 * M_PI * u(*rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  std::vector<int> order(markers.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), *rng);
  std::vector<uint8_t> gone(markers.size(), 0);
  for (int k = 0; k < missing; ++k) gone[order[k]] = 1;
  Trial trial;
  Eigen::AlignedBox3d box;
  for (size_t m = 0; m < markers.size(); ++m) {
    const Eigen::Vector3d p = turn * (markers[m] - centre) + place;
    box.extend(p);
    if (gone[m]) continue;
    trial.points.push_back(p + Draw3(noise, *rng));
    trial.marker_of_point.push_back(static_cast<int>(m));
    ++trial.present;
  }
  // Ghosts: anywhere in the body's box grown by 0.2 m.
  for (int k = 0; k < ghosts; ++k) {
    Eigen::Vector3d g;
    for (int a = 0; a < 3; ++a) g[a] = box.min()[a] - 0.2 + u(*rng) * (box.sizes()[a] + 0.4);
    trial.points.push_back(g);
    trial.marker_of_point.push_back(-1);
  }
  std::vector<int> perm(trial.points.size());
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), *rng);
  Trial shuffled = trial;
  for (size_t i = 0; i < perm.size(); ++i) {
    shuffled.points[i] = trial.points[perm[i]];
    shuffled.marker_of_point[i] = trial.marker_of_point[perm[i]];
  }
  return shuffled;
}

struct Score {
  int frames = 0, labeled_frames = 0, wrong = 0, labeled = 0, present = 0;
  std::vector<double> seconds;
  std::string first_wrong;
};

// Labels `frames` frames of `clips` (after the start pose) of a subject of `height_m` learned
// from its own walk; counts wrong labels, labeled share and time per call.
void LabelMotions(double height_m, const std::vector<std::string>& clips, int frames_per_clip,
                  uint64_t seed, Score* score) {
  const auto model = sim::StandardModel(height_m);
  const SubjectShape shape = LearnFromWalkAndArmCircles(*model, seed);
  sim::MarkerKinematics fk(*model);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  for (const std::string& clip : clips) {
    const auto motion = sim::MakeMotionSequence(model->model(), {{clip, 3.0, 1.0, seed}}, {});
    for (int f = 0; f < frames_per_clip; ++f) {
      const double t = sim::kStartPoseHoldS + 3.0 * u(rng);
      // The ghosts' count drawn first (core/random_draws.h: one call's arguments have no order).
      const int ghosts = static_cast<int>(rng() % 7), missing = static_cast<int>(rng() % 5);
      const Trial trial = Disturb(fk.Markers(*motion, t), missing, ghosts, &rng);
      const auto start = std::chrono::steady_clock::now();
      std::optional<AnyPoseMatch> match = LabelAnyPose(trial.points, shape);
      // Then what is left by elimination, as the tracker completes it.
      if (match) {
        std::vector<std::optional<Eigen::Vector3d>> known(shape.num_markers);
        std::vector<bool> taken(trial.points.size(), false);
        for (int m = 0; m < shape.num_markers; ++m) {
          const int p = match->point_of_marker[m];
          if (p < 0) continue;
          known[m] = trial.points[p];
          taken[p] = true;
        }
        std::vector<Eigen::Vector3d> rest;
        std::vector<int> index;
        for (size_t p = 0; p < trial.points.size(); ++p) {
          if (taken[p]) continue;
          rest.push_back(trial.points[p]);
          index.push_back(static_cast<int>(p));
        }
        const std::vector<int> more = LabelBySteadyDistances(known, rest, shape);
        for (int m = 0; m < shape.num_markers; ++m) {
          if (more[m] >= 0) match->point_of_marker[m] = index[more[m]];
        }
      }
      score->seconds.push_back(
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      ++score->frames;
      score->present += trial.present;
      if (!match) continue;
      ++score->labeled_frames;
      for (size_t m = 0; m < match->point_of_marker.size(); ++m) {
        const int p = match->point_of_marker[m];
        if (p < 0) continue;
        ++score->labeled;
        if (trial.marker_of_point[p] != static_cast<int>(m)) {
          ++score->wrong;
          if (score->first_wrong.empty()) {
            score->first_wrong = clip + " t=" + std::to_string(t) + ": " +
                                 model->markers().markers[m].name + " took " +
                                 (trial.marker_of_point[p] < 0
                                      ? std::string("a ghost")
                                      : model->markers().markers[trial.marker_of_point[p]].name);
          }
        }
      }
    }
  }
}

void ExpectGood(const Score& s, const char* what) {
  std::vector<double> t = s.seconds;
  std::sort(t.begin(), t.end());
  const double labeled_share = static_cast<double>(s.labeled) / std::max(1, s.present);
  std::printf(
      "%s: %d frames, %d labeled, %d labels of %d present markers (%.1f%%), %d wrong; per call "
      "median %.0f us, "
      "max %.0f us\n",
      what, s.frames, s.labeled_frames, s.labeled, s.present, 100 * labeled_share, s.wrong,
      1e6 * t[t.size() / 2], 1e6 * t.back());
  EXPECT_EQ(s.wrong, 0) << s.first_wrong;
  EXPECT_GE(s.labeled_frames, 0.98 * s.frames);
  // Share of the present markers over all frames (ghosts are not markers).
  EXPECT_GE(labeled_share, 0.95);
}

TEST(SubjectShapeLearner, FindsClustersPivotsAndSteadyPairs) {
  const auto model = sim::StandardModel();
  const SubjectShape shape = LearnFromWalkAndArmCircles(*model, 1);
  const MarkerSet& set = model->markers();
  ASSERT_EQ(shape.clusters.size(), 3u);  // pelvis, chest, head
  // The knee marker's pivot is the hip centre: 0.427 m from it for the reference figure.
  const int lkne = set.Find("LKNE"), lelb = set.Find("LELB");
  bool knee = false, elbow = false;
  for (const SubjectShape::Pivot& p : shape.pivots) {
    std::printf("pivot %s in cluster %d: r=%.4f rms=%.4f\n", set.markers[p.marker].name.c_str(),
                p.cluster, p.radius, p.rms);
    if (p.marker == lkne) knee = knee || std::abs(p.radius - 0.427) < 0.01;
    if (p.marker == lelb) elbow = elbow || std::abs(p.radius - 0.291) < 0.01;
  }
  EXPECT_TRUE(knee);
  EXPECT_TRUE(elbow);
  for (const SubjectShape::Handedness& h : shape.handedness) {
    std::printf("handedness %s %s from %s: %+.0f typical %.2e\n", set.markers[h.a].name.c_str(),
                set.markers[h.b].name.c_str(),
                set.markers[shape.pivots[h.pivot].marker].name.c_str(), h.sign, h.typical);
  }
  EXPECT_LT(shape.distance_spread(set.Find("LWRA"), set.Find("LWRB")), 0.002);
  EXPECT_GT(shape.distance_spread(set.Find("LWRA"), set.Find("RWRA")), 0.05);
}

// Measured: 95.3% (9513 of 9982), none wrong (94.3% before a hidden ankle marker tied its leg
// and two markers left of a cluster were labeled where only one way round fits). Left
// unlabeled: a heel and a toe whose ankle marker is hidden (the same either way round where
// their direction is not learned), a lone wrist marker whose twin is missing, a front head
// marker with the back one, the arms of a chest with two markers. The tracker labels them
// later, as they come into sight.
TEST(LabelAnyPose, OtherMotionsAnywhereWithGapsGhostsAndNoise) {
  Score score;
  LabelMotions(1.70, {"reach_across", "crouch", "turn", "squat", "jumping_jacks"}, 80, 3, &score);
  ExpectGood(score, "1.70 m");
}

// Whatever share is labeled, no label is wrong: other motions than those learned, subjects of
// 1.5 and 2.0 m (the targets above add the share).
TEST(LabelAnyPose, OtherMotionsAndSubjectsAreNeverMislabeled) {
  Score score;
  LabelMotions(1.70, {"reach_across", "crouch", "turn", "squat", "jumping_jacks"}, 80, 3, &score);
  for (double height : {1.5, 2.0})
    LabelMotions(height, {"squat", "reach_across", "jumping_jacks"}, 40, 11, &score);
  std::printf("%d labels of %d present markers, %d wrong\n", score.labeled, score.present,
              score.wrong);
  EXPECT_EQ(score.wrong, 0) << score.first_wrong;
  EXPECT_GT(score.labeled, 0);
}

// Measured: 95.5% for both (2848 of 2982), none wrong (92.7% before the knees' pivots were held
// to the pelvis, a hidden ankle marker tied its leg and two markers left of a cluster were
// labeled).
TEST(LabelAnyPose, ShortAndTallSubjects) {
  for (double height : {1.5, 2.0}) {
    Score score;
    LabelMotions(height, {"squat", "reach_across", "jumping_jacks"}, 40, 11, &score);
    ExpectGood(score, height < 1.7 ? "1.50 m" : "2.00 m");
  }
}

// The learned standard subject and a pose of it, for the tests of what must not be labeled.
struct Fixture {
  std::unique_ptr<sim::HumanoidModel> model = sim::StandardModel();
  SubjectShape shape = LearnFromWalkAndArmCircles(*model, 1);
  std::vector<Eigen::Vector3d> pose;
  Fixture() {
    const auto motion =
        sim::MakeMotionSequence(model->model(), {{"reach_across", 2.0, 1.0, 2}}, {});
    pose = sim::MarkerKinematics(*model).Markers(*motion, sim::kStartPoseHoldS + 1.3);
  }
};

const Fixture& TheFixture() {
  static const Fixture fixture;
  return fixture;
}

TEST(LabelAnyPose, AHandfulOfPointsIsNotLabeled) {
  const Fixture& f = TheFixture();
  const MarkerSet& set = f.model->markers();
  std::vector<Eigen::Vector3d> few;
  for (const char* name : {"LASI", "RASI", "LPSI", "RPSI", "LKNE"})
    few.push_back(f.pose[set.Find(name)]);
  EXPECT_FALSE(LabelAnyPose(few, f.shape).has_value());
  // The pelvis and the arms: the arms hang from the chest, which is gone, and the pelvis alone
  // (four coplanar markers) fits both ways round.
  std::vector<Eigen::Vector3d> pelvis_and_arms;
  for (int m = 0; m < set.size(); ++m) {
    const std::string& body = set.markers[m].body;
    if (body == "pelvis" || body.find("arm") != std::string::npos ||
        body.find("hand") != std::string::npos) {
      pelvis_and_arms.push_back(f.pose[m]);
    }
  }
  EXPECT_FALSE(LabelAnyPose(pelvis_and_arms, f.shape).has_value());
  EXPECT_FALSE(LabelAnyPose({}, f.shape).has_value());
}

// A mirror image of the subject is, for a left/right-symmetric marker set, the subject with
// left and right exchanged: any labeling given must be exactly that one, never a mix.
TEST(LabelAnyPose, MirroredSubjectIsLabeledAsItsMirrorTwinOrNotAtAll) {
  const Fixture& f = TheFixture();
  const MarkerSet& set = f.model->markers();
  std::vector<int> twin(set.size());
  for (int m = 0; m < set.size(); ++m) {
    std::string name = set.markers[m].name;
    if (name[0] == 'L' || name[0] == 'R') name[0] = name[0] == 'L' ? 'R' : 'L';
    twin[m] = set.Find(name) >= 0 ? set.Find(name) : m;
  }
  std::vector<Eigen::Vector3d> mirrored;
  for (const Eigen::Vector3d& p : f.pose) mirrored.push_back(Eigen::Vector3d(p.x(), -p.y(), p.z()));
  const std::optional<AnyPoseMatch> match = LabelAnyPose(mirrored, f.shape);
  if (match) {
    for (int m = 0; m < set.size(); ++m) {
      if (match->point_of_marker[m] >= 0) {
        EXPECT_EQ(match->point_of_marker[m], twin[m]) << set.markers[m].name;
      }
    }
  }
  // The pose itself, unmirrored and in order, is labeled fully.
  const std::optional<AnyPoseMatch> plain = LabelAnyPose(f.pose, f.shape);
  ASSERT_TRUE(plain.has_value());
  EXPECT_EQ(plain->matched, set.size());
  for (int m = 0; m < set.size(); ++m) EXPECT_EQ(plain->point_of_marker[m], m);
}

// A hand coming out from behind a prop with its elbow still hidden (the pillar scenario): the
// rest of the body is labeled, the hand's points are not. A wrist marker and the finger marker,
// or the two wrist markers: each twin is told apart only by the learned directions and by the
// distances across joints, and must be labeled as itself, never as its twin.
TEST(LabelBySteadyDistances, AHandWhoseElbowIsHiddenIsLabeledAsItself) {
  const auto model = sim::StandardModel();
  const MarkerSet& set = model->markers();
  // Learned from a walk alone, as the tracker would have before the hand went out of sight.
  const auto motion = sim::MakeMotionSequence(model->model(), {{"walk", 3.0, 1.0, 5}}, {});
  sim::MarkerKinematics fk(*model);
  SubjectShapeLearner learner(set);
  const std::vector<uint8_t> all(set.size(), 1);
  for (double t = sim::kStartPoseHoldS; t <= 2.0; t += 4 / kFps)
    learner.Add(fk.Markers(*motion, t), all);
  const SubjectShape shape = learner.Result();
  const std::vector<std::vector<std::string>> seen_sets = {
      {"LWRA", "LFIN"}, {"LWRB", "LFIN"}, {"LWRA", "LWRB"}, {"LWRA", "LWRB", "LFIN"}};
  int labeled = 0, tried = 0;
  for (double t = 2.05; t <= motion->duration_s(); t += 0.1) {
    const std::vector<Eigen::Vector3d> pose = fk.Markers(*motion, t);
    for (const std::vector<std::string>& seen : seen_sets) {
      std::vector<std::optional<Eigen::Vector3d>> known(pose.begin(), pose.end());
      for (const char* hidden : {"LELB", "LWRA", "LWRB", "LFIN"}) known[set.Find(hidden)].reset();
      std::vector<Eigen::Vector3d> points;
      for (auto it = seen.rbegin(); it != seen.rend(); ++it) points.push_back(pose[set.Find(*it)]);
      const std::vector<int> labels = LabelBySteadyDistances(known, points, shape);
      for (size_t k = 0; k < seen.size(); ++k) {
        const int m = set.Find(seen[seen.size() - 1 - k]);
        ++tried;
        if (labels[m] < 0) continue;
        EXPECT_EQ(labels[m], static_cast<int>(k)) << set.markers[m].name << " at " << t << " s";
        ++labeled;
      }
      EXPECT_LT(labels[set.Find("LELB")], 0) << "the hidden elbow at " << t << " s";
    }
  }
  // Measured: 146 of 180, none wrong (20 before the directions and the distances across
  // joints; the rest are wrist twins that no learned direction tells apart).
  std::printf("%d of %d hand points labeled\n", labeled, tried);
  EXPECT_GE(labeled * 4, tried * 3);
}

// A foot whose ankle marker is hidden: the heel and the toe keep only their distance to each
// other, the same either way round; the direction from one to the other, learned in the
// pelvis's frame, tells them apart, in poses not learned from (a crouch, a squat). (The right
// foot: the left one's heel-to-toe direction wandered more than 45 degrees in this walk, and
// is not learned.)
TEST(LabelBySteadyDistances, HeelAndToeAreNotTakenEndForEnd) {
  const auto model = sim::StandardModel();
  const MarkerSet& set = model->markers();
  const SubjectShape shape = LearnFromWalkAndArmCircles(*model, 1);
  const int heel = set.Find("RHEE"), toe = set.Find("RTOE");
  bool learned = false;
  for (const SubjectShape::PairDirection& pd : shape.pair_directions) {
    learned = learned || (std::min(pd.a, pd.b) == std::min(heel, toe) &&
                          std::max(pd.a, pd.b) == std::max(heel, toe));
  }
  EXPECT_TRUE(learned);
  sim::MarkerKinematics fk(*model);
  int labeled = 0, tried = 0;
  for (const char* clip : {"crouch", "squat"}) {
    const auto motion = sim::MakeMotionSequence(model->model(), {{clip, 3.0, 1.0, 2}}, {});
    for (double t = sim::kStartPoseHoldS + 0.05; t <= motion->duration_s(); t += 0.1) {
      const std::vector<Eigen::Vector3d> pose = fk.Markers(*motion, t);
      std::vector<std::optional<Eigen::Vector3d>> known(pose.begin(), pose.end());
      for (const char* hidden : {"RKNE", "RANK", "RHEE", "RTOE"}) known[set.Find(hidden)].reset();
      const std::vector<int> labels = LabelBySteadyDistances(known, {pose[toe], pose[heel]}, shape);
      ++tried;
      EXPECT_NE(labels[heel], 0) << "the heel took the toe at " << clip << " " << t << " s";
      EXPECT_NE(labels[toe], 1) << "the toe took the heel at " << clip << " " << t << " s";
      labeled += labels[heel] == 1 && labels[toe] == 0;
    }
  }
  std::printf("heel and toe labeled in %d of %d poses\n", labeled, tried);
  EXPECT_GE(labeled * 10, tried * 9);
}

// The knee marker hangs from the hip centre, fixed in the pelvis's frame, for every subject
// height, and is learned there, not from another cluster: the knee's nearly flat arcs while
// walking also fit a sphere seen from the chest, 0.4-0.6 m from it and 3 cm too wide, which
// held the 1.5 and 2.0 m subjects' left knee (seed 11) to the wrong radius.
TEST(SubjectShapeLearner, KneesHangFromTheHipsForEverySubject) {
  for (const auto& [height, seed] :
       std::vector<std::pair<double, uint64_t>>{{1.5, 11}, {1.7, 1}, {1.7, 3}, {2.0, 11}}) {
    const auto model = sim::StandardModel(height);
    const MarkerSet& set = model->markers();
    const SubjectShape shape = LearnFromWalkAndArmCircles(*model, seed);
    int pelvis = -1;
    for (size_t c = 0; c < shape.clusters.size(); ++c) {
      if (std::count(shape.clusters[c].markers.begin(), shape.clusters[c].markers.end(),
                     set.Find("LASI"))) {
        pelvis = static_cast<int>(c);
      }
    }
    ASSERT_GE(pelvis, 0);
    // The knee marker's distance from the hip centre: the thigh's offset, scaled with height.
    const double thigh = 0.427 * height / 1.70;
    for (const char* knee : {"LKNE", "RKNE"}) {
      int found = 0;
      for (const SubjectShape::Pivot& p : shape.pivots) {
        if (p.marker != set.Find(knee)) continue;
        ++found;
        EXPECT_EQ(p.cluster, pelvis) << knee << " at " << height << " m, seed " << seed;
        EXPECT_NEAR(p.radius, thigh, 0.003) << knee << " at " << height << " m, seed " << seed;
      }
      EXPECT_EQ(found, 1) << knee << " at " << height << " m, seed " << seed;
    }
  }
}

// A leg whose ankle marker is hidden: the knee keeps its distance from the hip centre, and
// the heel and the toe theirs to each other; the hidden ankle marker ties them, where one
// place keeps its distances to all three. The knee is labeled (the heel and the toe, the same
// either way round without their learned direction, may stay unlabeled), never wrongly.
TEST(LabelAnyPose, ALegWhoseAnkleMarkerIsHiddenKeepsItsKnee) {
  const Fixture& f = TheFixture();
  const MarkerSet& set = f.model->markers();
  sim::MarkerKinematics fk(*f.model);
  int knees = 0, tried = 0;
  for (const char* clip : {"turn", "crouch", "reach_across"}) {
    const auto motion = sim::MakeMotionSequence(f.model->model(), {{clip, 3.0, 1.0, 4}}, {});
    for (double t = sim::kStartPoseHoldS + 0.05; t <= motion->duration_s(); t += 0.15) {
      const std::vector<Eigen::Vector3d> pose = fk.Markers(*motion, t);
      for (const char* side : {"L", "R"}) {
        const int ankle = set.Find(std::string(side) + "ANK"),
                  knee = set.Find(std::string(side) + "KNE");
        std::vector<Eigen::Vector3d> points;
        std::vector<int> marker_of_point;
        for (int m = 0; m < set.size(); ++m) {
          if (m == ankle) continue;
          points.push_back(pose[m]);
          marker_of_point.push_back(m);
        }
        const std::optional<AnyPoseMatch> match = LabelAnyPose(points, f.shape);
        ++tried;
        if (!match) continue;
        for (int m = 0; m < set.size(); ++m) {
          const int p = match->point_of_marker[m];
          if (p >= 0) {
            EXPECT_EQ(marker_of_point[p], m)
                << set.markers[m].name << " in " << clip << " at " << t << " s";
          }
        }
        const int p = match->point_of_marker[knee];
        knees += p >= 0 && marker_of_point[p] == knee;
      }
    }
  }
  // Measured: 116 of 120, 0 before the hidden marker tied the leg (the knee alone on its sphere
  // is a shell that a ghost falls into too easily). Left out: 4 where another point lies
  // where the ankle marker could be, so that it does not count as hidden.
  std::printf("knee labeled with its ankle marker hidden in %d of %d\n", knees, tried);
  EXPECT_GE(knees * 10, tried * 9);
}

// A cluster with two markers left, no triangle to fit: the two front head markers are labeled
// (exchanged, the head would have turned half round against the chest); a front head marker
// and the back one, which a turn of the head by a few tens of degrees exchanges, are labeled as
// themselves or not at all; so are two pelvis markers, among the legs' points that nothing
// anchors without the pelvis.
TEST(LabelAnyPose, AClusterWithTwoMarkersLeftIsLabeledWhereOnlyOneWayRoundFits) {
  const Fixture& f = TheFixture();
  const MarkerSet& set = f.model->markers();
  sim::MarkerKinematics fk(*f.model);
  const std::vector<std::vector<std::string>> hidden_sets = {
      {"BHD"}, {"RFHD"}, {"LASI", "RASI"}, {"LPSI", "RPSI"}};
  std::vector<int> pair_labeled(hidden_sets.size(), 0);
  int tried = 0;
  for (const char* clip : {"turn", "crouch", "reach_across"}) {
    const auto motion = sim::MakeMotionSequence(f.model->model(), {{clip, 3.0, 1.0, 6}}, {});
    for (double t = sim::kStartPoseHoldS + 0.05; t <= motion->duration_s(); t += 0.15) {
      const std::vector<Eigen::Vector3d> pose = fk.Markers(*motion, t);
      ++tried;
      for (size_t h = 0; h < hidden_sets.size(); ++h) {
        const std::vector<std::string>& hidden = hidden_sets[h];
        auto is_hidden = [&](int m) {
          return std::find(hidden.begin(), hidden.end(), set.markers[m].name) != hidden.end();
        };
        std::vector<Eigen::Vector3d> points;
        std::vector<int> marker_of_point;
        for (int m = 0; m < set.size(); ++m) {
          if (is_hidden(m)) continue;
          points.push_back(pose[m]);
          marker_of_point.push_back(m);
        }
        const std::optional<AnyPoseMatch> match = LabelAnyPose(points, f.shape);
        if (!match) continue;
        bool both = true;  // the two markers left of the cluster
        for (int m = 0; m < set.size(); ++m) {
          const int p = match->point_of_marker[m];
          if (p >= 0) {
            EXPECT_EQ(marker_of_point[p], m)
                << set.markers[m].name << " in " << clip << " at " << t << " s";
          }
          if (set.markers[m].body == set.markers[set.Find(hidden[0])].body && !is_hidden(m))
            both = both && p >= 0;
        }
        pair_labeled[h] += both;
      }
    }
  }
  for (size_t h = 0; h < hidden_sets.size(); ++h) {
    std::printf("with %s hidden: the two left labeled in %d of %d poses\n",
                hidden_sets[h][0].c_str(), pair_labeled[h], tried);
  }
  // Measured: 57 of 60 (0 before); the back head marker and a front one 0, the pelvis's back
  // pair 47 and its front pair 0 (the legs' points give other pairs as far apart).
  EXPECT_GE(pair_labeled[0] * 10, tried * 9);
}

TEST(AnyPoseOptions, ValidateNamesTheBadValue) {
  EXPECT_EQ(AnyPoseOptions{}.Validate(), "");
  AnyPoseOptions o;
  o.gate_sigmas = -1;
  EXPECT_NE(o.Validate().find("gate_sigmas"), std::string::npos);
  o = {};
  o.min_matched = 1;
  EXPECT_NE(o.Validate().find("min_matched"), std::string::npos);
  EXPECT_THROW(LabelAnyPose({}, TheFixture().shape, o), InputError);
}

}  // namespace
}  // namespace mocap::recon
