// figure.bvh read back by a reader of its own (hierarchy and motion reproduce every place) and
// by the twin's BVH reader; bad arguments named.

#include "figure_io/bvh_writer.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <tiny_gltf.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>

#include "core/error.h"
#include "figure_io/gltf_writer.h"
#include "figure_io/sample_motion.h"
#include "figure_io/test_figures.h"
#include "sim/bvh.h"

namespace mocap::figure_io {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// BVH: a reader of its own.

struct Joint {
  std::string name;
  int parent = -1;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  std::vector<std::string> channels;
  bool end_site = false;
  Eigen::Vector3d end = Eigen::Vector3d::Zero();
};

struct Bvh {
  std::vector<Joint> joints;
  int frames = 0;
  double frame_time = 0;
  std::vector<std::vector<double>> values;  // (frames x channels)
};

class BvhReader {
 public:
  explicit BvhReader(const std::string& path) {
    std::ifstream in(path);
    std::string token;
    while (in >> token) tokens_.push_back(token);
  }

  Bvh Read() {
    Bvh bvh;
    Expect("HIERARCHY");
    Expect("ROOT");
    ReadJoint(bvh, -1);
    Expect("MOTION");
    Expect("Frames:");
    bvh.frames = std::stoi(Next());
    Expect("Frame");
    Expect("Time:");
    bvh.frame_time = std::stod(Next());
    size_t channels = 0;
    for (const Joint& j : bvh.joints) channels += j.channels.size();
    for (int f = 0; f < bvh.frames; ++f) {
      std::vector<double> row;
      for (size_t c = 0; c < channels; ++c) row.push_back(std::stod(Next()));
      bvh.values.push_back(std::move(row));
    }
    EXPECT_EQ(at_, tokens_.size()) << "values beyond the frames";
    return bvh;
  }

 private:
  std::string Next() {
    if (at_ >= tokens_.size()) throw std::runtime_error("BVH ends early");
    return tokens_[at_++];
  }
  void Expect(const std::string& word) {
    const std::string got = Next();
    if (got != word) throw std::runtime_error("expected '" + word + "', got '" + got + "'");
  }
  Eigen::Vector3d Vector() {
    Eigen::Vector3d v;
    for (int k = 0; k < 3; ++k) v[k] = std::stod(Next());
    return v;
  }
  void ReadJoint(Bvh& bvh, int parent) {
    const int index = static_cast<int>(bvh.joints.size());
    bvh.joints.push_back({});
    bvh.joints[index].name = Next();
    bvh.joints[index].parent = parent;
    Expect("{");
    for (std::string t = Next(); t != "}"; t = Next()) {
      if (t == "OFFSET") {
        bvh.joints[index].offset = Vector();
      } else if (t == "CHANNELS") {
        const int n = std::stoi(Next());
        for (int c = 0; c < n; ++c) bvh.joints[index].channels.push_back(Next());
      } else if (t == "JOINT") {
        ReadJoint(bvh, index);
      } else if (t == "End") {
        Expect("Site");
        Expect("{");
        Expect("OFFSET");
        bvh.joints[index].end_site = true;
        bvh.joints[index].end = Vector();
        Expect("}");
      } else {
        throw std::runtime_error("unexpected '" + t + "' in joint " + bvh.joints[index].name);
      }
    }
  }

  std::vector<std::string> tokens_;
  size_t at_ = 0;
};

// World transforms of every joint at frame f under the standard convention:
// world = parent * T(offset) * [T(position channels)] * R(rotation channels, in order).
std::vector<Eigen::Isometry3d> Compose(const Bvh& bvh, int f) {
  std::vector<Eigen::Isometry3d> world(bvh.joints.size());
  size_t v = 0;
  for (size_t j = 0; j < bvh.joints.size(); ++j) {
    const Joint& joint = bvh.joints[j];
    Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
    local.translate(joint.offset);
    for (const std::string& c : joint.channels) {
      const double value = bvh.values[f][v++];
      const int axis = c[0] - 'X';
      if (c.substr(1) == "position") {
        local.translate(value * Eigen::Vector3d::Unit(axis));
      } else {
        local.rotate(Eigen::AngleAxisd(value * M_PI / 180, Eigen::Vector3d::Unit(axis)));
      }
    }
    world[j] = joint.parent < 0 ? local : world[joint.parent] * local;
  }
  return world;
}

TEST_F(FigureFiles, BvhHierarchyAndMotionReproducePlace) {
  const std::string path = File("figure.bvh");
  WriteBvh(path, figure_, poses_, kRate);
  const Bvh bvh = BvhReader(path).Read();
  const double cm = 100;

  ASSERT_EQ(bvh.joints.size(), figure_.segments.size());
  std::map<std::string, int> joint_of;
  for (size_t j = 0; j < bvh.joints.size(); ++j) joint_of[bvh.joints[j].name] = static_cast<int>(j);
  EXPECT_EQ(bvh.joints[0].name, "pelvis");
  EXPECT_EQ(bvh.joints[0].channels.size(), 6u);
  EXPECT_EQ(bvh.joints[0].offset.norm(), 0.0);
  for (size_t s = 0; s < figure_.segments.size(); ++s) {
    const ik::Segment& seg = figure_.segments[s];
    ASSERT_TRUE(joint_of.count(seg.name)) << seg.name;
    const Joint& j = bvh.joints[joint_of[seg.name]];
    if (seg.parent < 0) continue;
    EXPECT_EQ(bvh.joints[j.parent].name, figure_.segments[seg.parent].name) << seg.name;
    EXPECT_EQ(j.channels.size(), 3u) << seg.name;
    EXPECT_LT((j.offset / cm - YUp(seg.offset)).norm(), 1e-7) << seg.name;
    const bool leaf =
        std::none_of(figure_.segments.begin(), figure_.segments.end(),
                     [&](const ik::Segment& o) { return o.parent == static_cast<int>(s); });
    EXPECT_EQ(j.end_site, leaf) << seg.name;
    if (leaf) {
      EXPECT_GT(j.end.norm() / cm, 0.05) << seg.name << ": end site too short to see";
    }
  }
  EXPECT_EQ(bvh.frames, kFrames);
  EXPECT_NEAR(bvh.frame_time, 1 / kRate, 1e-9);

  for (const int f : kChecked) {
    const ik::PoseInWorld placed = figure_.Place(Shown(poses_, f));
    const std::vector<Eigen::Isometry3d> world = Compose(bvh, f);
    for (size_t s = 0; s < figure_.segments.size(); ++s) {
      const Eigen::Isometry3d& w = world[joint_of[figure_.segments[s].name]];
      EXPECT_LT((w.translation() / cm - YUp(placed.joint_centre[s])).norm(), 1e-4)
          << "frame " << f << " " << figure_.segments[s].name;
      EXPECT_LT(AngleBetween(w.linear(), YUp(placed.rotation[s].toRotationMatrix())), 1e-6)
          << "frame " << f << " " << figure_.segments[s].name;
    }
  }
  // A hinge turns about one file axis only: the two other angles of the knee stay zero.
  const Joint& knee = bvh.joints[joint_of["shank_l"]];
  size_t first = 0;
  for (int j = 0; j < joint_of["shank_l"]; ++j) first += bvh.joints[j].channels.size();
  for (int f = 0; f < kFrames; ++f) {
    int nonzero = 0;
    for (size_t c = 0; c < knee.channels.size(); ++c)
      nonzero += std::abs(bvh.values[f][first + c]) > 1e-5;
    EXPECT_LE(nonzero, 1) << "frame " << f;
  }
  // No 360 deg jumps between neighbouring frames (the root's heading passes 180 deg).
  for (int f = 1; f < kFrames; ++f) {
    for (size_t c = 3; c < bvh.values[f].size(); ++c)
      ASSERT_LT(std::abs(bvh.values[f][c] - bvh.values[f - 1][c]), 30) << f;
  }
}

TEST_F(FigureFiles, BvhReadsBackThroughSimsReaderInMetres) {
  const std::string path = File("metres.bvh");
  BvhOptions options;
  options.units_per_metre = 1;
  WriteBvh(path, figure_, poses_, kRate, options);
  const sim::BvhClip clip = sim::LoadBvh(path);
  ASSERT_EQ(clip.frames.size(), static_cast<size_t>(kFrames));
  for (const int f : kChecked) {
    const ik::PoseInWorld placed = figure_.Place(Shown(poses_, f));
    const std::vector<Eigen::Vector3d> positions = clip.JointPositions(f);
    for (size_t s = 0; s < figure_.segments.size(); ++s) {
      const int j = clip.FindJoint(figure_.segments[s].name);
      ASSERT_GE(j, 0);
      EXPECT_LT((positions[j] - YUp(placed.joint_centre[s])).norm(), 1e-4) << "frame " << f;
    }
  }
}

TEST_F(FigureFiles, BadArgumentsNameWhatIsWrong) {
  auto message = [&](auto write) -> std::string {
    try {
      write();
    } catch (const InputError& e) {
      return e.what();
    }
    return "(no InputError)";
  };
  const std::string path = File("bad.bvh");
  EXPECT_NE(message([&] { WriteBvh(path, figure_, poses_, 0); }).find("frame rate"),
            std::string::npos);
  std::vector<ik::Pose> short_pose = poses_;
  short_pose[7].rotation.pop_back();
  const std::string wrong = message([&] { WriteBvh(path, figure_, short_pose, kRate); });
  EXPECT_NE(wrong.find("frame 7"), std::string::npos) << wrong;
  const std::string none =
      message([&] { WriteBvh(path, figure_, std::vector<ik::Pose>(3), kRate); });
  EXPECT_NE(none.find("no solved pose"), std::string::npos) << none;
  std::vector<ik::Pose> nan = poses_;
  nan[9].rotation[4].w() = NAN;
  const std::string not_rotation = message([&] { WriteGlb(File("bad.glb"), figure_, nan, kRate); });
  EXPECT_NE(not_rotation.find("frame 9: rotation of " + figure_.segments[4].name),
            std::string::npos)
      << not_rotation;

  MarkerTracks markers = SampleMarkers(figure_, poses_);
  markers.frames[11].pop_back();
  const std::string marker_count =
      message([&] { WriteGlb(File("bad.glb"), figure_, poses_, kRate, markers); });
  EXPECT_NE(marker_count.find("frame 11"), std::string::npos) << marker_count;
  markers.frames.pop_back();
  EXPECT_NE(
      message([&] { WriteGlb(File("bad.glb"), figure_, poses_, kRate, markers); }).find("frames"),
      std::string::npos);

  EXPECT_THROW(WriteBvh(File("no/such/dir/x.bvh"), figure_, poses_, kRate), RuntimeFailure);
  EXPECT_THROW(WriteGlb(File("no/such/dir/x.glb"), figure_, poses_, kRate), RuntimeFailure);
}

}  // namespace
}  // namespace mocap::figure_io
