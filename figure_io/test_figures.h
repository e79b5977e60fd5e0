#pragma once
// The figure file tests' shared parts: a subject that is not the reference, its poses with a
// gap of unsolved frames, the documented axes, and a fixture with a folder of its own.

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

#include "ik/figure.h"

namespace mocap::figure_io {

constexpr double kRate = 120;
constexpr int kFrames = 300;
// Frames left unsolved (empty Pose): the files must repeat the pose before them.
constexpr int kGapFrom = 100, kGapTo = 104;
// Sampled frames: first, around and inside the gap, after the root's heading passes 180 deg
// (frame 222), last.
inline constexpr int kChecked[] = {0, 1, 57, 99, 101, 104, 181, 230, 250, kFrames - 1};

std::string Root();

// The documented axes, written out here rather than taken from the library: file (x, y, z) =
// world (y, z, x).
Eigen::Vector3d YUp(const Eigen::Vector3d& v);
Eigen::Matrix3d YUp(const Eigen::Matrix3d& r);

double AngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

// A subject that is not the reference: every segment and marker offset scaled by 1.07, the
// left upper arm 2 cm longer.
ik::Figure Subject();
// kFrames poses of the sample motion at kRate, those of the gap empty.
std::vector<ik::Pose> Poses(const ik::Figure& figure);
// The pose a frame must show: its own, or inside the gap the last one before it.
const ik::Pose& Shown(const std::vector<ik::Pose>& poses, int f);

class FigureFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("figure_io_test_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string File(const std::string& name) const { return (dir_ / name).string(); }

  const ik::Figure figure_ = Subject();
  const std::vector<ik::Pose> poses_ = Poses(figure_);
  std::filesystem::path dir_;
};

}  // namespace mocap::figure_io
