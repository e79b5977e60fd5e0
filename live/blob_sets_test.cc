// The live server's frame-set sources (live/blob_sets.h): images detected here, a blob recording
// replayed, and the MPI source refusing packets that are not a camera rank's own (its grouping
// of several ranks' packets runs in tests/live_cli_test.cc under mpirun).

#include "live/blob_sets.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <random>

#include "core/error.h"
#include "core/random_draws.h"
#include "live/camera_node.h"
#include "live/mpi_child_test_support.h"

namespace mocap::live {
namespace {

// Frame sets of drawn bright disks, in memory.
class DrawnFrames : public capture::FrameSource {
 public:
  DrawnFrames(int cameras, int sets, uint64_t seed) : cameras_(cameras), sets_(sets), rng_(seed) {}
  std::optional<capture::FrameSet> Next() override {
    if (next_ >= sets_) return std::nullopt;
    capture::FrameSet set;
    set.frame_id = 100 + next_;
    set.timestamp_s = set.frame_id / 262.0;
    std::uniform_real_distribution<double> place(12, 116);
    for (int c = 0; c < cameras_; ++c) {
      capture::Frame f{c, set.frame_id, set.timestamp_s, Image(128, 128), 0};
      const int disks = static_cast<int>(rng_() % 4);
      for (int d = 0; d < disks; ++d) {
        const Eigen::Vector2d centre = Draw2(place, rng_);
        for (int v = 0; v < 128; ++v) {
          for (int u = 0; u < 128; ++u) {
            if ((Eigen::Vector2d(u, v) - centre).norm() < 3.5) f.image.at(u, v) = 200;
          }
        }
      }
      f.arrival_s = c == 1 ? SteadyNowS() - 0.5 : 0;  // camera 1's frame came half a second ago
      set.frames.push_back(std::move(f));
    }
    ++next_;
    return set;
  }
  int num_cameras() const override { return cameras_; }

 private:
  int cameras_, sets_, next_ = 0;
  std::mt19937_64 rng_;
};

bool SameBlobs(const recon::ObservationFrame& a, const recon::ObservationFrame& b) {
  if (a.frame_id != b.frame_id || a.cameras.size() != b.cameras.size()) return false;
  for (size_t c = 0; c < a.cameras.size(); ++c) {
    if (a.cameras[c].size() != b.cameras[c].size()) return false;
    for (size_t i = 0; i < a.cameras[c].size(); ++i) {
      if (a.cameras[c][i].pixel != b.cameras[c][i].pixel) return false;
    }
  }
  return true;
}

TEST(DetectingSource, DetectsEverySetAsTheDetectorDoesAndTimesItsArrival) {
  for (uint64_t seed : {3u, 4u}) {
    const int cameras = 2 + static_cast<int>(seed % 3);
    DrawnFrames frames(cameras, 12, seed), again(cameras, 12, seed);
    DetectingSource source(&frames, nullptr, cameras);
    capture::FrameSetDetector detector(cameras);
    int sets = 0;
    size_t points = 0;
    while (std::optional<BlobSet> b = source.Next()) {
      for (const auto& camera : b->blobs.cameras) points += camera.size();
      const std::optional<capture::FrameSet> set = again.Next();
      ASSERT_TRUE(set.has_value());
      EXPECT_TRUE(SameBlobs(b->blobs, detector.Detect(*set))) << "set " << sets;
      EXPECT_EQ(b->timestamp_s, set->timestamp_s);
      // The set came when its earliest frame did (camera 1's), and was whole after.
      EXPECT_NEAR(b->complete_s - b->first_arrival_s, 0.5, 0.25);
      EXPECT_GE(b->detect_ms, 0);
      ++sets;
    }
    EXPECT_EQ(sets, 12);
    EXPECT_GT(points, 12u);          // the disks were found
    EXPECT_EQ(source.Health(), "");  // no cameras behind it
    EXPECT_TRUE(source.Connected().empty());
    const nlohmann::json m = source.Metrics();
    ASSERT_TRUE(m.contains("detection"));
    EXPECT_EQ(m["detection"]["cameras"].size(), static_cast<size_t>(cameras));
    EXPECT_FALSE(m.contains("sets"));  // the capture's figures are Aravis's
  }
}

// A blob recording replays set by set; one that breaks off keeps the sets before the break.
TEST(BlobReplaySource, ReplaysEverySetAndKeepsThoseBeforeABreak) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> pixel(0, 500);
  const std::string path = testing::TempDir() + "/blob_sets_test_" + std::to_string(getpid());
  std::vector<recon::ObservationFrame> written;
  {
    io::BlobFileWriter writer(path, 3);
    for (int k = 0; k < 20; ++k) {
      recon::ObservationFrame f;
      f.frame_id = 7 + k;
      f.cameras.resize(3);
      for (auto& points : f.cameras) {
        for (int i = static_cast<int>(rng() % 4); i > 0; --i) points.push_back({Draw2(pixel, rng)});
      }
      writer.Write(f, f.frame_id / 262.0);
      written.push_back(f);
    }
  }
  BlobReplaySource replay(path);
  EXPECT_EQ(replay.num_cameras(), 3);
  for (const recon::ObservationFrame& f : written) {
    std::optional<BlobSet> b = replay.Next();
    ASSERT_TRUE(b.has_value());
    EXPECT_TRUE(SameBlobs(b->blobs, f));
    EXPECT_DOUBLE_EQ(b->timestamp_s, f.frame_id / 262.0);
    EXPECT_EQ(b->detect_ms, 0);  // detected elsewhere
  }
  EXPECT_FALSE(replay.Next().has_value());
  const auto size = std::filesystem::file_size(path);
  std::filesystem::resize_file(path, size - 5);  // the last set broken off
  BlobReplaySource broken(path);
  int kept = 0;
  while (broken.Next()) ++kept;
  EXPECT_EQ(kept, 19);
}

// A packet from a rank that owns no camera (rank 0 itself) is an InputError naming the rank.
TEST(MpiBlobSource, APacketFromARankWithoutACameraIsAnInputErrorNamingIt) {
  const std::string outcome = RunInMpiChild([] {
    io::BlobPacket p;
    p.camera = 0;
    p.frame_id = 1;
    const std::vector<uint8_t> bytes = io::EncodeBlobPacket(p);
    MPI_Request request;
    MPI_Isend(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, 0, kTagBlobs, MPI_COMM_WORLD,
              &request);
    std::string what = "accepted";
    try {
      MpiBlobSource source(1, 0, nullptr);
      source.Next();
    } catch (const InputError& e) {
      what = e.what();
    }
    MPI_Wait(&request, MPI_STATUS_IGNORE);
    return what;
  });
  EXPECT_EQ(outcome, "rank 0: sent blobs but owns no camera");
}

}  // namespace
}  // namespace mocap::live
