// AravisSource against Aravis's own fake GigE Vision cameras over the real protocol
// (FakeGvCameras serving synthetic frames), each test inside a network namespace of its own so
// that the extra loopback addresses (one per camera) neither need nor touch the machine's
// network: every set whole and in order, software trigger, a camera that vanishes and comes
// back, a camera that is not there.

#include "capture/aravis_source.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "capture/fake_gv_cameras.h"
#include "capture/labelled_frames_test_support.h"
#include "capture/live_rig.h"
#include "capture/private_network_test_support.h"
#include "core/error.h"

namespace mocap::capture {
namespace {

// A source of synthetic frames: every camera's image carries its camera and frame id in its
// pixels, so any mix-up on the way shows.
class PatternSource : public FrameSource {
 public:
  PatternSource(int cameras, int sets) : cameras_(cameras), sets_(sets) {}
  std::optional<FrameSet> Next() override {
    if (next_ >= sets_) return std::nullopt;
    FrameSet set;
    set.frame_id = next_;
    set.timestamp_s = next_ / 262.0;
    for (int c = 0; c < cameras_; ++c) set.frames.push_back(Make(c, next_));
    ++next_;
    return set;
  }
  int num_cameras() const override { return cameras_; }
  static Frame Make(int camera, int64_t id) { return LabelledFrame(camera, id, 262.0, 64, 48); }

 private:
  int cameras_, sets_;
  int64_t next_ = 0;
};

// Each test process gets its own network namespace with lo up and 127.0.0.2.. on it.
class FakeCameraNetwork : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string why;
    if (!EnterPrivateNetwork(7, &why)) GTEST_SKIP() << why;
  }
  static LiveRig Rig(int cameras) {
    LiveRig rig;
    rig.fps = 262;
    rig.acquisition_fps = 100;
    rig.lost_after_s = 1.0;
    rig.reconnect_every_s = 0.2;
    for (int k = 0; k < cameras; ++k)
      rig.cameras.push_back(
          {"cam" + std::to_string(k), "127.0.0." + std::to_string(k + 2), "", 64, 48});
    return rig;
  }
  static FakeGvCamerasOptions Serving(int cameras) {
    FakeGvCamerasOptions o;
    for (int k = 0; k < cameras; ++k) o.addresses.push_back("127.0.0." + std::to_string(k + 2));
    o.fps = 262;
    return o;
  }
};

TEST_F(FakeCameraNetwork, EveryFrameSetArrivesWholeAndInOrder) {
  const int kCameras = 3, kSets = 60;
  PatternSource pattern(kCameras, kSets);
  FakeGvCameras server(&pattern, Serving(kCameras));
  std::thread serving([&] { server.Serve(nullptr); });
  AravisSource source(Rig(kCameras), kSets);
  int64_t expected = 0;
  while (std::optional<FrameSet> set = source.Next()) {
    EXPECT_EQ(set->frame_id, expected);
    EXPECT_NEAR(set->timestamp_s, expected / 262.0, 1e-12);
    ASSERT_EQ(set->frames.size(), static_cast<size_t>(kCameras)) << "set " << set->frame_id;
    for (const Frame& f : set->frames) {
      EXPECT_TRUE(f.image == PatternSource::Make(f.camera, expected).image)
          << "camera " << f.camera << " set " << expected << " holds " << LabelOf(f.image);
    }
    ++expected;
  }
  serving.join();
  EXPECT_EQ(expected, kSets);
  const AravisStats stats = source.stats();
  EXPECT_EQ(stats.incomplete_sets, 0);
  for (const CameraLinkStats& c : stats.cameras) {
    EXPECT_EQ(c.losses, 0) << c.name << ": " << c.last_problem;
    EXPECT_EQ(c.bad_buffers, 0) << c.name << ": " << c.last_problem;
  }
}

TEST_F(FakeCameraNetwork, SoftwareTriggeredCamerasDeliverEverySet) {
  const int kCameras = 2, kSets = 40;
  PatternSource pattern(kCameras, kSets);
  FakeGvCameras server(&pattern, Serving(kCameras));
  std::thread serving([&] { server.Serve(nullptr); });
  LiveRig rig = Rig(kCameras);
  rig.trigger = TriggerMode::kSoftware;
  AravisSource source(rig, kSets);
  int64_t expected = 0;
  while (std::optional<FrameSet> set = source.Next()) {
    EXPECT_EQ(set->frame_id, expected);
    EXPECT_EQ(set->frames.size(), static_cast<size_t>(kCameras));
    ++expected;
  }
  serving.join();
  EXPECT_EQ(expected, kSets);
}

TEST_F(FakeCameraNetwork, ACameraThatVanishesIsFlaggedAndTakenBackWithoutLosingTheOthersSets) {
  const int kCameras = 3, kSets = 400;
  PatternSource pattern(kCameras, kSets);
  FakeGvCamerasOptions serving_options = Serving(kCameras);
  // Camera 1 vanishes from frame 100 for 150 frames (1.5 s at the 100 fps it is served at).
  serving_options.outages.push_back({1, 100 / 262.0, 150 / 262.0});
  FakeGvCameras server(&pattern, serving_options);
  std::thread serving([&] { server.Serve(nullptr); });
  AravisSource source(Rig(kCameras), kSets);
  int64_t expected = 0, without_camera1 = 0, first_back = -1;
  while (std::optional<FrameSet> set = source.Next()) {
    EXPECT_EQ(set->frame_id, expected) << "a frame set was lost";
    bool has1 = false;
    for (const Frame& f : set->frames) {
      EXPECT_TRUE(f.image == PatternSource::Make(f.camera, set->frame_id).image)
          << "camera " << f.camera << " set " << set->frame_id << " holds " << LabelOf(f.image)
          << ", pixel 3 " << int(f.image.pixels[3]) << " expected "
          << int(PatternSource::Make(f.camera, set->frame_id).image.pixels[3]);
      has1 |= f.camera == 1;
    }
    EXPECT_GE(set->frames.size(), static_cast<size_t>(kCameras - 1)) << "set " << set->frame_id;
    if (!has1) {
      ++without_camera1;
      EXPECT_GE(set->frame_id, 100);
    } else if (set->frame_id >= 250 && first_back < 0) {
      first_back = set->frame_id;
    }
    expected = set->frame_id + 1;
  }
  serving.join();
  EXPECT_EQ(expected, kSets);
  const AravisStats stats = source.stats();
  EXPECT_EQ(stats.sets, kSets);
  EXPECT_GE(without_camera1, 150);
  EXPECT_GE(first_back, 250) << "camera 1 never came back: " << stats.cameras[1].last_problem;
  EXPECT_EQ(stats.cameras[1].losses, 1) << stats.cameras[1].last_problem;
  EXPECT_EQ(stats.cameras[1].reconnects, 1);
  EXPECT_EQ(stats.cameras[0].losses + stats.cameras[2].losses, 0);
}

TEST_F(FakeCameraNetwork, ACameraThatIsNotThereIsReportedByItsAddress) {
  LiveRig rig = Rig(1);
  rig.cameras[0].address = "127.0.0.9";  // nothing serves there
  rig.end_after_s = 0.5;
  AravisSource source(rig);
  std::string missing;
  EXPECT_FALSE(source.WaitForCameras(1.0, &missing));
  EXPECT_NE(missing.find("127.0.0.9"), std::string::npos) << missing;
  EXPECT_FALSE(source.Next().has_value());
}

}  // namespace
}  // namespace mocap::capture
