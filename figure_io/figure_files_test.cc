// The figure files read back: the BVH by a small parser of its own here (and by sim's strict
// reader), the .glb by tinygltf's loader and by the Khronos glTF validator (node, in
// tools/gltf-validator/); both must reproduce Figure::Place's joint centres and rotations.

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
#include "figure_io/bvh_writer.h"
#include "figure_io/gltf_writer.h"
#include "figure_io/sample_motion.h"
#include "sim/bvh.h"

namespace mocap::figure_io {
namespace {

namespace fs = std::filesystem;

constexpr double kRate = 120;
constexpr int kFrames = 300;
// Frames left unsolved (empty Pose): the files must repeat the pose before them.
constexpr int kGapFrom = 100, kGapTo = 104;
// Sampled frames: first, around and inside the gap, after the root's heading passes 180 deg
// (frame 222), last.
const int kChecked[] = {0, 1, 57, 99, 101, 104, 181, 230, 250, kFrames - 1};

std::string Root() {
  const char* root = std::getenv("MOCAP_ROOT");
  return root != nullptr ? root : ".";
}

// The documented axes, written out here rather than taken from the library: file (x, y, z) =
// world (y, z, x).
Eigen::Vector3d YUp(const Eigen::Vector3d& v) { return {v.y(), v.z(), v.x()}; }
Eigen::Matrix3d YUp(const Eigen::Matrix3d& r) {
  Eigen::Matrix3d c;
  c << 0, 1, 0, 0, 0, 1, 1, 0, 0;
  return c * r * c.transpose();
}

double AngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

// A subject that is not the reference: every segment and marker offset scaled by 1.07, the
// left upper arm 2 cm longer.
ik::Figure Subject() {
  ik::Figure figure = ik::Figure::Reference(MarkerSet::Load(Root() + "/models/markers.yaml"));
  for (ik::Segment& s : figure.segments) s.offset *= 1.07;
  for (ik::FigureMarker& m : figure.markers) m.offset *= 1.07;
  figure.segments[figure.Find("forearm_l")].offset.y() += 0.02;
  return figure;
}

std::vector<ik::Pose> Poses(const ik::Figure& figure) {
  std::vector<ik::Pose> poses = SamplePoses(figure, kFrames, kRate);
  for (int f = kGapFrom; f < kGapTo; ++f) poses[f] = ik::Pose{};
  return poses;
}

// The pose a frame must show: its own, or inside the gap the last one before it.
const ik::Pose& Shown(const std::vector<ik::Pose>& poses, int f) {
  while (poses[f].rotation.empty()) --f;
  return poses[f];
}

class FigureFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("figure_io_test_" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string File(const std::string& name) const { return (dir_ / name).string(); }

  const ik::Figure figure_ = Subject();
  const std::vector<ik::Pose> poses_ = Poses(figure_);
  fs::path dir_;
};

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

// ---------------------------------------------------------------------------------------------
// glTF binary: the Khronos validator, then tinygltf's loader.

// Runs a command, returning its exit status and output.
int RunCommand(const std::string& command, std::string* output) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return -1;
  char buffer[4096];
  size_t n;
  while ((n = fread(buffer, 1, sizeof(buffer), pipe)) > 0) output->append(buffer, n);
  const int status = pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST_F(FigureFiles, GlbPassesTheKhronosValidator) {
  const std::string path = File("figure.glb");
  WriteGlb(path, figure_, poses_, kRate, SampleMarkers(figure_, poses_));
  const std::string validator = Root() + "/tools/gltf-validator";
  ASSERT_TRUE(fs::exists(validator + "/node_modules/gltf-validator"))
      << "the validator is not installed: run `npm ci --prefix tools/gltf-validator`";
  std::string output;
  const int status = RunCommand("node " + validator + "/validate.mjs " + path, &output);
  std::cout << output;
  ASSERT_EQ(status, 0) << output;
  EXPECT_NE(output.find(": 0 errors, 0 warnings"), std::string::npos) << output;
}

// Reads element i of an accessor as floats.
std::vector<float> Element(const tinygltf::Model& model, int accessor, size_t i) {
  const tinygltf::Accessor& a = model.accessors[accessor];
  const tinygltf::BufferView& view = model.bufferViews[a.bufferView];
  EXPECT_EQ(a.componentType, TINYGLTF_COMPONENT_TYPE_FLOAT);
  const size_t n = tinygltf::GetNumComponentsInType(a.type);
  const size_t stride = view.byteStride != 0 ? view.byteStride : n * sizeof(float);
  EXPECT_LT(i, a.count);
  EXPECT_LE(a.byteOffset + (a.count - 1) * stride + n * sizeof(float), view.byteLength);
  std::vector<float> out(n);
  std::memcpy(out.data(),
              model.buffers[view.buffer].data.data() + view.byteOffset + a.byteOffset + i * stride,
              n * sizeof(float));
  return out;
}

// Every node's world transform at keyframe k, from its static values and the animation.
std::vector<Eigen::Affine3d> NodesAt(const tinygltf::Model& model, size_t k) {
  const size_t n = model.nodes.size();
  std::vector<Eigen::Vector3d> t(n, Eigen::Vector3d::Zero()), s(n, Eigen::Vector3d::Ones());
  std::vector<Eigen::Quaterniond> r(n, Eigen::Quaterniond::Identity());
  for (size_t i = 0; i < n; ++i) {
    const tinygltf::Node& node = model.nodes[i];
    EXPECT_TRUE(node.matrix.empty());
    if (!node.translation.empty())
      t[i] = Eigen::Vector3d(node.translation[0], node.translation[1], node.translation[2]);
    if (!node.scale.empty()) s[i] = Eigen::Vector3d(node.scale[0], node.scale[1], node.scale[2]);
    if (!node.rotation.empty())
      r[i] = Eigen::Quaterniond(node.rotation[3], node.rotation[0], node.rotation[1],
                                node.rotation[2]);
  }
  for (const tinygltf::AnimationChannel& c : model.animations[0].channels) {
    const std::vector<float> v = Element(model, model.animations[0].samplers[c.sampler].output, k);
    if (c.target_path == "translation") t[c.target_node] = Eigen::Vector3d(v[0], v[1], v[2]);
    if (c.target_path == "scale") s[c.target_node] = Eigen::Vector3d(v[0], v[1], v[2]);
    if (c.target_path == "rotation") r[c.target_node] = Eigen::Quaterniond(v[3], v[0], v[1], v[2]);
  }
  std::vector<int> parent(n, -1);
  for (size_t i = 0; i < n; ++i) {
    for (const int c : model.nodes[i].children) parent[c] = static_cast<int>(i);
  }
  std::vector<Eigen::Affine3d> world(n);
  std::vector<bool> done(n, false);
  std::function<const Eigen::Affine3d&(int)> at = [&](int i) -> const Eigen::Affine3d& {
    if (!done[i]) {
      Eigen::Affine3d local = Eigen::Translation3d(t[i]) * r[i].normalized() * Eigen::Scaling(s[i]);
      world[i] = parent[i] < 0 ? local : at(parent[i]) * local;
      done[i] = true;
    }
    return world[i];
  };
  for (size_t i = 0; i < n; ++i) at(static_cast<int>(i));
  return world;
}

TEST_F(FigureFiles, GlbReadsBackThroughTinygltf) {
  const std::string path = File("figure.glb");
  const MarkerTracks markers = SampleMarkers(figure_, poses_);
  WriteGlb(path, figure_, poses_, kRate, markers);

  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, path)) << err;
  EXPECT_EQ(warn, "");
  ASSERT_EQ(model.buffers.size(), 1u);
  ASSERT_EQ(model.animations.size(), 1u);
  const tinygltf::Animation& animation = model.animations[0];
  // One time accessor for every sampler, LINEAR, keyframe i at i / rate.
  const int time = animation.samplers.at(0).input;
  for (const tinygltf::AnimationSampler& s : animation.samplers) {
    EXPECT_EQ(s.input, time);
    EXPECT_EQ(s.interpolation, "LINEAR");
  }
  ASSERT_EQ(model.accessors[time].count, static_cast<size_t>(kFrames));
  for (const int f : kChecked) EXPECT_NEAR(Element(model, time, f)[0], f / kRate, 1e-6);

  std::map<std::string, int> node_of;
  for (size_t i = 0; i < model.nodes.size(); ++i)
    node_of[model.nodes[i].name] = static_cast<int>(i);
  for (const ik::Segment& seg : figure_.segments) {
    ASSERT_TRUE(node_of.count(seg.name)) << seg.name;
    const tinygltf::Node& node = model.nodes[node_of[seg.name]];
    EXPECT_GE(node.mesh, 0) << seg.name << ": nothing to see";
    if (seg.parent >= 0) {
      EXPECT_NE(std::find(model.nodes[node_of[figure_.segments[seg.parent].name]].children.begin(),
                          model.nodes[node_of[figure_.segments[seg.parent].name]].children.end(),
                          node_of[seg.name]),
                model.nodes[node_of[figure_.segments[seg.parent].name]].children.end())
          << seg.name;
    }
  }
  for (const int f : kChecked) {
    const ik::PoseInWorld placed = figure_.Place(Shown(poses_, f));
    const std::vector<Eigen::Affine3d> world = NodesAt(model, f);
    for (size_t s = 0; s < figure_.segments.size(); ++s) {
      const Eigen::Affine3d& w = world[node_of[figure_.segments[s].name]];
      EXPECT_LT((w.translation() - YUp(placed.joint_centre[s])).norm(), 1e-5)
          << "frame " << f << " " << figure_.segments[s].name;
      EXPECT_LT(AngleBetween(w.linear(), YUp(placed.rotation[s].toRotationMatrix())), 2e-5)
          << "frame " << f << " " << figure_.segments[s].name;
    }
    for (size_t m = 0; m < markers.names.size(); ++m) {
      ASSERT_TRUE(node_of.count(markers.names[m]));
      const Eigen::Affine3d& w = world[node_of[markers.names[m]]];
      const MarkerSample& sample = markers.frames[f][m];
      if (sample.present) {
        EXPECT_LT((w.translation() - YUp(sample.position)).norm(), 1e-5)
            << "frame " << f << " " << markers.names[m];
        EXPECT_NEAR(w.linear().determinant(), 1.0, 1e-6);
      } else {
        EXPECT_NEAR(w.linear().norm(), 0.0, 1e-9)
            << "frame " << f << " " << markers.names[m] << " hidden, yet shown";
      }
    }
  }
  // A hidden marker stays where it was last seen: marker 3 is hidden for frames 26-29.
  const int m = 3;
  ASSERT_FALSE(markers.frames[27][m].present);
  EXPECT_LT((NodesAt(model, 27)[node_of[markers.names[m]]].translation() -
             YUp(markers.frames[25][m].position))
                .norm(),
            1e-5);
}

}  // namespace
}  // namespace mocap::figure_io
