// One camera rank (live/camera_node.h) in a real MPI world: a singleton world in a child process,
// whose rank 0 is both the camera node (its main thread) and the server (a thread receiving what
// the node sends to rank 0). A child process of its own for each run, because MPI starts once per
// process, and because the child leaves with _exit: Open MPI's allocations at exit are not the
// unit's leaks, and the sanitizer build would count them. The node's three inputs: a blob
// recording, a frame recording, and its camera of a rig file through Aravis (a fake camera in a
// network namespace); then bad input, and what the rig and recordings say of themselves.

#include "live/camera_node.h"

// The C API only, as live/camera_node.cc.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <gtest/gtest.h>
#include <mpi.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <thread>

#include "capture/fake_gv_cameras.h"
#include "capture/frame_file.h"
#include "capture/frame_set_detector.h"
#include "capture/live_rig.h"
#include "capture/private_network_test_support.h"
#include "core/error.h"
#include "core/random_draws.h"
#include "io/blob_file.h"

namespace mocap::live {
namespace {

// What rank 0 received, in order.
struct Message {
  int tag = 0;
  std::vector<uint8_t> bytes;
};

// How a node's run ended.
struct RankRun {
  std::vector<Message> messages;
  enum class Outcome { kReturned, kInputError, kOtherError, kSkipped, kDied } outcome;
  std::string what;  // the exception's message, why it was skipped, or how the child died
};

// Tells the server thread that the node is done (it may have thrown before its end message).
constexpr int kTagServerStop = 1000;
static_assert(kTagServerStop != kTagBlobs && kTagServerStop != kTagEnd &&
              kTagServerStop != kTagJoints);

void Append(std::string* out, int32_t tag, const void* data, uint32_t size) {
  out->append(reinterpret_cast<const char*>(&tag), 4);
  out->append(reinterpret_cast<const char*>(&size), 4);
  out->append(static_cast<const char*>(data), size);
}

// Writes what the child received and how its node ended to `fd`, and leaves.
[[noreturn]] void Finish(int fd, std::string out, RankRun::Outcome outcome,
                         const std::string& what) {
  Append(&out, -1 - static_cast<int32_t>(outcome), what.data(), static_cast<uint32_t>(what.size()));
  for (size_t done = 0; done < out.size();) {
    const ssize_t n = write(fd, out.data() + done, out.size() - done);
    if (n <= 0) break;
    done += static_cast<size_t>(n);
  }
  _exit(0);
}

// The child: MPI up, the server thread, the node, then everything received and the outcome
// written to `fd` (records of tag, size, bytes; the outcome's tag is negative).
[[noreturn]] void ChildRank(int fd, const std::function<bool(std::string*)>& before_mpi,
                            const std::function<void()>& node) {
  alarm(60);  // a node that hangs ends the child, and the parent says so
  std::string why;
  if (before_mpi && !before_mpi(&why)) Finish(fd, "", RankRun::Outcome::kSkipped, why);
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_MULTIPLE, &provided);
  if (provided < MPI_THREAD_MULTIPLE)
    Finish(fd, "", RankRun::Outcome::kOtherError, "this MPI cannot receive on a second thread");
  std::vector<Message> received;
  std::thread server([&received] {
    for (;;) {
      MPI_Status status;
      MPI_Probe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &status);
      int size = 0;
      MPI_Get_count(&status, MPI_BYTE, &size);
      Message m{status.MPI_TAG, std::vector<uint8_t>(static_cast<size_t>(size))};
      MPI_Recv(m.bytes.data(), size, MPI_BYTE, 0, m.tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      if (m.tag == kTagServerStop) return;
      received.push_back(std::move(m));
    }
  });
  RankRun::Outcome outcome = RankRun::Outcome::kReturned;
  std::string what;
  try {
    node();
  } catch (const InputError& e) {
    outcome = RankRun::Outcome::kInputError;
    what = e.what();
  } catch (const std::exception& e) {
    outcome = RankRun::Outcome::kOtherError;
    what = e.what();
  }
  MPI_Send(nullptr, 0, MPI_BYTE, 0, kTagServerStop, MPI_COMM_WORLD);
  server.join();
  MPI_Finalize();
  std::string out;
  for (const Message& m : received)
    Append(&out, m.tag, m.bytes.data(), static_cast<uint32_t>(m.bytes.size()));
  Finish(fd, std::move(out), outcome, what);
}

RankRun RunRank(const std::function<void()>& node,
                const std::function<bool(std::string*)>& before_mpi = {}) {
  int fds[2];
  if (pipe(fds) != 0) return {{}, RankRun::Outcome::kDied, "no pipe"};
  const pid_t pid = fork();
  if (pid < 0) return {{}, RankRun::Outcome::kDied, "fork failed"};
  if (pid == 0) {
    close(fds[0]);
    ChildRank(fds[1], before_mpi, node);
  }
  close(fds[1]);
  std::string in;
  char buffer[1 << 16];
  for (ssize_t n; (n = read(fds[0], buffer, sizeof buffer)) > 0;) in.append(buffer, n);
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  RankRun run{{}, RankRun::Outcome::kDied, ""};
  for (size_t at = 0; at + 8 <= in.size();) {
    int32_t tag;
    uint32_t size;
    std::memcpy(&tag, in.data() + at, 4);
    std::memcpy(&size, in.data() + at + 4, 4);
    const uint8_t* data = reinterpret_cast<const uint8_t*>(in.data() + at + 8);
    at += 8 + size;
    if (tag >= 0) {
      run.messages.push_back({tag, std::vector<uint8_t>(data, data + size)});
    } else {
      run.outcome = static_cast<RankRun::Outcome>(-1 - tag);
      run.what.assign(reinterpret_cast<const char*>(data), size);
    }
  }
  if (run.outcome == RankRun::Outcome::kDied) {
    run.what = WIFSIGNALED(status) ? "the rank died of signal " + std::to_string(WTERMSIG(status))
                                   : "the rank exited " + std::to_string(WEXITSTATUS(status));
  }
  return run;
}

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("camera_node_test_" + std::to_string(getpid()) + "_" + name))
      .string();
}

// The node's blob packets, and whether one end message, empty and last, closed them.
std::vector<io::BlobPacket> Packets(const RankRun& run, bool* ended) {
  std::vector<io::BlobPacket> packets;
  int ends = 0;
  for (size_t k = 0; k < run.messages.size(); ++k) {
    const Message& m = run.messages[k];
    if (m.tag == kTagEnd) {
      ++ends;
      continue;
    }
    EXPECT_EQ(m.tag, kTagBlobs) << "message " << k;
    packets.push_back(io::DecodeBlobPacket(m.bytes.data(), m.bytes.size(), "message"));
  }
  *ended = ends == 1 && run.messages.back().tag == kTagEnd && run.messages.back().bytes.empty();
  return packets;
}

recon::ImagePoint DrawPoint(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> pixel(0, 640), split(0, 3);
  std::uniform_real_distribution<float> unit(0, 1);
  recon::ImagePoint p;
  p.pixel = Draw2(pixel, rng);
  p.merged = rng() % 2 == 0;
  p.roundness = unit(rng);
  if (p.merged) p.split_px = Draw2(split, rng).cast<float>();
  p.intensity = 5000 * unit(rng);
  return p;
}

struct BlobRecording {
  std::string path;
  std::vector<recon::ObservationFrame> frames;
  std::vector<double> timestamps;
};

BlobRecording WriteBlobRecording(int cameras, int sets, std::mt19937_64& rng) {
  BlobRecording r{TempPath("blobs_" + std::to_string(rng()) + ".bin"), {}, {}};
  io::BlobFileWriter writer(r.path, cameras);
  const int64_t first_id = static_cast<int64_t>(rng() % 100000);
  for (int k = 0; k < sets; ++k) {
    recon::ObservationFrame f;
    f.frame_id = first_id + k;
    f.cameras.resize(cameras);
    for (auto& points : f.cameras) {
      const int n = static_cast<int>(rng() % 5);
      for (int i = 0; i < n; ++i) points.push_back(DrawPoint(rng));
    }
    r.timestamps.push_back(f.frame_id / 262.0 + 1e-7 * static_cast<double>(rng() % 100));
    writer.Write(f, r.timestamps.back());
    r.frames.push_back(std::move(f));
  }
  writer.Close();
  return r;
}

// A node's run on `options`, with `stop` preset.
RankRun RunNode(const CameraNodeOptions& options, bool stop = false) {
  return RunRank([&options, stop] {
    const std::atomic<bool> stop_flag{stop};
    RunCameraNode(options, &stop_flag);
  });
}

TEST(CameraNodeRank, ReplaysItsCamerasRecordedBlobsBitForBitThenTheEnd) {
  std::mt19937_64 rng(29);
  for (int trial = 0; trial < 3; ++trial) {
    const int cameras = std::uniform_int_distribution<int>(2, 6)(rng);
    const int sets = std::uniform_int_distribution<int>(5, 40)(rng);
    const BlobRecording recording = WriteBlobRecording(cameras, sets, rng);
    CameraNodeOptions options;
    options.camera = std::uniform_int_distribution<int>(0, cameras - 1)(rng);
    options.num_cameras = cameras;
    options.replay = recording.path;
    const RankRun run = RunNode(options);
    ASSERT_EQ(run.outcome, RankRun::Outcome::kReturned) << run.what;
    bool ended = false;
    const std::vector<io::BlobPacket> packets = Packets(run, &ended);
    EXPECT_TRUE(ended) << "no end message, or not last";
    ASSERT_EQ(packets.size(), static_cast<size_t>(sets));
    for (int k = 0; k < sets; ++k) {
      const io::BlobPacket expected{options.camera, recording.frames[k].frame_id,
                                    recording.timestamps[k],
                                    recording.frames[k].cameras[options.camera]};
      EXPECT_EQ(run.messages[k].bytes, io::EncodeBlobPacket(expected))
          << "camera " << options.camera << " of " << cameras << ", set " << k;
    }
    std::filesystem::remove(recording.path);
  }
}

TEST(CameraNodeRank, SendsMaxFramesThenTheEndAndOnlyTheEndWhenStopped) {
  std::mt19937_64 rng(31);
  const BlobRecording recording = WriteBlobRecording(3, 30, rng);
  CameraNodeOptions options;
  options.camera = 2;
  options.num_cameras = 3;
  options.replay = recording.path;
  options.max_frames = std::uniform_int_distribution<int>(1, 29)(rng);
  bool ended = false;
  const RankRun limited = RunNode(options);
  ASSERT_EQ(limited.outcome, RankRun::Outcome::kReturned) << limited.what;
  const std::vector<io::BlobPacket> packets = Packets(limited, &ended);
  EXPECT_TRUE(ended);
  ASSERT_EQ(static_cast<int64_t>(packets.size()), options.max_frames);
  EXPECT_EQ(packets.back().frame_id, recording.frames[options.max_frames - 1].frame_id);
  const RankRun stopped = RunNode(options, /*stop=*/true);
  ASSERT_EQ(stopped.outcome, RankRun::Outcome::kReturned) << stopped.what;
  EXPECT_TRUE(Packets(stopped, &ended).empty());
  EXPECT_TRUE(ended) << "a stopped node still tells rank 0 it is done";
  std::filesystem::remove(recording.path);
}

// A camera's image: black level 10 with read noise, and disks of radius 3 px at +150 DN on
// whole pixels, drawn from `seed` alone so that whoever knows the seed knows the image.
struct DrawnImage {
  Image image;
  std::vector<Eigen::Vector2d> centres;
};

DrawnImage DrawImage(uint64_t seed, int width, int height) {
  std::mt19937_64 rng(seed);
  DrawnImage d{Image(width, height), {}};
  const int n = 1 + static_cast<int>(rng() % 4);
  while (static_cast<int>(d.centres.size()) < n) {
    const int x = 8 + static_cast<int>(rng() % (width - 16));
    const Eigen::Vector2d c(x, 8 + static_cast<int>(rng() % (height - 16)));
    if (std::all_of(d.centres.begin(), d.centres.end(),
                    [&c](const Eigen::Vector2d& o) { return (o - c).norm() > 14; }))
      d.centres.push_back(c);
  }
  std::normal_distribution<double> read(0, 1.0);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      double level = 10;
      for (const Eigen::Vector2d& c : d.centres)
        if ((Eigen::Vector2d(x, y) - c).squaredNorm() <= 9) level += 150;
      d.image.at(x, y) =
          static_cast<uint8_t>(std::clamp(std::round(level + read(rng)), 0.0, 255.0));
    }
  }
  return d;
}

uint64_t ImageSeed(int camera, int64_t frame_id) {
  return 1000003ull * static_cast<uint64_t>(camera + 1) + static_cast<uint64_t>(frame_id);
}

// The node's points are the detector's on its camera's frames, and they are the disks drawn.
void ExpectDetectedAsDrawn(const std::vector<io::BlobPacket>& packets, int camera, int num_cameras,
                           int image_camera, int width, int height) {
  capture::FrameSetDetector detector(num_cameras);
  for (const io::BlobPacket& p : packets) {
    EXPECT_EQ(p.camera, camera);
    const DrawnImage drawn = DrawImage(ImageSeed(image_camera, p.frame_id), width, height);
    capture::FrameSet alone;
    alone.frame_id = p.frame_id;
    alone.frames.push_back({camera, p.frame_id, p.timestamp_s, drawn.image});
    const std::vector<recon::ImagePoint> expected = detector.Detect(alone).cameras[camera];
    EXPECT_EQ(io::EncodeBlobPacket(p),
              io::EncodeBlobPacket({camera, p.frame_id, p.timestamp_s, expected}))
        << "frame " << p.frame_id << ": not the detector's points of camera " << camera;
    ASSERT_EQ(p.points.size(), drawn.centres.size()) << "frame " << p.frame_id;
    for (const recon::ImagePoint& q : p.points) {
      double nearest = 1e9;
      for (const Eigen::Vector2d& c : drawn.centres)
        nearest = std::min(nearest, (q.pixel - c).norm());
      EXPECT_LT(nearest, 0.5) << "frame " << p.frame_id << ": a point at " << q.pixel.transpose();
    }
  }
}

TEST(CameraNodeRank, DetectsItsCamerasFramesOfAFrameRecording) {
  std::mt19937_64 rng(37);
  const int cameras = std::uniform_int_distribution<int>(2, 4)(rng);
  const int sets = std::uniform_int_distribution<int>(3, 8)(rng);
  const int64_t first_id = std::uniform_int_distribution<int64_t>(0, 1000)(rng);
  const int kWidth = 160, kHeight = 120;
  const std::string path = TempPath("frames.bin");
  {
    capture::FrameFileWriter writer(path,
                                    std::vector<std::pair<int, int>>(cameras, {kWidth, kHeight}));
    for (int64_t id = first_id; id < first_id + sets; ++id) {
      capture::FrameSet set{id, id / 262.0, {}};
      for (int c = 0; c < cameras; ++c)
        set.frames.push_back(
            {c, id, id / 262.0, DrawImage(ImageSeed(c, id), kWidth, kHeight).image});
      writer.Write(set);
    }
  }
  CameraNodeOptions options;
  options.camera = std::uniform_int_distribution<int>(0, cameras - 1)(rng);
  options.num_cameras = cameras;
  options.replay = path;
  const RankRun run = RunNode(options);
  ASSERT_EQ(run.outcome, RankRun::Outcome::kReturned) << run.what;
  bool ended = false;
  const std::vector<io::BlobPacket> packets = Packets(run, &ended);
  EXPECT_TRUE(ended);
  ASSERT_EQ(packets.size(), static_cast<size_t>(sets));
  for (int k = 0; k < sets; ++k) {
    EXPECT_EQ(packets[k].frame_id, first_id + k);
    EXPECT_EQ(packets[k].timestamp_s, (first_id + k) / 262.0);
  }
  ExpectDetectedAsDrawn(packets, options.camera, cameras, options.camera, kWidth, kHeight);
  std::filesystem::remove(path);
}

// One camera's frames, numbered from 0, drawn by DrawImage (as camera `image_camera`).
class DrawnSource : public capture::FrameSource {
 public:
  DrawnSource(int image_camera, int width, int height)
      : image_camera_(image_camera), width_(width), height_(height) {}
  std::optional<capture::FrameSet> Next() override {
    const int64_t id = next_++;
    capture::FrameSet set{id, id / 262.0, {}};
    set.frames.push_back(
        {0, id, id / 262.0, DrawImage(ImageSeed(image_camera_, id), width_, height_).image});
    return set;
  }
  int num_cameras() const override { return 1; }

 private:
  int image_camera_, width_, height_;
  int64_t next_ = 0;
};

// The node owns one camera of the rig file: it opens that camera alone (nothing answers at the
// others' addresses) and sends its points as the rig's camera, not as a one-camera rig's 0.
TEST(CameraNodeRank, DetectsItsOwnCameraOfTheRigThroughAravis) {
  const int kCameras = 3, kWidth = 96, kHeight = 64;
  std::mt19937_64 rng(41);
  const int mine = std::uniform_int_distribution<int>(1, kCameras - 1)(rng);
  const int64_t frames = std::uniform_int_distribution<int64_t>(10, 25)(rng);
  capture::LiveRig rig;
  rig.fps = 262;
  rig.acquisition_fps = 100;
  rig.end_after_s = 5;  // a camera that never answers ends the node instead of hanging it
  for (int k = 0; k < kCameras; ++k)
    rig.cameras.push_back(
        {"cam" + std::to_string(k), "127.0.0." + std::to_string(k + 2), "", kWidth, kHeight});
  const std::string rig_path = TempPath("rig.yaml");
  capture::SaveLiveRig(rig, rig_path);
  CameraNodeOptions options;
  options.camera = mine;
  options.num_cameras = kCameras;
  options.rig = rig_path;
  options.max_frames = frames;
  const std::string address = rig.cameras[mine].address;
  const RankRun run = RunRank(
      [&options, &address, mine] {
        DrawnSource source(mine, kWidth, kHeight);
        capture::FakeGvCamerasOptions serving;
        serving.addresses = {address};
        capture::FakeGvCameras camera(&source, serving);
        std::atomic<bool> stop{false};
        std::thread serve([&camera, &stop] { camera.Serve(&stop); });
        try {
          RunCameraNode(options, nullptr);
        } catch (...) {
          stop = true;
          serve.join();
          throw;
        }
        stop = true;
        serve.join();
      },
      [](std::string* why) {
        if (!capture::EnterPrivateNetwork(kCameras, why)) return false;
        // Open MPI's out-of-band channel finds no network once loopback has a second address.
        setenv("OMPI_MCA_oob_tcp_if_include", "lo", 1);
        return true;
      });
  if (run.outcome == RankRun::Outcome::kSkipped) GTEST_SKIP() << run.what;
  ASSERT_EQ(run.outcome, RankRun::Outcome::kReturned) << run.what;
  bool ended = false;
  const std::vector<io::BlobPacket> packets = Packets(run, &ended);
  EXPECT_TRUE(ended);
  ASSERT_EQ(static_cast<int64_t>(packets.size()), frames);
  for (size_t k = 1; k < packets.size(); ++k)
    EXPECT_EQ(packets[k].frame_id, packets[k - 1].frame_id + 1) << "a frame was lost";
  for (const io::BlobPacket& p : packets)
    EXPECT_NEAR(p.timestamp_s, p.frame_id / 262.0, 1e-9) << "frame " << p.frame_id;
  ExpectDetectedAsDrawn(packets, mine, kCameras, mine, kWidth, kHeight);
  std::filesystem::remove(rig_path);
}

TEST(CameraNodeRank, ACameraOutsideTheRigIsAnInputErrorNamingItAndTheRigsCount) {
  std::mt19937_64 rng(43);
  const BlobRecording recording = WriteBlobRecording(4, 3, rng);
  for (int trial = 0; trial < 2; ++trial) {
    CameraNodeOptions options;
    options.num_cameras = std::uniform_int_distribution<int>(1, 8)(rng);
    options.camera = trial == 0
                         ? -std::uniform_int_distribution<int>(1, 5)(rng)
                         : options.num_cameras + std::uniform_int_distribution<int>(0, 5)(rng);
    options.replay = recording.path;
    const RankRun run = RunNode(options);
    ASSERT_EQ(run.outcome, RankRun::Outcome::kInputError) << run.what;
    EXPECT_NE(run.what.find("camera " + std::to_string(options.camera) + ": the rig has " +
                            std::to_string(options.num_cameras) + " cameras"),
              std::string::npos)
        << run.what;
    EXPECT_TRUE(run.messages.empty()) << "a refused node sent something";
  }
  std::filesystem::remove(recording.path);
}

TEST(CameraNodeRank, AnUnreadableRecordingOrRigIsAnInputErrorNamingTheFile) {
  const std::string missing = TempPath("no_such_recording.bin");
  const std::string garbage = TempPath("garbage.bin");
  std::ofstream(garbage) << "neither frames nor blobs\n";
  const std::string missing_rig = TempPath("no_such_rig.yaml");
  CameraNodeOptions options;
  options.num_cameras = 2;
  for (const std::string* path : {&missing, &garbage, &missing_rig}) {
    options.replay = path == &missing_rig ? "" : *path;
    options.rig = path == &missing_rig ? *path : "";
    const RankRun run = RunNode(options);
    ASSERT_EQ(run.outcome, RankRun::Outcome::kInputError) << *path << ": " << run.what;
    EXPECT_NE(run.what.find(*path), std::string::npos) << run.what;
  }
  std::filesystem::remove(garbage);
}

TEST(CameraNodeFiles, FrameRecordingsAreToldFromBlobRecordingsAndOtherFiles) {
  std::mt19937_64 rng(47);
  const std::string frames = TempPath("is_frames.bin");
  { capture::FrameFileWriter writer(frames, {{8, 8}}); }
  const BlobRecording blobs = WriteBlobRecording(2, 1, rng);
  const std::string short_magic = TempPath("short.bin");
  std::ofstream(short_magic) << "MOCAPFR";
  EXPECT_TRUE(IsFrameRecording(frames));
  EXPECT_FALSE(IsFrameRecording(blobs.path));
  EXPECT_FALSE(IsFrameRecording(short_magic));
  EXPECT_FALSE(IsFrameRecording(TempPath("absent.bin")));
  for (const std::string& p : {frames, blobs.path, short_magic}) std::filesystem::remove(p);
}

TEST(CameraNodeFiles, CameraCountIsTheRigsOrTheRecordingsWhicheverTheOptionsName) {
  std::mt19937_64 rng(53);
  const int in_rig = std::uniform_int_distribution<int>(1, 12)(rng);
  const int in_frames = std::uniform_int_distribution<int>(1, 12)(rng);
  const int in_blobs = std::uniform_int_distribution<int>(1, 12)(rng);
  capture::LiveRig rig;
  for (int k = 0; k < in_rig; ++k)
    rig.cameras.push_back(
        {"cam" + std::to_string(k), "127.0.0." + std::to_string(k + 2), "", 0, 0});
  CameraNodeOptions options;
  options.rig = TempPath("count_rig.yaml");
  capture::SaveLiveRig(rig, options.rig);
  EXPECT_EQ(CameraCount(options), in_rig);
  const std::string frames = TempPath("count_frames.bin");
  { capture::FrameFileWriter writer(frames, std::vector<std::pair<int, int>>(in_frames, {8, 8})); }
  options.replay = frames;  // a recording, when named, over the rig
  EXPECT_EQ(CameraCount(options), in_frames);
  const BlobRecording blobs = WriteBlobRecording(in_blobs, 1, rng);
  options.replay = blobs.path;
  EXPECT_EQ(CameraCount(options), in_blobs);
  options.replay.clear();
  options.rig = TempPath("no_such_count_rig.yaml");
  try {
    CameraCount(options);
    ADD_FAILURE() << "a missing rig file was counted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(options.rig), std::string::npos) << e.what();
  }
  for (const std::string& p : {frames, blobs.path, TempPath("count_rig.yaml")})
    std::filesystem::remove(p);
}

}  // namespace
}  // namespace mocap::live
