// FakeGvCameras (capture/fake_gv_cameras.h) over the real GigE Vision protocol, received by
// AravisSource or read through Aravis's own camera API, each test inside a network namespace of
// its own (private_network_test_support.h): what it serves and counts, a bounded queue, a stop
// flag, outages, serial numbers, and addresses it cannot serve at.

#include "capture/fake_gv_cameras.h"

#include <arv.h>
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <random>
#include <thread>

#include "capture/aravis_source.h"
#include "capture/labelled_frames_test_support.h"
#include "capture/live_rig.h"
#include "capture/private_network_test_support.h"
#include "core/error.h"

namespace mocap::capture {
namespace {

// Frame sets numbered from `first_id`, each camera's image telling which camera and frame it
// is in its pixels; it counts how often it was asked and can be made slower than the cameras.
class NumberedSource : public FrameSource {
 public:
  NumberedSource(int cameras, int64_t sets, int64_t first_id, double fps)
      : cameras_(cameras), sets_(sets), first_id_(first_id), fps_(fps) {}
  std::optional<FrameSet> Next() override {
    ++asked_;
    if (delay_.count() > 0) std::this_thread::sleep_for(delay_);
    if (next_ >= sets_) return std::nullopt;
    const int64_t id = first_id_ + next_++;
    FrameSet set;
    set.frame_id = id;
    set.timestamp_s = id / fps_;
    for (int c = 0; c < cameras_; ++c) set.frames.push_back(Make(c, id, fps_));
    return set;
  }
  int num_cameras() const override { return cameras_; }
  void set_delay(std::chrono::milliseconds delay) { delay_ = delay; }
  int64_t asked() const { return asked_; }

  static Frame Make(int camera, int64_t id, double fps) {
    return LabelledFrame(camera, id, fps, 48, 32);
  }

 private:
  int cameras_;
  int64_t sets_, first_id_;
  double fps_;
  std::chrono::milliseconds delay_{0};
  std::atomic<int64_t> asked_{0};
  int64_t next_ = 0;
};

std::string Address(int camera) { return "127.0.0." + std::to_string(camera + 2); }

class FakeGvServing : public ::testing::Test {
 protected:
  static constexpr int kAddresses = 4;
  void SetUp() override {
    std::string why;
    if (!EnterPrivateNetwork(kAddresses, &why)) GTEST_SKIP() << why;
  }
  static FakeGvCamerasOptions Serving(int cameras, double fps) {
    FakeGvCamerasOptions o;
    for (int k = 0; k < cameras; ++k) o.addresses.push_back(Address(k));
    o.fps = fps;
    o.linger_s = 0.1;  // the receiver below has every set by then
    return o;
  }
  // The receiver: the rig's clock is the cameras', served at 100 fps whatever it is.
  static LiveRig Receiving(int cameras, double fps) {
    LiveRig rig;
    rig.fps = fps;
    rig.acquisition_fps = 100;
    rig.lost_after_s = 0.3;
    rig.reconnect_every_s = 0.1;
    for (int k = 0; k < cameras; ++k)
      rig.cameras.push_back({"cam" + std::to_string(k), Address(k), "", 48, 32});
    return rig;
  }
  static std::vector<FrameSet> ReceiveAll(const LiveRig& rig, int64_t sets) {
    AravisSource receiver(rig, sets);
    std::vector<FrameSet> got;
    while (std::optional<FrameSet> set = receiver.Next()) got.push_back(std::move(*set));
    return got;
  }
};

TEST_F(FakeGvServing, EveryFrameIsServedOnceInOrderStampedWithItsIdOnTheRigsClock) {
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 2; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    const int cameras = std::uniform_int_distribution<int>(1, 3)(rng);
    const int64_t sets = std::uniform_int_distribution<int64_t>(20, 50)(rng);
    const int64_t first_id = std::uniform_int_distribution<int64_t>(1, 5000)(rng);
    const double fps = std::uniform_real_distribution<double>(100, 500)(rng);
    NumberedSource source(cameras, sets, first_id, fps);
    FakeGvCameras server(&source, Serving(cameras, fps));
    std::thread serving([&] { server.Serve(nullptr); });
    const std::vector<FrameSet> got = ReceiveAll(Receiving(cameras, fps), sets);
    serving.join();
    ASSERT_EQ(static_cast<int64_t>(got.size()), sets);
    for (int64_t k = 0; k < sets; ++k) {
      const int64_t id = first_id + k;
      EXPECT_EQ(got[k].frame_id, id);
      EXPECT_NEAR(got[k].timestamp_s, id / fps, 0.1 / fps);
      ASSERT_EQ(static_cast<int>(got[k].frames.size()), cameras) << "set " << id;
      for (const Frame& f : got[k].frames) {
        EXPECT_TRUE(f.image == NumberedSource::Make(f.camera, id, fps).image)
            << "camera " << f.camera << " set " << id << " holds " << LabelOf(f.image);
      }
    }
    const FakeGvCamerasStats stats = server.stats();
    EXPECT_EQ(stats.sets, sets);
    EXPECT_EQ(stats.served, std::vector<int64_t>(cameras, sets));
    EXPECT_EQ(stats.skipped, std::vector<int64_t>(cameras, 0));
  }
}

TEST_F(FakeGvServing, MaxSetsServesThatManyOfTheSourcesSets) {
  std::mt19937_64 rng(5);
  const int64_t max_sets = std::uniform_int_distribution<int64_t>(5, 30)(rng);
  NumberedSource source(2, 10000, 0, 262);
  FakeGvCamerasOptions options = Serving(2, 262);
  options.max_sets = max_sets;
  FakeGvCameras server(&source, options);
  std::thread serving([&] { server.Serve(nullptr); });
  const std::vector<FrameSet> got = ReceiveAll(Receiving(2, 262), max_sets);
  serving.join();  // it ends by itself: no stop flag
  ASSERT_EQ(static_cast<int64_t>(got.size()), max_sets);
  EXPECT_EQ(got.back().frame_id, max_sets - 1);
  EXPECT_EQ(source.asked(), max_sets);
  const FakeGvCamerasStats stats = server.stats();
  EXPECT_EQ(stats.sets, max_sets);
  EXPECT_EQ(stats.served, std::vector<int64_t>(2, max_sets));
}

// A source slower than the cameras' rate: the cameras fill their periods with the frame they
// served last, and the receiver still gets each frame once.
TEST_F(FakeGvServing, ASlowSourceIsServedAgainAndEachFrameArrivesOnce) {
  const int kSets = 15;
  NumberedSource source(2, kSets, 0, 262);
  source.set_delay(std::chrono::milliseconds(40));  // 25 sets/s, served at 100 fps
  FakeGvCameras server(&source, Serving(2, 262));
  std::thread serving([&] { server.Serve(nullptr); });
  const std::vector<FrameSet> got = ReceiveAll(Receiving(2, 262), kSets);
  serving.join();
  ASSERT_EQ(got.size(), static_cast<size_t>(kSets));
  for (int k = 0; k < kSets; ++k) {
    EXPECT_EQ(got[k].frame_id, k);
    EXPECT_EQ(got[k].frames.size(), 2u) << "set " << k;
  }
  const FakeGvCamerasStats stats = server.stats();
  EXPECT_EQ(stats.served, std::vector<int64_t>(2, kSets));
  for (int c = 0; c < 2; ++c) EXPECT_GT(stats.repeats[c], 0) << "camera " << c;
}

TEST_F(FakeGvServing, AnOutageSkipsItsFramesAndTheCameraComesBackAtItsAddress) {
  std::mt19937_64 rng(11);
  const int kCameras = 2, kSets = 150;
  const int64_t start = std::uniform_int_distribution<int64_t>(20, 40)(rng);
  const int64_t length = std::uniform_int_distribution<int64_t>(40, 70)(rng);
  NumberedSource source(kCameras, kSets, 0, 262);
  FakeGvCamerasOptions options = Serving(kCameras, 262);
  // Half a frame either side: the outage covers exactly the frames [start, start + length).
  options.outages.push_back({1, (start - 0.5) / 262, length / 262.0});
  FakeGvCameras server(&source, options);
  std::thread serving([&] { server.Serve(nullptr); });
  const std::vector<FrameSet> got = ReceiveAll(Receiving(kCameras, 262), kSets);
  serving.join();
  int64_t camera1_after = 0;
  for (const FrameSet& set : got) {
    for (const Frame& f : set.frames) {
      if (f.camera != 1) continue;
      EXPECT_FALSE(set.frame_id >= start && set.frame_id < start + length)
          << "camera 1 served frame " << set.frame_id << " in its outage";
      camera1_after += set.frame_id >= start + length;
    }
  }
  EXPECT_GT(camera1_after, 0) << "camera 1 never came back";
  const FakeGvCamerasStats stats = server.stats();
  EXPECT_EQ(stats.skipped, (std::vector<int64_t>{0, length}));
  EXPECT_EQ(stats.served, (std::vector<int64_t>{kSets, kSets - length}));
}

// With no receiver nothing is served, the source is run no further ahead than the queue, and
// the stop flag ends Serve (which would otherwise wait for a receiver forever).
TEST_F(FakeGvServing, WithNoReceiverTheSourceRunsAQueueAheadUntilStopped) {
  std::mt19937_64 rng(13);
  const int queue = std::uniform_int_distribution<int>(1, 6)(rng);
  NumberedSource source(2, 1000, 0, 262);
  FakeGvCamerasOptions options = Serving(2, 262);
  options.queue_frames = queue;
  FakeGvCameras server(&source, options);
  std::atomic<bool> stop{false};
  std::thread stopper([&] {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (source.asked() < queue + 1 && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    std::this_thread::sleep_for(
        std::chrono::milliseconds(150));  // time to run further, if it would
    stop = true;
  });
  server.Serve(&stop);
  stopper.join();
  const FakeGvCamerasStats stats = server.stats();
  EXPECT_EQ(stats.sets, queue + 1) << "queue_frames " << queue;  // the queue and the one it holds
  EXPECT_EQ(source.asked(), stats.sets);
  EXPECT_EQ(stats.served, std::vector<int64_t>(2, 0));
}

std::string SerialAt(const std::string& address) {
  GError* error = nullptr;
  ArvCamera* camera = arv_camera_new(address.c_str(), &error);
  if (camera == nullptr) {
    const std::string why = error ? error->message : "no reason given";
    if (error) g_error_free(error);
    return "(cannot open " + address + ": " + why + ")";
  }
  const char* serial = arv_camera_get_device_serial_number(camera, &error);
  std::string out = serial ? serial : "(no serial)";
  if (error) g_error_free(error);
  g_object_unref(camera);
  return out;
}

TEST_F(FakeGvServing, CamerasAnswerWithTheirSerialOrMocapAndTheirIndex) {
  std::mt19937_64 rng(17);
  const int kCameras = 3;
  NumberedSource unnamed_source(kCameras, 1, 0, 262);
  {
    FakeGvCameras unnamed(&unnamed_source, Serving(kCameras, 262));
    for (int k = 0; k < kCameras; ++k) EXPECT_EQ(SerialAt(Address(k)), "MOCAP" + std::to_string(k));
  }
  NumberedSource named_source(kCameras, 1, 0, 262);
  FakeGvCamerasOptions options = Serving(kCameras, 262);
  for (int k = 0; k < kCameras; ++k)
    options.serials.push_back("GV" +
                              std::to_string(std::uniform_int_distribution<int>(0, 99999)(rng)));
  FakeGvCameras named(&named_source, options);
  for (int k = 0; k < kCameras; ++k) EXPECT_EQ(SerialAt(Address(k)), options.serials[k]);
}

TEST(FakeGvCameras, AddressesNotOneForEachCameraAreAnInputErrorNamingBothCounts) {
  std::mt19937_64 rng(19);
  for (int trial = 0; trial < 20; ++trial) {
    const int cameras = std::uniform_int_distribution<int>(1, 6)(rng);
    int addresses = std::uniform_int_distribution<int>(0, 5)(rng);
    if (addresses >= cameras) ++addresses;  // any count but the cameras'
    NumberedSource source(cameras, 5, 0, 262);
    FakeGvCamerasOptions options;
    for (int k = 0; k < addresses; ++k) options.addresses.push_back(Address(k));
    try {
      FakeGvCameras server(&source, options);
      ADD_FAILURE() << addresses << " addresses for " << cameras << " cameras were taken";
    } catch (const InputError& e) {
      const std::string expected =
          std::to_string(addresses) + " addresses for " + std::to_string(cameras) + " cameras";
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
    EXPECT_EQ(source.asked(), 0) << "the source was run before the options were checked";
  }
}

// The message of a camera that cannot listen at its address.
std::string OpenError(const std::vector<std::string>& addresses) {
  NumberedSource source(static_cast<int>(addresses.size()), 5, 0, 262);
  FakeGvCamerasOptions options;
  options.addresses = addresses;
  try {
    FakeGvCameras server(&source, options);
  } catch (const RuntimeFailure& e) {
    return e.what();
  }
  return "";
}

TEST_F(FakeGvServing, AnAddressItCannotListenAtIsARuntimeFailureNamingCameraAndAddress) {
  std::mt19937_64 rng(23);
  for (int trial = 0; trial < 5; ++trial) {
    const int cameras = std::uniform_int_distribution<int>(1, kAddresses)(rng);
    const int bad = std::uniform_int_distribution<int>(0, cameras - 1)(rng);
    std::vector<std::string> addresses;
    for (int k = 0; k < cameras; ++k) addresses.push_back(Address(k));
    // 192.0.2.0/24 is for documentation (RFC 5737): never an address of this namespace.
    addresses[bad] = "192.0.2." + std::to_string(std::uniform_int_distribution<int>(1, 254)(rng));
    const std::string message = OpenError(addresses);
    EXPECT_NE(message.find("fake camera " + std::to_string(bad) + ": cannot listen at " +
                           addresses[bad] + " "),
              std::string::npos)
        << message;
  }
}

// Two cameras given one address are refused before any listens or the source is run.
TEST(FakeGvCameras, TwoCamerasAtOneAddressAreAnInputErrorNamingBoth) {
  std::mt19937_64 rng(29);
  for (int trial = 0; trial < 10; ++trial) {
    const int cameras = std::uniform_int_distribution<int>(2, 6)(rng);
    const int second = std::uniform_int_distribution<int>(1, cameras - 1)(rng);
    const int first = std::uniform_int_distribution<int>(0, second - 1)(rng);
    NumberedSource source(cameras, 5, 0, 262);
    FakeGvCamerasOptions options;
    for (int k = 0; k < cameras; ++k) options.addresses.push_back(Address(k));
    options.addresses[second] = options.addresses[first];
    try {
      FakeGvCameras server(&source, options);
      ADD_FAILURE() << "cameras " << first << " and " << second << " at one address were taken";
    } catch (const InputError& e) {
      const std::string expected = "cameras " + std::to_string(first) + " and " +
                                   std::to_string(second) + " both at " + options.addresses[first];
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
    EXPECT_EQ(source.asked(), 0);
  }
}

// This process's threads (each fake camera listening runs one).
int ThreadCount() {
  return static_cast<int>(std::distance(std::filesystem::directory_iterator("/proc/self/task"),
                                        std::filesystem::directory_iterator()));
}

// A camera that cannot listen closes the ones opened before it: no camera thread is left.
TEST_F(FakeGvServing, AFailedOpenLeavesNoCameraListening) {
  std::vector<std::string> addresses = {Address(0), Address(1), "192.0.2.7"};
  ASSERT_FALSE(OpenError(addresses).empty());  // once first: any thread the library keeps
  const int before = ThreadCount();
  for (int trial = 0; trial < 3; ++trial) ASSERT_FALSE(OpenError(addresses).empty());
  EXPECT_EQ(ThreadCount(), before);
}

}  // namespace
}  // namespace mocap::capture
