#include "io/rigid_body_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "core/error.h"
#include "core/random_draws.h"

namespace mocap::io {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("mocap_rigid_body_file_test_" + name)).string();
}

std::string Write(const std::string& name, const std::string& text) {
  const std::string path = TempPath(name);
  std::ofstream(path) << text;
  return path;
}

std::string BodiesFileErrorOf(const std::string& path) {
  try {
    ReadRigidBodies(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(RigidBodyFile, RandomBodiesReadBackAsWritten) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> coordinate(-0.15, 0.15);
  std::vector<recon::RigidBodyDefinition> bodies;
  while (bodies.size() < 3) {
    recon::RigidBodyDefinition body;
    body.name = "body" + std::to_string(bodies.size());
    for (int m = 0; m < 4 + static_cast<int>(bodies.size()); ++m)
      body.markers.push_back(Draw3(coordinate, rng));
    body.pivot = Draw3(coordinate, rng);
    body.diameter_m = 0.0095;
    if (bodies.size() == 1) body.start_position = Eigen::Vector3d(1, -0.5, 0.8);
    try {
      recon::ValidateRigidBody(body, {});
    } catch (const InputError&) {
      continue;  // a draw close to symmetric: drawn again
    }
    bodies.push_back(body);
  }
  const std::string path = TempPath("round_trip.yaml");
  WriteRigidBodies(bodies, path);
  const std::vector<recon::RigidBodyDefinition> read = ReadRigidBodies(path);
  ASSERT_EQ(read.size(), bodies.size());
  for (size_t b = 0; b < bodies.size(); ++b) {
    EXPECT_EQ(read[b].name, bodies[b].name);
    EXPECT_EQ(read[b].diameter_m, bodies[b].diameter_m);
    EXPECT_LT((read[b].pivot - bodies[b].pivot).norm(), 1e-9);
    ASSERT_EQ(read[b].markers.size(), bodies[b].markers.size());
    for (size_t m = 0; m < bodies[b].markers.size(); ++m)
      EXPECT_LT((read[b].markers[m] - bodies[b].markers[m]).norm(), 1e-9);
    EXPECT_EQ(read[b].start_position.has_value(), bodies[b].start_position.has_value());
  }
}

TEST(RigidBodyFile, BadBodiesAreNamedWithTheFileAndLine) {
  const std::string head = "format: mocap-rigid-bodies\nversion: 1\nbodies:\n";
  const std::string two =
      Write("two.yaml", head + "  - name: wand\n    markers: [[0, 0, 0], [0.1, 0, 0]]\n");
  EXPECT_NE(BodiesFileErrorOf(two).find(two + ":4"), std::string::npos) << BodiesFileErrorOf(two);
  EXPECT_NE(
      BodiesFileErrorOf(two).find("rigid body 'wand': 2 marker(s); a body needs three or more"),
      std::string::npos);
  const std::string mirror =
      Write("mirror.yaml", head +
                               "  - name: kite\n    markers: [[-0.05, 0, 0], [0.05, 0, 0], [0, "
                               "0.12, 0], [0, -0.04, 0]]\n");
  EXPECT_NE(BodiesFileErrorOf(mirror).find(
                "rigid body 'kite': its layout fits itself with M1 on M2, M2 on M1"),
            std::string::npos)
      << BodiesFileErrorOf(mirror);
  const std::string typo =
      Write("typo.yaml",
            head + "  - name: box\n    marker_m: [[0, 0, 0], [0.1, 0, 0], [0, 0.13, 0.02]]\n");
  EXPECT_NE(BodiesFileErrorOf(typo).find("unknown key 'marker_m'"), std::string::npos)
      << BodiesFileErrorOf(typo);
  const std::string body = "    markers: [[0, 0, 0], [0.1, 0, 0], [0.03, 0.13, 0.02]]\n";
  const std::string twice =
      Write("twice.yaml", head + "  - name: box\n" + body + "  - name: box\n" + body);
  EXPECT_NE(BodiesFileErrorOf(twice).find("a second body named 'box'"), std::string::npos)
      << BodiesFileErrorOf(twice);
  EXPECT_NE(BodiesFileErrorOf(TempPath("absent.yaml")).find("absent.yaml"), std::string::npos);
}

}  // namespace
}  // namespace mocap::io
