// figure.glb through the Khronos glTF validator, then read back through tinygltf: every node
// where the figure puts it.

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
#include "figure_io/test_figures.h"

namespace mocap::figure_io {
namespace {

namespace fs = std::filesystem;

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

// Two subjects in one file: each figure's nodes named NAME:segment and placed as its own poses
// place it; the Khronos validator passes it.
TEST_F(FigureFiles, GlbHoldsSeveralFigures) {
  std::vector<ik::Pose> beside = poses_;
  for (ik::Pose& p : beside) p.root_position += Eigen::Vector3d(1.2, -0.4, 0);
  const std::string path = File("figures.glb");
  WriteGlb(path, {{"A", figure_, poses_}, {"B", figure_, beside}}, kRate);
  std::string output;
  ASSERT_EQ(RunCommand("node " + Root() + "/tools/gltf-validator/validate.mjs " + path, &output), 0) << output;
  EXPECT_NE(output.find(": 0 errors, 0 warnings"), std::string::npos) << output;

  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, path)) << err;
  ASSERT_EQ(model.nodes.size(), 2 * figure_.segments.size());
  std::map<std::string, int> node_of;
  for (size_t i = 0; i < model.nodes.size(); ++i) node_of[model.nodes[i].name] = static_cast<int>(i);
  for (const int f : kChecked) {
    const std::vector<Eigen::Affine3d> world = NodesAt(model, f);
    const std::vector<ik::Pose>& shifted = beside;
    for (const auto& [name, poses] : {std::pair{"A", &poses_}, std::pair{"B", &shifted}}) {
      const ik::PoseInWorld placed = figure_.Place(Shown(*poses, f));
      for (size_t s = 0; s < figure_.segments.size(); ++s) {
        const std::string node = std::string(name) + ":" + figure_.segments[s].name;
        ASSERT_TRUE(node_of.count(node)) << node;
        EXPECT_LT((world[node_of[node]].translation() - YUp(placed.joint_centre[s])).norm(), 1e-5) << "frame " << f << " " << node;
      }
    }
  }
  // Figures of other lengths are refused, naming both.
  beside.pop_back();
  try {
    WriteGlb(path, {{"A", figure_, poses_}, {"B", figure_, beside}}, kRate);
    ADD_FAILURE() << "figures of other lengths were written";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("figure 'B' has"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mocap::figure_io
