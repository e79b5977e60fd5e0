#include "io/rigid_bodies_csv.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace mocap::io {
namespace {

TEST(RigidBodiesCsv, ARowPerFrameAndBodyThePoseOnlyWherePlaced) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "mocap_rigid_bodies_csv_test.csv").string();
  {
    RigidBodiesCsvWriter writer(path, {"box", "drone"});
    recon::BodyPose box;
    box.state = recon::BodyState::kTracked;
    box.pivot = Eigen::Vector3d(0.5, -0.25, 1.125);
    box.world_from_body.rotation = Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5);
    box.residual_mm = 0.125;
    box.markers_seen = 5;
    recon::BodyPose drone;
    drone.state = recon::BodyState::kAmbiguous;
    drone.pivot = Eigen::Vector3d(9, 9, 9);  // not written: not placed
    writer.Append(7, 0.25, {box, drone});
    box.state = recon::BodyState::kLost;
    writer.Append(8, 0.5, {box, drone});
    writer.Close();
  }
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(),
            "frame,time_s,body,state,x_m,y_m,z_m,qw,qx,qy,qz,residual_mm,markers_seen\n"
            "7,0.25,box,tracked,0.5,-0.25,1.125,0.5,0.5,-0.5,0.5,0.125,5\n"
            "7,0.25,drone,ambiguous,,,,,,,,,0\n"
            "8,0.5,box,lost,,,,,,,,,5\n"
            "8,0.5,drone,ambiguous,,,,,,,,,0\n");
  EXPECT_THROW(RigidBodiesCsvWriter("/nonexistent-folder/rigid_bodies.csv", {"box"}),
               RuntimeFailure);
}

}  // namespace
}  // namespace mocap::io
