// Another system's take through the back end, on takes made from the figure itself: the marker
// set found among shuffled labels (the missing ones named), frames weighted by state, the root
// placed by three pelvis markers, the figure scaled, the fill guide where the figure puts each
// marker, and a subject measured from a still stretch or else scaled from the moving take.

#include "solve/take.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"

namespace mocap::solve {
namespace {

MarkerSet SolveMarkerSet() {
  const char* root = std::getenv("MOCAP_ROOT");
  return MarkerSet::Load(std::string(root != nullptr ? root : ".") + "/models/markers.yaml");
}

// The figure's DOF at time t of a smooth motion: every joint swinging about the middle of its
// range (within it), the root walking slowly and turning.
std::vector<double> SolveMotionDofs(const ik::Figure& figure, double t, double amplitude) {
  std::vector<double> dofs = {
      0.3 * t, 0.1 * std::sin(t), 1.0, 0.05 * std::sin(2 * t), 0.05 * std::cos(3 * t), 0.4 * t};
  int k = 0;
  auto swing = [&](double lower, double upper) {
    const double mid = 0.5 * (lower + upper), half = std::min(amplitude, 0.4 * (upper - lower));
    return mid + half * std::sin(1.3 * t + 0.7 * ++k);
  };
  for (size_t s = 1; s < figure.segments.size(); ++s) {
    const ik::Segment& seg = figure.segments[s];
    switch (seg.kind) {
      case ik::JointKind::kBall:
        for (int a = 0; a < 3; ++a) dofs.push_back(amplitude * 0.5 * std::sin(1.1 * t + 0.9 * ++k));
        break;
      case ik::JointKind::kHinge:
        dofs.push_back(swing(seg.lower, seg.upper));
        break;
      case ik::JointKind::kTwoHinges:
        dofs.push_back(swing(seg.lower, seg.upper));
        dofs.push_back(swing(seg.lower2, seg.upper2));
        break;
      case ik::JointKind::kFree:
        break;
    }
  }
  return dofs;
}

// A take of `figure` moving (amplitude 0: standing still in the start pose), every marker
// measured, labeled in a shuffled order with a label of another set among them.
io::MarkerRecording SolveTake(const ik::Figure& figure, int frames, double amplitude,
                              std::mt19937_64* rng) {
  io::MarkerRecording rec;
  rec.rate_hz = 100;
  for (const ik::FigureMarker& m : figure.markers) rec.labels.push_back(m.name);
  rec.labels.push_back("STRANGER");
  std::shuffle(rec.labels.begin(), rec.labels.end(), *rng);
  for (int f = 0; f < frames; ++f) {
    const double t = f / rec.rate_hz;
    const ik::PoseInWorld placed = figure.Place(
        amplitude > 0 ? ik::Pose::FromDofs(figure, SolveMotionDofs(figure, t, amplitude))
                      : figure.ZeroPose({0, 0, 1}));
    io::MarkerRecordingFrame frame;
    for (const std::string& label : rec.labels) {
      io::MarkerSample s;
      s.state = io::MarkerSampleState::kMeasured;
      const auto it = std::find_if(figure.markers.begin(), figure.markers.end(),
                                   [&](const ik::FigureMarker& m) { return m.name == label; });
      s.position_m = it != figure.markers.end() ? placed.marker[it - figure.markers.begin()]
                                                : Eigen::Vector3d(3, 3, 0);
      frame.markers.push_back(s);
    }
    rec.Append(500 + f, frame);
  }
  return rec;
}

std::string SolveError(const MarkerSet& set, const io::MarkerRecording& rec) {
  try {
    MapMarkerSet(set, rec, "take.c3d");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SolveTake, MarkerSetIsFoundAmongShuffledLabels) {
  const MarkerSet set = SolveMarkerSet();
  std::mt19937_64 rng(81);
  for (int t = 0; t < 50; ++t) {
    io::MarkerRecording rec;
    for (const MarkerSpec& m : set.markers) rec.labels.push_back(m.name);
    for (int extra = 0; extra < t % 4; ++extra) rec.labels.push_back("X" + std::to_string(extra));
    std::shuffle(rec.labels.begin(), rec.labels.end(), rng);
    const std::vector<int> mapping = MapMarkerSet(set, rec, "take.c3d");
    ASSERT_EQ(mapping.size(), set.markers.size());
    for (size_t i = 0; i < mapping.size(); ++i)
      EXPECT_EQ(rec.labels.at(mapping[i]), set.markers[i].name);
  }
}

TEST(SolveTake, LabelsTheTakeLacksAreAllNamed) {
  const MarkerSet set = SolveMarkerSet();
  std::mt19937_64 rng(82);
  for (int t = 0; t < 20; ++t) {
    std::vector<std::string> names;
    for (const MarkerSpec& m : set.markers) names.push_back(m.name);
    std::vector<bool> dropped(names.size(), false);
    io::MarkerRecording rec;
    for (size_t i = 0; i < names.size(); ++i) {
      dropped[i] =
          std::bernoulli_distribution(0.2)(rng) || (i == static_cast<size_t>(t) % names.size());
      if (!dropped[i]) rec.labels.push_back(names[i]);
    }
    std::shuffle(rec.labels.begin(), rec.labels.end(), rng);
    std::string lacking;
    int count = 0;
    for (size_t i = 0; i < names.size(); ++i) {
      if (!dropped[i]) continue;
      lacking += (lacking.empty() ? "" : ", ") + names[i];  // in the set's order
      ++count;
    }
    EXPECT_EQ(SolveError(set, rec), "take.c3d: marker set '" + set.name + "' names " +
                                        std::to_string(count) +
                                        " label(s) the file does not have: " + lacking);
  }
}

TEST(SolveTake, FramesTakeTheSamplesPlacesAndWeightsByState) {
  std::mt19937_64 rng(83);
  std::uniform_real_distribution<double> u(-2, 2);
  ik::IkOptions options;
  options.filled_weight = 0.37;
  io::MarkerRecording rec;
  rec.rate_hz = 50;
  rec.labels = {"A", "B", "C", "D", "E"};
  for (int f = 0; f < 30; ++f) {
    io::MarkerRecordingFrame frame;
    for (size_t m = 0; m < rec.labels.size(); ++m) {
      io::MarkerSample s;
      s.state = static_cast<io::MarkerSampleState>(std::uniform_int_distribution<int>(0, 2)(rng));
      s.position_m = Eigen::Vector3d{u(rng), u(rng), u(rng)};
      frame.markers.push_back(s);
    }
    rec.frames.push_back(frame);
  }
  const std::vector<int> mapping = {3, 0, 4};
  for (size_t k = 0; k < rec.frames.size(); ++k) {
    const ik::MarkerFrame frame = MarkerFrameAt(rec, mapping, k, options);
    ASSERT_EQ(frame.position.size(), mapping.size());
    ASSERT_EQ(frame.weight.size(), mapping.size());
    for (size_t i = 0; i < mapping.size(); ++i) {
      const io::MarkerSample& s = rec.frames[k].markers[mapping[i]];
      EXPECT_EQ(frame.position[i], s.position_m);
      const double expected = s.state == io::MarkerSampleState::kMeasured ? 1
                              : s.state == io::MarkerSampleState::kFilled ? 0.37
                                                                          : 0;
      EXPECT_EQ(frame.weight[i], expected);
    }
  }
}

TEST(SolveTake, RootIsPlacedByThreeOfItsMarkersSeen) {
  const ik::Figure figure = ik::Figure::Reference(SolveMarkerSet());
  std::vector<int> pelvis;
  for (size_t m = 0; m < figure.markers.size(); ++m) {
    if (figure.markers[m].segment == 0) pelvis.push_back(static_cast<int>(m));
  }
  ASSERT_GE(pelvis.size(), 3u);
  std::mt19937_64 rng(84);
  for (int t = 0; t < 200; ++t) {
    ik::MarkerFrame frame;
    frame.position.assign(figure.markers.size(), Eigen::Vector3d::Zero());
    frame.weight.assign(figure.markers.size(), 0.0);
    // Every marker off the pelvis seen: they do not place it.
    for (size_t m = 0; m < figure.markers.size(); ++m) {
      if (figure.markers[m].segment != 0) frame.weight[m] = 1;
    }
    int seen = 0;
    for (int m : pelvis) {
      if (std::bernoulli_distribution(0.6)(rng)) {
        frame.weight[m] = std::bernoulli_distribution(0.5)(rng) ? 1.0 : 0.3;  // filled ones count
        ++seen;
      }
    }
    EXPECT_EQ(RootPlaced(figure, frame), seen >= 3) << seen << " pelvis markers";
  }
}

TEST(SolveTake, ScaledFigurePlacesEveryMarkerScaledAboutTheRoot) {
  const ik::Figure reference = ik::Figure::Reference(SolveMarkerSet());
  std::mt19937_64 rng(85);
  std::uniform_real_distribution<double> scale(0.7, 1.3), time(0, 10);
  for (int t = 0; t < 50; ++t) {
    const double s = scale(rng);
    const ik::Figure scaled = ScaledFigure(reference, s);
    ASSERT_EQ(scaled.segments.size(), reference.segments.size());
    // The same pose, root at the origin: every place is s times the reference's.
    ik::Pose pose = ik::Pose::FromDofs(reference, SolveMotionDofs(reference, time(rng), 0.5));
    pose.root_position.setZero();
    const ik::PoseInWorld a = reference.Place(pose), b = scaled.Place(pose);
    for (size_t m = 0; m < a.marker.size(); ++m)
      EXPECT_LT((b.marker[m] - s * a.marker[m]).norm(), 1e-12);
    for (size_t j = 0; j < a.joint_centre.size(); ++j)
      EXPECT_LT((b.joint_centre[j] - s * a.joint_centre[j]).norm(), 1e-12);
    for (size_t g = 1; g < reference.segments.size(); ++g)
      EXPECT_NEAR(scaled.Length(g), s * reference.Length(g), 1e-12);
  }
}

TEST(SolveTake, GuideIsWhereTheFigurePutsEachMarkerAndHowFarItMisses) {
  const ik::Figure figure = ik::Figure::Reference(SolveMarkerSet());
  std::mt19937_64 rng(86);
  io::MarkerRecording rec = SolveTake(figure, 40, 0.3, &rng);
  MarkerSet set = SolveMarkerSet();
  const std::vector<int> mapping = MapMarkerSet(set, rec, "take");
  // One marker never measured; the pelvis hidden in frames 10-12 (the root cannot be placed).
  const int never = 5;
  for (auto& frame : rec.frames)
    frame.markers[mapping[never]].state = io::MarkerSampleState::kMissing;
  for (int f = 10; f <= 12; ++f) {
    for (size_t m = 0; m < figure.markers.size(); ++m) {
      if (figure.markers[m].segment == 0)
        rec.frames[f].markers[mapping[m]].state = io::MarkerSampleState::kMissing;
    }
  }
  // A marker the figure cannot follow in three frames (knocked 0.3 m off): its spread stays
  // that of the other frames.
  const int knocked = 7;
  for (int f : {20, 21, 22}) rec.frames[f].markers[mapping[knocked]].position_m.x() += 0.3;
  // The left leg's markers all hidden from frame 30 to the end: no marker holds its joints there,
  // and no later frame bridges them.
  std::vector<int> leg;
  for (size_t m = 0; m < set.markers.size(); ++m) {
    const std::string& body = set.markers[m].body;
    if (body == "thigh_l" || body == "shank_l" || body == "foot_l")
      leg.push_back(static_cast<int>(m));
  }
  ASSERT_FALSE(leg.empty());
  for (size_t k = 30; k < rec.frames.size(); ++k) {
    for (int m : leg) rec.frames[k].markers[mapping[m]].state = io::MarkerSampleState::kMissing;
  }
  const FillGuide guide = GuideFromFigure(figure, rec, mapping, {});
  ASSERT_EQ(guide.position.size(), rec.frames.size());
  ASSERT_EQ(guide.sigma_m.size(), rec.frames.size());
  const int stranger = static_cast<int>(
      std::find(rec.labels.begin(), rec.labels.end(), "STRANGER") - rec.labels.begin());
  for (size_t k = 0; k < rec.frames.size(); ++k) {
    ASSERT_EQ(guide.sigma_m[k].size(), rec.labels.size());
    EXPECT_TRUE(std::isnan(guide.sigma_m[k][stranger]));        // not the set's: no guide
    EXPECT_TRUE(std::isnan(guide.sigma_m[k][mapping[never]]));  // never measured: no miss to tell
    const bool placed = k < 10 || k > 12;
    for (size_t m = 0; m < mapping.size(); ++m) {
      if (static_cast<int>(m) == never) continue;
      const double sigma = guide.sigma_m[k][mapping[m]];
      if (!placed) {
        EXPECT_TRUE(std::isnan(sigma)) << k;
      } else if (k >= 30 && std::find(leg.begin(), leg.end(), static_cast<int>(m)) != leg.end()) {
        EXPECT_GT(sigma, 0.1) << set.markers[m].name;  // nothing holds the leg's joints
      } else {
        // The figure fits its own markers: a miss of at most a few mm, and never under half a
        // mm, even for the marker knocked off in three frames.
        EXPECT_GE(sigma, 0.0005) << k << " " << set.markers[m].name;
        EXPECT_LT(sigma, 0.005) << k << " " << set.markers[m].name;
      }
    }
  }
  for (size_t k = 0; k < rec.frames.size(); ++k) {
    const bool placed = k < 10 || k > 12;
    EXPECT_FALSE(guide.position[k][stranger].allFinite());
    for (size_t m = 0; m < mapping.size(); ++m) {
      const Eigen::Vector3d& g = guide.position[k][mapping[m]];
      ASSERT_EQ(g.allFinite(), placed) << "frame " << k << " marker " << m;
      const bool disturbed = (k >= 20 && k <= 22) || k >= 30;  // the figure fits what it has
      if (placed && !disturbed) {
        EXPECT_LT((g - rec.frames[k].markers[mapping[m]].position_m).norm(), 0.02) << k << " " << m;
      }
    }
  }
}

// A foot with all its markers hidden over random stretches: the guide bridges the ankle from
// the frames either side (the slerp of its rotations there), surer than nothing and nearer the
// truth than the ankle held at the stretch's start would be, and no surer than it is.
TEST(SolveTake, LooseJointIsBridgedFromTheFramesAround) {
  const ik::Figure figure = ik::Figure::Reference(SolveMarkerSet());
  const MarkerSet set = SolveMarkerSet();
  std::mt19937_64 rng(88);
  const double amplitude = 0.4;
  io::MarkerRecording rec = SolveTake(figure, 400, amplitude, &rng);
  const std::vector<int> mapping = MapMarkerSet(set, rec, "take");
  const io::MarkerRecording truth = rec;
  std::normal_distribution<double> noise(0, 0.0003);
  for (auto& frame : rec.frames) {
    for (auto& s : frame.markers)
      s.position_m += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  }
  const std::string foot = std::bernoulli_distribution(0.5)(rng) ? "foot_l" : "foot_r";
  const int foot_segment = figure.Find(foot);
  ASSERT_GE(foot_segment, 0);
  std::vector<int> on_foot;
  for (size_t m = 0; m < set.markers.size(); ++m) {
    if (set.markers[m].body == foot) on_foot.push_back(static_cast<int>(m));
  }
  ASSERT_GE(on_foot.size(), 2u);
  std::vector<uint8_t> hidden(rec.frames.size(), 0);
  std::vector<int> stretch_start(rec.frames.size(), -1);
  for (int first = 20; first < 360;) {
    const int length = std::uniform_int_distribution<int>(10, 40)(rng);
    for (int k = first; k < first + length; ++k) {
      hidden[k] = 1;
      stretch_start[k] = first;
      for (int m : on_foot)
        rec.frames[k].markers[mapping[m]].state = io::MarkerSampleState::kMissing;
    }
    first += length + std::uniform_int_distribution<int>(20, 60)(rng);
  }
  const FillGuide guide = GuideFromFigure(figure, rec, mapping, {});
  double sum_bridge = 0, sum_hold = 0, sum_sigma = 0;
  int samples = 0;
  for (size_t k = 0; k < rec.frames.size(); ++k) {
    if (!hidden[k]) continue;
    // The truth with the ankle held where it was just before the stretch.
    const double dt = 1 / rec.rate_hz;
    ik::Pose held = ik::Pose::FromDofs(figure, SolveMotionDofs(figure, k * dt, amplitude));
    held.rotation[foot_segment] =
        ik::Pose::FromDofs(figure, SolveMotionDofs(figure, (stretch_start[k] - 1) * dt, amplitude))
            .rotation[foot_segment];
    const ik::PoseInWorld held_placed = figure.Place(held);
    for (int m : on_foot) {
      const Eigen::Vector3d& t = truth.frames[k].markers[mapping[m]].position_m;
      const double sigma = guide.sigma_m[k][mapping[m]];
      ASSERT_TRUE(std::isfinite(sigma)) << k;
      EXPECT_LT(sigma, 0.05) << "frame " << k << ": the bridge holds the foot";
      sum_bridge += (guide.position[k][mapping[m]] - t).squaredNorm();
      sum_hold += (held_placed.marker[m] - t).squaredNorm();
      sum_sigma += sigma * sigma;
      ++samples;
    }
  }
  ASSERT_GT(samples, 100);
  const double bridge = std::sqrt(sum_bridge / samples), hold = std::sqrt(sum_hold / samples),
               sigma = std::sqrt(sum_sigma / samples);
  EXPECT_LT(bridge, 0.5 * hold) << "bridge " << bridge << " m, the ankle held " << hold << " m";
  EXPECT_LT(bridge, 3 * sigma) << "the bridge is surer than it is right";
  EXPECT_GT(bridge, 0.1 * sigma) << "the bridge is less sure than it is right";
}

TEST(SolveTake, StillStartMeasuresTheSubjectThere) {
  const ik::Figure reference = ik::Figure::Reference(SolveMarkerSet());
  std::mt19937_64 rng(87);
  const io::MarkerRecording rec = SolveTake(ScaledFigure(reference, 1.08), 30, 0, &rng);
  const std::vector<int> mapping = MapMarkerSet(SolveMarkerSet(), rec, "take");
  const SubjectMeasurement m = MeasureSubject(reference, rec, mapping, 0.2, {});
  ASSERT_TRUE(m.measured) << m.first_failure;
  EXPECT_EQ(m.first_frame, rec.first_frame);
  EXPECT_EQ(m.frames, 20);  // 0.2 s at 100 Hz
  EXPECT_EQ(m.attempts, 1);
  EXPECT_NEAR(m.subject.scale, 1.08, 0.02);
}

TEST(SolveTake, TakeWithoutAStillStretchScalesTheReferenceByItsMarkers) {
  const ik::Figure reference = ik::Figure::Reference(SolveMarkerSet());
  std::mt19937_64 rng(88);
  const double scale = 1.12;
  const ik::Figure subject = ScaledFigure(reference, scale);
  // Shorter than a still stretch: none tried.
  const io::MarkerRecording rec = SolveTake(subject, 60, 0.3, &rng);
  const std::vector<int> mapping = MapMarkerSet(SolveMarkerSet(), rec, "take");
  const SubjectMeasurement m = MeasureSubject(reference, rec, mapping, 1.0, {});
  EXPECT_FALSE(m.measured);
  EXPECT_EQ(m.attempts, 0);
  EXPECT_EQ(m.first_failure,
            "the take (60 frames) is shorter than the 100 frames a still stretch takes");
  // Markers of one segment keep their distances: the ratio is the subject's size.
  EXPECT_NEAR(m.subject.scale, scale, 1e-9);
  ASSERT_EQ(m.subject.figure.markers.size(), subject.markers.size());
  for (size_t g = 1; g < subject.segments.size(); ++g)
    EXPECT_NEAR(m.subject.figure.Length(g), subject.Length(g), 1e-9);
  // The offsets fitted to the motion stay where the subject wears its markers.
  for (size_t i = 0; i < subject.markers.size(); ++i) {
    EXPECT_LT((m.subject.figure.markers[i].offset - subject.markers[i].offset).norm(), 0.003)
        << subject.markers[i].name;
  }
}

TEST(SolveTake, MovingTakeLongEnoughSaysWhyNoWindowWasStill) {
  const ik::Figure reference = ik::Figure::Reference(SolveMarkerSet());
  std::mt19937_64 rng(89);
  const io::MarkerRecording rec = SolveTake(reference, 60, 0.6, &rng);
  const std::vector<int> mapping = MapMarkerSet(SolveMarkerSet(), rec, "take");
  const SubjectMeasurement m = MeasureSubject(reference, rec, mapping, 0.2, {});
  EXPECT_FALSE(m.measured);
  // Windows of 20 frames every 5: starts 0, 5, ..., 40.
  EXPECT_EQ(m.attempts, 9);
  EXPECT_FALSE(m.first_failure.empty());
  EXPECT_NEAR(m.subject.scale, 1.0, 1e-9);
}

TEST(SolveTake, TakeWithNoTwoMarkersOfASegmentSeenTogetherIsRefused) {
  const ik::Figure reference = ik::Figure::Reference(SolveMarkerSet());
  std::mt19937_64 rng(90);
  io::MarkerRecording rec = SolveTake(reference, 10, 0.3, &rng);
  for (auto& frame : rec.frames) {
    for (auto& s : frame.markers) s.state = io::MarkerSampleState::kMissing;
  }
  const std::vector<int> mapping = MapMarkerSet(SolveMarkerSet(), rec, "take");
  try {
    MeasureSubject(reference, rec, mapping, 1.0, {});
    FAIL() << "measured a subject from nothing";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "the subject cannot be measured: no still stretch (the take (10 frames) is shorter "
              "than the 100 frames a "
              "still stretch takes), and no two markers of one segment are seen together to scale "
              "the reference figure by");
  }
}

}  // namespace
}  // namespace mocap::solve
