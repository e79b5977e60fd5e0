// figure.glb through the Khronos glTF validator, then read back through tinygltf: every node
// where the figure puts it.

#include "figure_io/gltf_writer.h"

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
#include <random>
#include <sstream>

#include "core/error.h"
#include "figure_io/bvh_writer.h"
#include "figure_io/sample_motion.h"
#include "figure_io/test_figures.h"
#include "sim/bvh.h"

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

// The Khronos validator passes the file without a warning; tinygltf reads it into `model`.
void ValidateAndLoad(const std::string& path, tinygltf::Model* model) {
  std::string output;
  ASSERT_EQ(RunCommand("node " + Root() + "/tools/gltf-validator/validate.mjs " + path, &output), 0)
      << output;
  EXPECT_NE(output.find(": 0 errors, 0 warnings"), std::string::npos) << output;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(model, &err, &warn, path)) << err;
}

// Two subjects in one file: each figure's nodes named NAME:segment and placed as its own poses
// place it; the Khronos validator passes it.
TEST_F(FigureFiles, GlbHoldsSeveralFigures) {
  std::vector<ik::Pose> beside = poses_;
  for (ik::Pose& p : beside) p.root_position += Eigen::Vector3d(1.2, -0.4, 0);
  const std::string path = File("figures.glb");
  WriteGlb(path, {{"A", figure_, poses_}, {"B", figure_, beside}}, kRate);
  tinygltf::Model model;
  ASSERT_NO_FATAL_FAILURE(ValidateAndLoad(path, &model));
  ASSERT_EQ(model.nodes.size(), 2 * figure_.segments.size());
  std::map<std::string, int> node_of;
  for (size_t i = 0; i < model.nodes.size(); ++i)
    node_of[model.nodes[i].name] = static_cast<int>(i);
  for (const int f : kChecked) {
    const std::vector<Eigen::Affine3d> world = NodesAt(model, f);
    const std::vector<ik::Pose>& shifted = beside;
    for (const auto& [name, poses] : {std::pair{"A", &poses_}, std::pair{"B", &shifted}}) {
      const ik::PoseInWorld placed = figure_.Place(Shown(*poses, f));
      for (size_t s = 0; s < figure_.segments.size(); ++s) {
        const std::string node = std::string(name) + ":" + figure_.segments[s].name;
        ASSERT_TRUE(node_of.count(node)) << node;
        EXPECT_LT((world[node_of[node]].translation() - YUp(placed.joint_centre[s])).norm(), 1e-5)
            << "frame " << f << " " << node;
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

// Random rigid bodies: `count` of 3-6 markers each, turning and moving on random smooth paths,
// each not placed over a random stretch (the first from frame 0, so that it holds its first
// placed pose before it).
std::vector<BodyTrack> RandomBodies(int count, std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::uniform_int_distribution<int> markers(3, 6), start(0, kFrames - 40), length(5, 40);
  std::vector<BodyTrack> bodies;
  for (int b = 0; b < count; ++b) {
    BodyTrack& body = bodies.emplace_back();
    body.name = "body" + std::to_string(b);
    for (int m = markers(*rng); m > 0; --m)
      body.markers.push_back(0.1 * Eigen::Vector3d(u(*rng), u(*rng), u(*rng)));
    const Eigen::Vector3d centre(2 * u(*rng), 2 * u(*rng), 1 + 0.5 * u(*rng)),
        axis = Eigen::Vector3d(u(*rng), u(*rng), u(*rng)).normalized();
    const double turn_rate = 3 * u(*rng);
    const int hidden_from = b == 0 ? 0 : start(*rng), hidden_to = hidden_from + length(*rng);
    for (int f = 0; f < kFrames; ++f) {
      const double t = f / kRate;
      BodySample s;
      s.position = centre + Eigen::Vector3d(0.5 * std::sin(1.3 * t), 0.4 * std::cos(0.7 * t),
                                            0.2 * std::sin(2.1 * t));
      s.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(turn_rate * t, axis));
      s.placed = f < hidden_from || f >= hidden_to;
      body.frames.push_back(s);
    }
  }
  return bodies;
}

// Rigid bodies beside the figure: the validator passes the file; each body's node places its
// markers where its pose does (YUp) at every placed frame, holds the last placed pose scaled to
// nothing where it is not placed; bad bodies are refused, naming the body.
TEST_F(FigureFiles, GlbPosesEveryRigidBody) {
  std::mt19937 rng(20261224);
  const std::vector<BodyTrack> bodies = RandomBodies(3, &rng);
  const std::string path = File("bodies.glb");
  WriteGlb(path, {{"", figure_, poses_}}, kRate, SampleMarkers(figure_, poses_), bodies);
  tinygltf::Model model;
  ASSERT_NO_FATAL_FAILURE(ValidateAndLoad(path, &model));
  std::map<std::string, int> node_of;
  for (size_t i = 0; i < model.nodes.size(); ++i)
    node_of[model.nodes[i].name] = static_cast<int>(i);
  ASSERT_TRUE(node_of.count("bodies"));
  EXPECT_EQ(model.nodes[node_of["bodies"]].children.size(), bodies.size());
  for (int f = 0; f < kFrames; f += 7) {
    const std::vector<Eigen::Affine3d> world = NodesAt(model, f);
    for (const BodyTrack& b : bodies) {
      ASSERT_TRUE(node_of.count(b.name)) << b.name;
      const Eigen::Affine3d& w = world[node_of[b.name]];
      // The pose it shows: its own where placed, else the last placed one (before any: the first).
      int shown = f;
      while (shown > 0 && !b.frames[shown].placed) --shown;
      while (!b.frames[shown].placed) ++shown;
      const BodySample& s = b.frames[shown];
      if (!b.frames[f].placed) {
        EXPECT_LT(w.linear().norm(), 1e-9)
            << b.name << " frame " << f << " is not placed but shown";
        continue;
      }
      for (const Eigen::Vector3d& m : b.markers) {
        EXPECT_LT((w * YUp(m) - YUp(Eigen::Vector3d(s.rotation * m + s.position))).norm(), 1e-5)
            << b.name << " frame " << f;
      }
    }
  }
  // Its mesh: a bone from the body's origin to each marker (a vertex at each).
  const tinygltf::Mesh& mesh = model.meshes[model.nodes[node_of[bodies[1].name]].mesh];
  EXPECT_EQ(mesh.name, bodies[1].name);
  const int positions = mesh.primitives.at(0).attributes.at("POSITION");
  for (const Eigen::Vector3d& m : bodies[1].markers) {
    double nearest = INFINITY;
    for (size_t v = 0; v < model.accessors[positions].count; ++v) {
      const std::vector<float> p = Element(model, positions, v);
      nearest = std::min(nearest, (Eigen::Vector3d(p[0], p[1], p[2]) - YUp(m)).norm());
    }
    EXPECT_LT(nearest, 1e-6);
  }

  std::vector<BodyTrack> short_body = bodies;
  short_body[2].frames.pop_back();
  try {
    WriteGlb(path, {{"", figure_, poses_}}, kRate, {}, short_body);
    ADD_FAILURE() << "a body of other length was written";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("body 'body2' has"), std::string::npos) << e.what();
  }
  std::vector<BodyTrack> not_finite = bodies;
  not_finite[1].frames[33].placed = true;
  not_finite[1].frames[33].position.x() = NAN;
  try {
    WriteGlb(path, {{"", figure_, poses_}}, kRate, {}, not_finite);
    ADD_FAILURE() << "a body's pose that is not finite was written";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("frame 33: body 'body1'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mocap::figure_io
