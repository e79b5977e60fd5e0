#include "plan/room.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/error.h"

namespace mocap::plan {
namespace {

std::string RoomsDir() {
  const char* root = std::getenv("MOCAP_ROOT");
  return std::string(root ? root : ".") + "/scenarios/rooms/";
}

// Writes a room file into the test's temporary folder.
std::string WriteRoom(const std::string& name, const std::string& text) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("plan_room_test_" + name + ".yaml")).string();
  std::ofstream(path) << text;
  return path;
}

const char* kGoodRoom = R"(room: {size_m: [6, 5, 3]}
mounts:
  - {type: walls, height_m: [1.0, 2.9]}
volume: {shape: box, centre_m: [0, 0, 1.0], size_m: [3, 3, 2]}
)";

// The good room with more keys.
std::string GoodRoomWith(const char* more) {
  std::string text = kGoodRoom;
  text.append(more);
  return text;
}

// The error a room file gives, or "" when it loads.
std::string LoadError(const std::string& name, const std::string& text) {
  try {
    LoadRoom(WriteRoom(name, text));
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Room, TheLibraryRoomsLoadWithTheirLenses) {
  const Room room = LoadRoom(RoomsDir() + "studio_6x5.yaml");
  EXPECT_EQ(room.name, "studio_6x5");
  ASSERT_EQ(room.floor.size(), 4u);
  EXPECT_DOUBLE_EQ(room.height_m, 3);
  ASSERT_EQ(room.lenses.size(), 3u);
  EXPECT_NEAR(room.lenses[0].focal_px, 3500 / 4.8, 1e-9);  // focal_mm / pixel_um
  EXPECT_EQ(room.lenses[0].width, 1280);
  const Room pillar = LoadRoom(RoomsDir() + "pillar_6x5.yaml");
  ASSERT_EQ(pillar.obstacles.size(), 1u);
  EXPECT_EQ(pillar.obstacles[0].shape, "cylinder");
}

TEST(Room, WithoutLensesTheRoomTakesThePapersCamera) {
  const Room room = LoadRoom(WriteRoom("no_lens", kGoodRoom));
  ASSERT_EQ(room.lenses.size(), 1u);
  EXPECT_EQ(room.lenses[0].width, 512);
  EXPECT_DOUBLE_EQ(room.lenses[0].focal_px, 750);
}

TEST(Room, AFieldOfViewGivesTheFocalLengthAcrossTheWidth) {
  const Room room = LoadRoom(WriteRoom(
      "fov", GoodRoomWith("lenses: [{name: w, width: 1000, height: 800, fov_deg: 90}]\n")));
  EXPECT_NEAR(room.lenses[0].focal_px, 500, 1e-9);
}

TEST(Room, AClockwiseFloorIsTurnedRound) {
  const Room room = LoadRoom(
      WriteRoom("cw", R"(room: {floor_m: [[-3, -2.5], [-3, 2.5], [3, 2.5], [3, -2.5]], height_m: 3}
mounts: [{type: walls, height_m: [1.0, 2.9]}]
volume: {shape: cylinder, centre_m: [0, 0, 1.0], radius_m: 1.5, height_m: 2}
)"));
  double area = 0;
  for (size_t i = 0; i < room.floor.size(); ++i) {
    const Eigen::Vector2d& p = room.floor[i];
    const Eigen::Vector2d& q = room.floor[(i + 1) % room.floor.size()];
    area += p.x() * q.y() - q.x() * p.y();
  }
  EXPECT_GT(area, 0);
  // Wall mounts stand inside the room.
  for (double u : {0.1, 0.4, 0.7, 0.95}) {
    const Eigen::Vector3d p = MountPoint(room, room.mounts[0], Eigen::Vector3d(u, 0.5, 0));
    EXPECT_TRUE(InsideFloor(room, p.head<2>())) << p.transpose();
  }
}

TEST(Room, ARoomWithNoMountingSurfaceIsRefusedByName) {
  const std::string e = LoadError("no_mounts", R"(room: {size_m: [6, 5, 3]}
volume: {shape: box, centre_m: [0, 0, 1.0], size_m: [3, 3, 2]}
)");
  EXPECT_NE(e.find("no mounting surface"), std::string::npos) << e;
}

TEST(Room, AVolumeOutsideTheRoomIsRefusedWithThePointOutside) {
  const std::string e = LoadError("volume_out", R"(room: {size_m: [6, 5, 3]}
mounts: [{type: walls, height_m: [1.0, 2.9]}]
volume: {shape: box, centre_m: [2.5, 0, 1.0], size_m: [3, 3, 2]}
)");
  EXPECT_NE(e.find("lies outside the room's floor"), std::string::npos) << e;
  const std::string above = LoadError("volume_above", R"(room: {size_m: [6, 5, 3]}
mounts: [{type: walls, height_m: [1.0, 2.9]}]
volume: {shape: box, centre_m: [0, 0, 2.5], size_m: [3, 3, 2]}
)");
  EXPECT_NE(above.find("above the ceiling"), std::string::npos) << above;
}

TEST(Room, ALensThatCannotSeeTheVolumeFromAnyMountIsNamed) {
  // 64 x 48 px at 60 deg: a 25 mm marker spans under a pixel from every wall.
  const std::string small = LoadError(
      "tiny_lens", GoodRoomWith("lenses: [{name: webcam, width: 64, height: 48, fov_deg: 60}]\n"));
  EXPECT_NE(small.find("lens 'webcam'"), std::string::npos) << small;
  EXPECT_NE(small.find("cannot see the volume from any mount"), std::string::npos) << small;
  EXPECT_NE(small.find("px of the 3 px needed"), std::string::npos) << small;
}

TEST(Room, BadKeysAndValuesAreNamed) {
  EXPECT_NE(LoadError("typo", GoodRoomWith("fsp: 200\n")).find("fsp"), std::string::npos);
  EXPECT_NE(LoadError("mount_type", R"(room: {size_m: [6, 5, 3]}
mounts: [{type: balloon}]
volume: {shape: box, centre_m: [0, 0, 1.0], size_m: [3, 3, 2]}
)")
                .find("expected walls, ceiling, truss or tripods"),
            std::string::npos);
  EXPECT_NE(LoadError("high", R"(room: {size_m: [6, 5, 3]}
mounts: [{type: walls, height_m: [1.0, 3.5]}]
volume: {shape: box, centre_m: [0, 0, 1.0], size_m: [3, 3, 2]}
)")
                .find("between the floor and the ceiling"),
            std::string::npos);
  EXPECT_NE(
      LoadError("two_focals",
                GoodRoomWith(
                    "lenses: [{name: a, width: 640, height: 480, focal_px: 600, fov_deg: 50}]\n"))
          .find("give one of focal_px"),
      std::string::npos);
}

// A segment is blocked exactly when a point along it lies in the obstacle (random draws).
TEST(Room, SegmentsAreBlockedWhereTheyPassThroughAnObstacle) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-2, 2);
  std::vector<sim::Prop> props(2);
  props[0].shape = "cylinder";
  props[0].position = Eigen::Vector3d(0.3, -0.2, 1.0);
  props[0].size = Eigen::Vector3d(0.4, 0.8, 0);
  props[1].shape = "box";
  props[1].position = Eigen::Vector3d(-0.8, 0.9, 0.5);
  props[1].size = Eigen::Vector3d(0.3, 0.5, 0.4);
  auto inside = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d c = (p - props[0].position).cwiseAbs(),
                          b = (p - props[1].position).cwiseAbs();
    return (c.head<2>().norm() < props[0].size.x() && c.z() < props[0].size.y()) ||
           (b.array() < props[1].size.array()).all();
  };
  int blocked = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Vector3d a(u(rng), u(rng), 1 + u(rng) / 2), b(u(rng), u(rng), 1 + u(rng) / 2);
    bool sampled = false;
    for (int k = 0; k <= 4000 && !sampled; ++k) sampled = inside(a + (b - a) * (k / 4000.0));
    // Grazing segments may differ between the sampling and the exact test: only clear cases.
    const bool exact = Blocked(props, a, b);
    if (sampled != exact) {
      bool near_edge = false;
      for (double eps : {-0.01, 0.01}) {
        std::vector<sim::Prop> grown = props;
        for (sim::Prop& p : grown) p.size.array() += eps;
        near_edge |= Blocked(grown, a, b) != exact;
      }
      EXPECT_TRUE(near_edge) << "a " << a.transpose() << " b " << b.transpose();
    }
    blocked += exact;
  }
  EXPECT_GT(blocked, 100);
  EXPECT_LT(blocked, 1900);
}

}  // namespace
}  // namespace mocap::plan
