// The figure controller rank (live/controller_node.h) in a real MPI world: rank 0 sends itself
// drawn joints messages as the server sends them, then the end; the node writes them all.

#include "live/controller_node.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <vector>

#include "ik/figure.h"
#include "live/camera_node.h"
#include "live/mpi_child_test_support.h"

namespace mocap::live {
namespace {

std::vector<std::string> Fields(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  for (std::string f; std::getline(s, f, ',');) out.push_back(f);
  return out;
}

TEST(ControllerNode, WritesEveryJointsMessageInOrderUntilTheEnd) {
  const char* root = std::getenv("MOCAP_ROOT");  // ctest runs from the repository root
  const MarkerSet markers =
      MarkerSet::Load(std::string(root != nullptr ? root : ".") + "/models/markers.yaml");
  const ik::Figure figure = ik::Figure::Reference(markers);
  const size_t width = static_cast<size_t>(figure.num_dofs()) + 2;
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> angle(-3, 3);
  for (int trial = 0; trial < 2; ++trial) {
    const int frames = static_cast<int>(rng() % 40) + 1;
    std::vector<std::vector<double>> sent;
    for (int f = 0; f < frames; ++f) {
      std::vector<double> msg(width);
      msg[0] = static_cast<double>(1000 * trial + 3 * f);  // frame ids with gaps
      for (size_t k = 1; k < width; ++k) msg[k] = angle(rng);
      sent.push_back(msg);
    }
    const std::string dir = testing::TempDir() + "/controller_node_" + std::to_string(getpid()) +
                            "_" + std::to_string(trial);
    const std::string outcome = RunInMpiChild([&] {
      std::vector<MPI_Request> requests(sent.size() + 1);
      for (size_t f = 0; f < sent.size(); ++f) {
        MPI_Isend(sent[f].data(), static_cast<int>(width), MPI_DOUBLE, 0, kTagJoints,
                  MPI_COMM_WORLD, &requests[f]);
      }
      MPI_Isend(nullptr, 0, MPI_DOUBLE, 0, kTagEnd, MPI_COMM_WORLD, &requests.back());
      RunControllerNode(markers, dir);
      MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
      return std::string("returned");
    });
    ASSERT_EQ(outcome, "returned");
    std::ifstream in(dir + "/controller_joints.csv");
    std::string line;
    ASSERT_TRUE(std::getline(in, line));
    const std::vector<std::string> header = Fields(line);
    ASSERT_EQ(header.size(), width);
    EXPECT_EQ(header.front(), "frame");
    EXPECT_EQ(header[1], figure.DofNames()[0]);
    EXPECT_EQ(header.back(), "residual_rms_mm");
    int rows = 0;
    while (std::getline(in, line)) {
      ASSERT_LT(rows, frames);
      const std::vector<std::string> row = Fields(line);
      ASSERT_EQ(row.size(), width);
      EXPECT_EQ(std::stoll(row[0]), static_cast<int64_t>(sent[rows][0]));
      for (size_t k = 1; k < width; ++k)
        EXPECT_NEAR(std::stod(row[k]), sent[rows][k],
                    1e-9 * std::max(1.0, std::abs(sent[rows][k])));
      ++rows;
    }
    EXPECT_EQ(rows, frames);
  }
}

}  // namespace
}  // namespace mocap::live
