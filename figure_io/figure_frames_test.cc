// What the figure writers share, on random draws: the Y-up axes are a proper rotation that
// carries rotations and vectors alike, the depth-first order of random trees keeps every
// subtree together after its parent, leaf ends follow their documented rule, and the frames
// shown repeat the last solved pose (bad poses named by file, frame and segment).

#include "figure_io/figure_frames.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/random_draws.h"
#include "figure_io/test_figures.h"

namespace mocap::figure_io {
namespace {

Eigen::Quaterniond FramesRandomRotation(std::mt19937_64* rng) {
  std::normal_distribution<double> n(0, 1);
  return Eigen::Quaterniond{n(*rng), n(*rng), n(*rng), n(*rng)}.normalized();
}

// A figure of `count` segments, each hung from a random earlier one.
ik::Figure FramesRandomTree(int count, std::mt19937_64* rng) {
  ik::Figure figure;
  for (int i = 0; i < count; ++i) {
    ik::Segment s;
    s.name = "s" + std::to_string(i);
    s.parent = i == 0 ? -1 : std::uniform_int_distribution<int>(0, i - 1)(*rng);
    figure.segments.push_back(s);
  }
  return figure;
}

// The message of the InputError FramePoses throws ("" when none).
std::string FramesError(const ik::Figure& figure, const std::vector<ik::Pose>& poses,
                        double rate_hz) {
  try {
    FramePoses(figure, poses, rate_hz, "out/figure.bvh");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(FigureFrames, FileAxesAreAProperRotationTakingZUpToYUp) {
  const Eigen::Matrix3d c = FileFromWorld();
  EXPECT_LT((c * c.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-15);
  EXPECT_DOUBLE_EQ(c.determinant(), 1);
  // Up is the file's Y, forward its Z, left its X (glTF's axes).
  EXPECT_EQ(ToFile(Eigen::Vector3d::UnitZ()), Eigen::Vector3d::UnitY());
  EXPECT_EQ(ToFile(Eigen::Vector3d::UnitX()), Eigen::Vector3d::UnitZ());
  EXPECT_EQ(ToFile(Eigen::Vector3d::UnitY()), Eigen::Vector3d::UnitX());
  std::mt19937_64 rng(61);
  std::uniform_real_distribution<double> u(-3, 3);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d v = Draw3(u, rng);
    EXPECT_EQ(ToFile(v), Eigen::Vector3d(v.y(), v.z(), v.x()));
  }
}

TEST(FigureFrames, RotationsInFileAxesTurnFileVectorsAsTheWorldsTurnWorldVectors) {
  std::mt19937_64 rng(62);
  std::uniform_real_distribution<double> u(-3, 3), scale(0.2, 5);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Quaterniond q = FramesRandomRotation(&rng);
    const Eigen::Vector3d v = Draw3(u, rng);
    const Eigen::Quaterniond in_file = ToFile(q);
    EXPECT_NEAR(in_file.norm(), 1, 1e-12);
    EXPECT_LT((in_file * ToFile(v) - ToFile(q * v)).norm(), 1e-12);
    // A quaternion not of unit length stands for the same rotation.
    const Eigen::Quaterniond scaled(q.coeffs() * scale(rng));
    EXPECT_LT(ToFile(scaled).angularDistance(in_file), 1e-12);
    // Composition is kept: the file's rotations compose as ours do.
    const Eigen::Quaterniond p = FramesRandomRotation(&rng);
    EXPECT_LT(ToFile(p * q).angularDistance(ToFile(p) * ToFile(q)), 1e-12);
  }
}

TEST(FigureFrames, DepthFirstOrderOfRandomTreesPutsEachSubtreeTogetherAfterItsParent) {
  std::mt19937_64 rng(63);
  for (int t = 0; t < 200; ++t) {
    const ik::Figure figure =
        FramesRandomTree(std::uniform_int_distribution<int>(1, 30)(rng), &rng);
    const size_t n = figure.segments.size();
    const auto children = Children(figure);
    ASSERT_EQ(children.size(), n);
    size_t listed = 0;
    for (size_t s = 0; s < n; ++s) {
      EXPECT_TRUE(std::is_sorted(children[s].begin(), children[s].end()));  // figure order
      for (int c : children[s]) EXPECT_EQ(figure.segments[c].parent, static_cast<int>(s));
      listed += children[s].size();
    }
    EXPECT_EQ(listed, n - 1);  // every segment but the root, once
    const std::vector<int> order = DepthFirst(figure);
    ASSERT_EQ(order.size(), n);
    EXPECT_EQ(order[0], 0);
    std::vector<int> position(n, -1);
    for (size_t k = 0; k < n; ++k) position[order[k]] = static_cast<int>(k);
    EXPECT_EQ(std::count(position.begin(), position.end(), -1), 0);  // a permutation
    // Subtree sizes: a segment's subtree fills the places right after it.
    std::vector<int> size(n, 1);
    for (size_t s = n; s-- > 1;) size[figure.segments[s].parent] += size[s];
    for (size_t s = 0; s < n; ++s) {
      for (int k = position[s] + 1; k < position[s] + size[s]; ++k) {
        int a = order[k];
        while (a != static_cast<int>(s) && a != -1) a = figure.segments[a].parent;
        EXPECT_EQ(a, static_cast<int>(s))
            << "segment " << order[k] << " inside the subtree of " << s;
      }
      // Children in figure order.
      for (size_t c = 1; c < children[s].size(); ++c)
        EXPECT_LT(position[children[s][c - 1]], position[children[s][c]]);
    }
  }
}

TEST(FigureFrames, LeafEndIsTheMeanOfItsFarthestMarkersOrHalfItsLength) {
  std::mt19937_64 rng(64);
  std::uniform_real_distribution<double> u(-0.3, 0.3), share(0, 1);
  for (int t = 0; t < 300; ++t) {
    ik::Figure figure = FramesRandomTree(4, &rng);
    for (ik::Segment& s : figure.segments) s.offset = Draw3(u, rng);
    const int leaf = 3, bare = 2;
    for (int m = 0; m < 6; ++m) {
      // Some near the farthest (within 10 %), some well inside.
      figure.markers.push_back(
          {"m" + std::to_string(m), leaf, Draw3(u, rng).normalized() * (0.05 + 0.2 * share(rng))});
    }
    figure.markers.push_back(
        {"other", 1, Eigen::Vector3d(5, 5, 5)});  // on another segment: not this one's
    double farthest = 0;
    for (const ik::FigureMarker& m : figure.markers) {
      if (m.segment == leaf) farthest = std::max(farthest, m.offset.norm());
    }
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int count = 0;
    for (const ik::FigureMarker& m : figure.markers) {
      if (m.segment == leaf && m.offset.norm() >= 0.9 * farthest) {
        sum += m.offset;
        ++count;
      }
    }
    EXPECT_LT((EndPoint(figure, leaf) - sum / count).norm(), 1e-12);
    // No marker on it: half its length on along its parent's direction.
    EXPECT_LT((EndPoint(figure, bare) - 0.5 * figure.segments[bare].offset).norm(), 1e-15);
  }
  // Two head markers equally far across the front: the end between them, not on one side.
  ik::Figure head = FramesRandomTree(2, &rng);
  head.markers = {
      {"LFHD", 1, {0.08, 0.06, 0.1}}, {"RFHD", 1, {0.08, -0.06, 0.1}}, {"C7", 1, {-0.05, 0, 0.02}}};
  EXPECT_LT((EndPoint(head, 1) - Eigen::Vector3d(0.08, 0, 0.1)).norm(), 1e-15);
}

TEST(FigureFrames, UnsolvedFramesShowTheLastSolvedPoseAndLeadingOnesTheFirst) {
  const ik::Figure figure = Subject();
  std::mt19937_64 rng(65);
  for (int t = 0; t < 100; ++t) {
    const int frames = std::uniform_int_distribution<int>(1, 60)(rng);
    const double solved_share = std::uniform_real_distribution<double>(0.05, 1)(rng);
    std::vector<ik::Pose> poses(frames);
    int first = -1;
    for (int f = 0; f < frames; ++f) {
      if (std::bernoulli_distribution(solved_share)(rng) || (f == frames - 1 && first < 0)) {
        poses[f] = figure.ZeroPose(Eigen::Vector3d(f, 0, 1));
        if (first < 0) first = f;
      }
    }
    const std::vector<const ik::Pose*> shown = FramePoses(figure, poses, kRate, "figure.bvh");
    ASSERT_EQ(shown.size(), poses.size());
    for (int f = 0; f < frames; ++f) {
      int expected = f < first ? first : f;
      while (poses[expected].rotation.empty()) --expected;
      EXPECT_EQ(shown[f], &poses[expected]) << "frame " << f << " of " << frames;
    }
  }
}

TEST(FigureFrames, BadPosesAndRatesNameTheFileTheFrameAndWhatIsWrong) {
  const ik::Figure figure = Subject();
  const ik::Pose good = figure.ZeroPose(Eigen::Vector3d(0, 0, 1));
  const std::vector<ik::Pose> three = {good, good, good};
  for (const double rate : {0.0, -60.0, std::nan(""), HUGE_VAL}) {
    EXPECT_NE(FramesError(figure, three, rate).find("out/figure.bvh: frame rate must be positive"),
              std::string::npos)
        << rate;
  }
  EXPECT_EQ(FramesError(figure, std::vector<ik::Pose>(7), kRate),
            "out/figure.bvh: no solved pose among 7 frames");
  EXPECT_EQ(FramesError(figure, {}, kRate), "out/figure.bvh: no solved pose among 0 frames");

  std::vector<ik::Pose> short_pose = three;
  short_pose[2].rotation.pop_back();
  EXPECT_EQ(FramesError(figure, short_pose, kRate),
            "out/figure.bvh: frame 2: pose has " + std::to_string(figure.segments.size() - 1) +
                " rotations, the figure " + std::to_string(figure.segments.size()) + " segments");
  std::vector<ik::Pose> lost = three;
  lost[1].root_position.y() = std::nan("");
  EXPECT_EQ(FramesError(figure, lost, kRate),
            "out/figure.bvh: frame 1: root position is not finite");
  std::mt19937_64 rng(66);
  for (int t = 0; t < 20; ++t) {
    const int s =
        std::uniform_int_distribution<int>(0, static_cast<int>(figure.segments.size()) - 1)(rng);
    std::vector<ik::Pose> bad = three;
    bad[0].rotation[s] =
        t % 2 == 0 ? Eigen::Quaterniond(0, 0, 0, 0) : Eigen::Quaterniond(std::nan(""), 0, 0, 1);
    EXPECT_EQ(FramesError(figure, bad, kRate), "out/figure.bvh: frame 0: rotation of " +
                                                   figure.segments[s].name + " is not a rotation");
  }
  EXPECT_EQ(FramesError(figure, three, kRate), "");
}

}  // namespace
}  // namespace mocap::figure_io
