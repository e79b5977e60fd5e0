// The whole-take gap fill on synthetic takes whose truth is known: a rigid body (its donors
// carry a hidden marker exactly), a marker swinging about a joint fixed to a cluster (its pivot),
// a marker alone (the spline), and what stays missing.

#include "solve/gap_fill.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

namespace mocap::solve {
namespace {

using Eigen::Vector3d;

io::MarkerRecording Empty(int frames, int markers) {
  io::MarkerRecording rec;
  rec.rate_hz = 200;
  for (int m = 0; m < markers; ++m) rec.labels.push_back("M" + std::to_string(m));
  rec.frames.assign(frames, io::MarkerRecordingFrame{std::vector<io::MarkerSample>(markers)});
  return rec;
}

void Put(io::MarkerRecording* rec, int f, int m, const Vector3d& x) {
  io::MarkerSample& s = rec->frames[f].markers[m];
  s.state = io::MarkerSampleState::kMeasured;
  s.position_m = x;
  s.residual_mm = 0.3;
}

// Marker m cut over frames [first, first + length).
void Cut(io::MarkerRecording* rec, int m, int first, int length) {
  for (int f = first; f < first + length; ++f) rec->frames[f].markers[m] = io::MarkerSample{};
}

double WorstError(const io::MarkerRecording& truth, const io::MarkerRecording& filled, int m,
                  int first, int length) {
  double worst = 0;
  for (int f = first; f < first + length; ++f) {
    EXPECT_EQ(filled.frames[f].markers[m].state, io::MarkerSampleState::kFilled) << f;
    worst = std::max(
        worst,
        (filled.frames[f].markers[m].position_m - truth.frames[f].markers[m].position_m).norm());
  }
  return worst;
}

// Four markers of one rigid body turning and moving about the room, 800 frames at 200 Hz.
io::MarkerRecording RigidBodyTake() {
  const std::vector<Vector3d> body = {
      {0.1, 0, 0}, {0, 0.12, 0}, {0, 0, 0.09}, {-0.08, -0.05, 0.03}};
  io::MarkerRecording truth = Empty(800, 4);
  for (int f = 0; f < 800; ++f) {
    const double t = f / 200.0;
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(1.3 * t, Vector3d(0.3, 0.5, 1).normalized()) *
                               Eigen::AngleAxisd(0.4 * std::sin(2 * t), Vector3d::UnitX()))
                                  .toRotationMatrix();
    const Vector3d at(std::sin(t), 0.5 * std::cos(0.7 * t), 1 + 0.2 * std::sin(3 * t));
    for (int m = 0; m < 4; ++m) Put(&truth, f, m, at + r * body[m]);
  }
  return truth;
}

// Four markers of one rigid body turning and moving: a hidden one is carried exactly by the
// other three, whatever the gap's length, at random places in the take.
TEST(FillGaps, RigidBodyCarriesAHiddenMarkerExactly) {
  std::mt19937 rng(1);
  const io::MarkerRecording truth = RigidBodyTake();
  for (int trial = 0; trial < 5; ++trial) {
    io::MarkerRecording rec = truth;
    const int m = std::uniform_int_distribution<int>(0, 3)(rng);
    const int length = std::uniform_int_distribution<int>(5, 300)(rng);
    const int first = std::uniform_int_distribution<int>(1, 800 - length - 1)(rng);
    Cut(&rec, m, first, length);
    const GapFillReport report = FillGaps({0, 1, 2, 3}, {}, {}, &rec);
    EXPECT_EQ(report.gaps, 1);
    EXPECT_EQ(report.filled_samples, length);
    EXPECT_LT(WorstError(truth, rec, m, first, length), 1e-4)
        << "marker " << m << ", " << length << " frames";
  }
}

// A cluster of three (a pelvis) moving, and a marker swinging about a point fixed to it (a knee
// about its hip centre), no other marker near: the pivot, found from the swing around the gap,
// keeps it on its sphere; the spline alone would cut across the arc.
TEST(FillGaps, PivotKeepsASwingingMarkerOnItsSphere) {
  io::MarkerRecording truth = Empty(1000, 4);
  const Vector3d hip(0, 0.1, -0.1);  // in the cluster's frame
  for (int f = 0; f < 1000; ++f) {
    const double t = f / 200.0;
    const Eigen::Matrix3d r = Eigen::AngleAxisd(0.3 * t, Vector3d::UnitZ()).toRotationMatrix();
    const Vector3d at(0.5 * t, 0, 0.9);
    Put(&truth, f, 0, at + r * Vector3d(0.1, 0.1, 0));
    Put(&truth, f, 1, at + r * Vector3d(0.1, -0.1, 0));
    Put(&truth, f, 2, at + r * Vector3d(-0.1, 0, 0));
    const double swing = 0.6 * std::sin(2 * M_PI * 1.0 * t);
    const Vector3d thigh = Eigen::AngleAxisd(swing, Vector3d::UnitY()) * Vector3d(0, 0, -0.4);
    Put(&truth, f, 3, at + r * (hip + thigh));
  }
  io::MarkerRecording rec = truth;
  Cut(&rec, 3, 500, 80);  // 0.4 s: the swing turns through 1.2 rad
  const GapFillReport report = FillGaps({0, 1, 2, 3}, {{0, 1, 2}}, {}, &rec);
  EXPECT_EQ(report.filled_samples, 80);
  double worst_radius_error = 0;
  for (int f = 500; f < 580; ++f) {
    const double t = f / 200.0;
    const Eigen::Matrix3d r = Eigen::AngleAxisd(0.3 * t, Vector3d::UnitZ()).toRotationMatrix();
    const Vector3d centre = Vector3d(0.5 * t, 0, 0.9) + r * hip;
    worst_radius_error = std::max(
        worst_radius_error, std::abs((rec.frames[f].markers[3].position_m - centre).norm() - 0.4));
  }
  EXPECT_LT(worst_radius_error, 0.002);
  EXPECT_LT(WorstError(truth, rec, 3, 500, 80), 0.03);
}

// A marker alone on a smooth path: the spline between the two sides of its gap.
TEST(FillGaps, AMarkerAloneFollowsTheSplineOfItsPath) {
  io::MarkerRecording truth = Empty(600, 1);
  for (int f = 0; f < 600; ++f) {
    const double t = f / 200.0;
    Put(&truth, f, 0, Vector3d(0.3 * t * t, std::sin(t), 1 + 0.1 * t));
  }
  io::MarkerRecording rec = truth;
  Cut(&rec, 0, 200, 40);
  FillGaps({0}, {}, {}, &rec);
  EXPECT_LT(WorstError(truth, rec, 0, 200, 40), 0.002);
}

// A guide pulls the fill to where it puts the marker, weighed by its sigma.
TEST(FillGaps, AGuidePullsTheFill) {
  io::MarkerRecording truth = Empty(400, 1);
  for (int f = 0; f < 400; ++f) Put(&truth, f, 0, Vector3d(0, 0, 1));
  io::MarkerRecording rec = truth;
  Cut(&rec, 0, 100, 100);
  FillGuide guide;
  guide.position.assign(400, {Vector3d(0, 0.05, 1)});  // the model puts it 5 cm aside
  guide.sigma_m.assign(400, {0.0005});
  FillGaps({0}, {}, {}, &rec, &guide);
  EXPECT_GT(rec.frames[150].markers[0].position_m.y(), 0.04);  // in the middle, the guide wins
  EXPECT_LT(rec.frames[100].markers[0].position_m.y(), rec.frames[150].markers[0].position_m.y());
}

// A distance that held around a gap only because the joint between the two markers was still
// there (it changes elsewhere in the take) does not pin the gap, where the joint moves: the
// guide, which knows, is followed. A distance that holds all through the take still pins the
// fill against a guide that is off. Random swings, gaps and places.
TEST(FillGaps, ADistanceThatHeldOnlyAroundTheGapYieldsToTheGuide) {
  std::mt19937 rng(7);
  for (int draw = 0; draw < 4; ++draw) {
    const double swing = std::uniform_real_distribution<double>(0.03, 0.06)(rng);
    const int length = std::uniform_int_distribution<int>(100, 200)(rng);
    const int first = std::uniform_int_distribution<int>(700, 1000)(rng);
    const int still_from = first - 300, still_to = first + length + 300;
    const Vector3d along = Vector3d(1, 0.5, 0.2).normalized();
    // The two walk about the room together.
    auto donor_at = [](int f) { return Vector3d(0.2 + 0.3 * std::sin(f / 60.0), -0.1, 1.0); };
    io::MarkerRecording truth = Empty(2200, 2);
    for (int f = 0; f < 2200; ++f) {
      const Vector3d donor = donor_at(f);
      // The joint swings before and after the still stretch around the gap, and in the gap.
      double reach = 0;
      if (f >= first && f < first + length) {
        reach = swing * std::pow(std::sin(M_PI * (f - first) / length), 2);
      } else if (f < still_from || f >= still_to) {
        reach = swing * std::pow(std::sin(M_PI * f / 150.0), 2);
      }
      Put(&truth, f, 1, donor);
      Put(&truth, f, 0, donor + (0.3 + reach) * along);
    }
    io::MarkerRecording rec = truth;
    Cut(&rec, 0, first, length);
    FillGuide guide;
    guide.position.assign(2200, std::vector<Vector3d>(2, Vector3d::Constant(NAN)));
    guide.sigma_m.assign(2200, std::vector<double>(2, 0.005));
    for (int f = 0; f < 2200; ++f) guide.position[f][0] = truth.frames[f].markers[0].position_m;
    FillGaps({0, 1}, {}, {}, &rec, &guide);
    EXPECT_LT(WorstError(truth, rec, 0, first, length), 0.3 * swing) << "draw " << draw;

    // Held through the take: the guide 30 mm out along the distance does not pull the fill off
    // its sphere.
    io::MarkerRecording rigid = Empty(2200, 2);
    for (int f = 0; f < 2200; ++f) {
      const Vector3d donor = donor_at(f);
      Put(&rigid, f, 1, donor);
      const double turn = 0.4 * std::sin(f / 200.0);
      Put(&rigid, f, 0, donor + 0.3 * (Eigen::AngleAxisd(turn, Vector3d::UnitZ()) * along));
    }
    FillGuide off;
    off.position.assign(2200, std::vector<Vector3d>(2, Vector3d::Constant(NAN)));
    off.sigma_m.assign(2200, std::vector<double>(2, 0.005));
    for (int f = 0; f < 2200; ++f) {
      const Vector3d x = rigid.frames[f].markers[0].position_m;
      off.position[f][0] = x + 0.03 * (x - donor_at(f)).normalized();
    }
    Cut(&rigid, 0, first, length);
    FillGaps({0, 1}, {}, {}, &rigid, &off);
    for (int f = first; f < first + length; ++f) {
      EXPECT_NEAR((rigid.frames[f].markers[0].position_m - donor_at(f)).norm(), 0.3, 0.003)
          << "draw " << draw << " frame " << f;
    }
  }
}

// A guide that breaks the distances the take holds (a figure that fitted the markers seen by
// turning a loose joint, millimetres off while it claims half a millimetre) counts for no more
// than it breaks them by: the rigid body's donors keep the fill. Random gaps, offsets, places;
// the guide off towards or away from the other markers' middle, where it breaks their distances
// (across that line, three donors on one side barely see it, and the guide is not checked).
TEST(FillGaps, AGuideThatBreaksTheDistancesTheTakeHoldsYieldsToThem) {
  std::mt19937 rng(3);
  const io::MarkerRecording truth = RigidBodyTake();
  for (int draw = 0; draw < 5; ++draw) {
    io::MarkerRecording rec = truth;
    const int m = std::uniform_int_distribution<int>(0, 3)(rng);
    const int length = std::uniform_int_distribution<int>(20, 200)(rng);
    const int first = std::uniform_int_distribution<int>(250, 800 - length - 250)(rng);
    const double offset = std::uniform_real_distribution<double>(0.005, 0.015)(rng);
    const double side = std::bernoulli_distribution(0.5)(rng) ? 1 : -1;
    Cut(&rec, m, first, length);
    FillGuide guide;
    guide.position.assign(800, std::vector<Vector3d>(4, Vector3d::Constant(NAN)));
    guide.sigma_m.assign(800, std::vector<double>(4, 0.0005));
    for (int f = 0; f < 800; ++f) {
      const Vector3d x = truth.frames[f].markers[m].position_m;
      Vector3d middle = Vector3d::Zero();
      for (int o = 0; o < 4; ++o) {
        if (o != m) middle += truth.frames[f].markers[o].position_m / 3;
      }
      guide.position[f][m] = x + side * offset * (x - middle).normalized();
    }
    FillGaps({0, 1, 2, 3}, {}, {}, &rec, &guide);
    EXPECT_LT(WorstError(truth, rec, m, first, length), 0.25 * offset)
        << "draw " << draw << ": the guide " << offset * 1000 << " mm off";
  }
}

// Gaps longer than max_gap_s stay missing and are counted; a marker never seen is named.
TEST(FillGaps, TooLongAndNeverSeenStayMissingAndAreCounted) {
  io::MarkerRecording rec = Empty(1000, 6);  // M3-M5: a cluster never seen, so no pivot
  for (int f = 0; f < 1000; ++f) {
    if (f < 400 || f >= 420) Put(&rec, f, 0, Vector3d(0, 0, 1));  // a short gap: filled
    if (f < 100 || f >= 700) Put(&rec, f, 1, Vector3d(0.1, 0, 1));
  }
  GapFillOptions options;
  options.max_gap_s = 2.0;  // 400 frames at 200 Hz; the gap is 600
  const GapFillReport report = FillGaps({0, 1, 2}, {{3, 4, 5}}, options, &rec);
  EXPECT_EQ(report.gaps, 2);
  EXPECT_EQ(report.filled_gaps, 1);
  EXPECT_EQ(rec.frames[410].markers[0].state, io::MarkerSampleState::kFilled);
  EXPECT_EQ(report.left_samples, 600 + 1000);
  EXPECT_EQ(report.never_seen, std::vector<std::string>{"M2"});
  EXPECT_EQ(rec.frames[300].markers[1].state, io::MarkerSampleState::kMissing);
  EXPECT_FALSE(GapFillOptions{.max_gap_s = 0}.Validate().empty());
}

}  // namespace
}  // namespace mocap::solve
