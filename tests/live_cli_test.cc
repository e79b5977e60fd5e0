// End-to-end tests of the live rig, run as a user would run it: `mocap fake-cameras` serves the
// twin's frames through Aravis's fake GigE Vision cameras (one per loopback address, inside a
// network namespace this test makes), and `mocap run --cameras` films them with AravisSource
// over the real protocol, then is compared with the in-process SimSource run.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <thread>

#include "capture/private_network_test_support.h"
#include "sim/test_support.h"
#include "tests/command.h"

namespace mocap {
namespace {

using Result = test::CommandResult;
using test::Mocap;
std::string Bin() { return test::MocapBinary(); }

std::string ReadAll(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

nlohmann::json ReadJson(const std::string& path) { return nlohmann::json::parse(ReadAll(path)); }

// A command in the background (`mocap fake-cameras`, oscdump), its output in `log`.
class Background {
 public:
  Background(const Background&) = delete;
  Background& operator=(const Background&) = delete;
  Background(const std::string& command, const std::string& log) {
    pid_ = fork();
    if (pid_ == 0) {
      const std::string cmd = "exec " + command + " > " + log + " 2>&1 < /dev/null";
      execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
  }
  ~Background() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      Wait();
    }
  }
  // Waits for a file it writes (the rig file, once the cameras listen); false when it exits first.
  bool WaitForFile(const std::string& path, double timeout_s) {
    const auto t0 = std::chrono::steady_clock::now();
    while (!std::filesystem::exists(path)) {
      int status;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return false;
      }
      if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > timeout_s)
        return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return true;
  }
  int Wait() {
    int status = 0;
    if (pid_ > 0) waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

 private:
  pid_t pid_ = -1;
};

Background FakeCameras(const std::string& args, const std::string& log) {
  return Background(Bin() + " fake-cameras " + args, log);
}

const std::string kDefault = sim::RepoRoot() + "/scenarios/default.yaml";
constexpr int kFrames = 300;  // the start pose and the first steps: the subject is measured

// The default scenario's first frames, rendered once for every test of this process (the
// binary runs as one ctest test): frames.bin and the true calibration, as `mocap simulate`
// writes them. The fake cameras serve it, and SimSource in `mocap run` renders the same frames.
const std::string& Recording() {
  static const std::string dir = [] {
    const std::string d = testing::TempDir() + "/live_recording";
    const Result r =
        Mocap("simulate " + kDefault + " --frames " + std::to_string(kFrames) + " --out " + d);
    EXPECT_EQ(r.status, 0) << r.output;
    return d;
  }();
  return dir;
}
std::string Calib() { return Recording() + "/calibration_true.yaml"; }
std::string Frames() { return Recording() + "/frames.bin"; }
// The fake cameras serving the recording at 60 fps each.
std::string Serving(const std::string& rig) {
  return kDefault + " --recording " + Frames() + " --serve-fps 60 --rig-out " + rig + " --frames " +
         std::to_string(kFrames);
}

class LiveRigCli : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string why;
    if (!capture::EnterPrivateNetwork(6, &why)) GTEST_SKIP() << why;
    dir_ = testing::TempDir() + "/live_cli_" +
           testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  // The in-process SimSource run the camera runs are compared with (made once).
  static const std::string& ReferenceRun() {
    static const std::string dir = [] {
      const std::string d = testing::TempDir() + "/live_cli_reference";
      const Result r = Mocap("run " + kDefault + " --frames " + std::to_string(kFrames) +
                             " --calibration truth --out " + d);
      EXPECT_EQ(r.status, 0) << r.output;
      return d;
    }();
    return dir;
  }
  std::string dir_;
};

// Rows of a markers.csv by frame id (the header dropped).
std::map<int64_t, std::string> RowsByFrame(const std::string& path) {
  std::map<int64_t, std::string> rows;
  std::istringstream in(ReadAll(path));
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) rows[std::stoll(line.substr(0, line.find(',')))] += line + "\n";
  return rows;
}

TEST_F(LiveRigCli, FakeCamerasThroughAravisGiveTheSameResultsAsTheTwinInProcess) {
  const std::string rig = dir_ + "/rig.yaml";
  Background fake = FakeCameras(Serving(rig), dir_ + "/fake.log");
  ASSERT_TRUE(fake.WaitForFile(rig, 120)) << ReadAll(dir_ + "/fake.log");
  const Result r = Mocap("run " + kDefault + " --cameras " + rig + " --frames " +
                         std::to_string(kFrames) + " --calibration truth --out " + dir_ + "/live");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(fake.Wait(), 0) << ReadAll(dir_ + "/fake.log");
  const nlohmann::json live = ReadJson(dir_ + "/live/metrics.json");
  const nlohmann::json ref = ReadJson(ReferenceRun() + "/metrics.json");
  const nlohmann::json& capture = live["capture"];
  // Every frame set is accounted for: handed on, or skipped (a buffer lost on the way).
  EXPECT_EQ(capture["sets"].get<int64_t>() + capture["skipped_frames"].get<int64_t>(), kFrames)
      << capture.dump();
  int64_t bad_buffers = 0;
  for (const auto& c : capture["cameras"]) bad_buffers += c["bad_buffers"].get<int64_t>();
  EXPECT_LE(capture["skipped_frames"].get<int64_t>(), bad_buffers)
      << "sets lost without a lost buffer: " << capture.dump();
  const auto live_rows = RowsByFrame(dir_ + "/live/markers.csv"),
             ref_rows = RowsByFrame(ReferenceRun() + "/markers.csv");
  if (capture["skipped_frames"].get<int64_t>() == 0) {
    // The same images, so the same detections, labels and joints, to the last digit.
    for (const char* block : {"marker3d", "labeling", "gaps", "joints"})
      EXPECT_EQ(live[block], ref[block]) << block;
    EXPECT_EQ(ReadAll(dir_ + "/live/markers.csv"), ReadAll(ReferenceRun() + "/markers.csv"));
    EXPECT_EQ(ReadAll(dir_ + "/live/joints.csv"), ReadAll(ReferenceRun() + "/joints.csv"));
  } else {
    // What packet timing explains: identical up to the first lost set, the same labels after.
    std::printf("note: %lld frame sets lost on loopback\n",
                static_cast<long long>(capture["skipped_frames"].get<int64_t>()));
    for (const auto& [frame, row] : live_rows) {
      if (!ref_rows.count(frame) || row.find(",missing,") != std::string::npos) break;
      EXPECT_EQ(row, ref_rows.at(frame)) << "frame " << frame;
    }
    EXPECT_EQ(live["labeling"]["accuracy"], ref["labeling"]["accuracy"]);
  }
}

TEST_F(LiveRigCli, ACameraPulledMidRunIsFlaggedTheOthersGoOnAndItIsTakenBack) {
  const std::string rig = dir_ + "/rig.yaml";
  // cam2 vanishes from the network 0.3 s into the capture for 0.6 s (157 frames: 2.6 s at 60 fps).
  Background fake = FakeCameras(Serving(rig) + " --outage 2:0.3:0.6", dir_ + "/fake.log");
  ASSERT_TRUE(fake.WaitForFile(rig, 120)) << ReadAll(dir_ + "/fake.log");
  const Result r = Mocap("run " + kDefault + " --cameras " + rig + " --frames " +
                         std::to_string(kFrames) + " --calibration truth --out " + dir_ + "/live");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(fake.Wait(), 0);
  const nlohmann::json live = ReadJson(dir_ + "/live/metrics.json");
  const nlohmann::json& capture = live["capture"];
  const nlohmann::json& cam2 = capture["cameras"][2];
  EXPECT_EQ(cam2["losses"], 1) << capture.dump();
  EXPECT_EQ(cam2["reconnects"], 1) << capture.dump();
  int64_t other_bad = 0;
  for (int k : {0, 1, 3, 4, 5}) {
    EXPECT_EQ(capture["cameras"][k]["losses"], 0) << capture.dump();
    other_bad += capture["cameras"][k]["bad_buffers"].get<int64_t>();
  }
  // No frame set of the other cameras is lost (but for buffers lost on the way).
  EXPECT_LE(capture["skipped_frames"].get<int64_t>(), other_bad) << capture.dump();
  EXPECT_EQ(capture["sets"].get<int64_t>() + capture["skipped_frames"].get<int64_t>(), kFrames);
  EXPECT_GE(live["labeling"]["accuracy"].get<double>(), 0.999) << live["labeling"].dump();
  EXPECT_EQ(live["labeling"]["swaps"], 0);
}

TEST_F(LiveRigCli, ARigFileNamingACameraThatIsNotThereFailsNamingIt) {
  const std::string rig = dir_ + "/rig.yaml";
  {
    std::ofstream out(rig);
    out << "cameras:\n";
    for (int k = 0; k < 6; ++k)
      out << "  - {name: cam" << k << ", address: 127.0.0." << (k == 3 ? 99 : k + 2) << "}\n";
  }
  // Nothing serves in this namespace; the error lists every camera that did not answer.
  const Result r = Mocap("run " + kDefault + " --cameras " + rig +
                         " --frames 10 --calibration truth --out " + dir_ + "/live");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(rig), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("cam3 at 127.0.0.99"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("internal check"), std::string::npos) << r.output;
}

// `mocap live` on a recording of the default scenario: the start pose and the first steps,
// rendered once (frames.bin and the true calibration, as `mocap simulate` writes them).
class LiveCli : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string why;
    if (!capture::EnterPrivateNetwork(0, &why)) GTEST_SKIP() << why;
    dir_ = testing::TempDir() + "/live_" +
           testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  // Runs a scenario's first `frames` frame sets (dir_/run), then replays its blobs through
  // `mocap live LIVE_ARGS` at its own rate streaming to oscdump (dir_/live); returns what oscdump
  // printed, or "" after a failure (recorded).
  std::string RunThenReplay(const std::string& scenario, int frames, const std::string& live_args) {
    const Result run = Mocap("run " + sim::RepoRoot() + "/scenarios/" + scenario +
                             " --calibration truth --frames " + std::to_string(frames) + " --out " +
                             dir_ + "/run");
    EXPECT_EQ(run.status, 0) << run.output;
    if (run.status != 0) return "";
    const std::string dump = dir_ + "/oscdump.txt";
    Background oscdump("oscdump -L 39539", dump);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // it binds its port
    const Result live = Mocap(
        "live --replay " + dir_ + "/run/blobs.bin --calib " + dir_ + "/run/calibration.yaml " +
        live_args + " --realtime --osc 127.0.0.1:39539 --control-port 0 --out " + dir_ + "/live");
    EXPECT_EQ(live.status, 0) << live.output;
    std::this_thread::sleep_for(
        std::chrono::milliseconds(500));  // it holds bundles until their timetag
    return live.status == 0 ? dump : "";
  }
  std::string dir_;
};

// Rows of a CSV without its header.
std::string Body(const std::string& path) {
  const std::string all = ReadAll(path);
  return all.substr(std::min(all.size(), all.find('\n') + 1));
}

Result MpiRun(int ranks, const std::string& args) {
  // As root, OpenMPI wants to be told; as anyone else these are ignored.
  return test::RunCommand(
      "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun --oversubscribe -np " +
      std::to_string(ranks) + " " + Bin() + " " + args);
}

TEST_F(LiveCli, MpiRanksAsThePapersSevenComputersMatchTheSingleProcessExactly) {
  const std::string common =
      " --replay " + Frames() + " --calib " + Calib() + " --osc off --control-port 0";
  const Result single = Mocap("live" + common + " --record-blobs --out " + dir_ + "/single");
  ASSERT_EQ(single.status, 0) << single.output;
  const std::string joints = Body(dir_ + "/single/joints.csv");
  ASSERT_GT(std::count(joints.begin(), joints.end(), '\n'), 50)
      << "the subject was not measured: no joints";
  // Seven ranks: the server and one per camera (detection on the camera ranks).
  const Result mpi = MpiRun(7, "live --mpi" + common + " --out " + dir_ + "/mpi");
  ASSERT_EQ(mpi.status, 0) << mpi.output;
  EXPECT_EQ(ReadAll(dir_ + "/mpi/markers.csv"), ReadAll(dir_ + "/single/markers.csv"));
  EXPECT_EQ(ReadAll(dir_ + "/mpi/joints.csv"), ReadAll(dir_ + "/single/joints.csv"));
  // Eight: a figure controller joins and receives every frame's joint angles.
  const Result controlled = MpiRun(8, "live --mpi" + common + " --out " + dir_ + "/controlled");
  ASSERT_EQ(controlled.status, 0) << controlled.output;
  EXPECT_EQ(Body(dir_ + "/controlled/controller_joints.csv"), joints);
  // The recorded blobs replay to the same result (in one process and over MPI).
  const std::string blobs =
      " --replay " + dir_ + "/single/blobs.bin --calib " + Calib() + " --osc off --control-port 0";
  const Result replay = Mocap("live" + blobs + " --out " + dir_ + "/replay");
  ASSERT_EQ(replay.status, 0) << replay.output;
  EXPECT_EQ(Body(dir_ + "/replay/joints.csv"), joints);
  const Result mpi_replay = MpiRun(7, "live --mpi" + blobs + " --out " + dir_ + "/mpi_replay");
  ASSERT_EQ(mpi_replay.status, 0) << mpi_replay.output;
  EXPECT_EQ(Body(dir_ + "/mpi_replay/joints.csv"), joints);
  // The camera ranks as mocap-camera (what a camera computer runs: no twin, no tracker) beside
  // the server: the same markers.
  const std::string camera_bin = Bin().substr(0, Bin().rfind('/') + 1) + "mocap-camera";
  const Result mpmd = test::RunCommand(
      "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun --oversubscribe -np 1 " +
      Bin() + " live --mpi" + common + " --out " + dir_ + "/mpmd : -np 6 " + camera_bin +
      " --replay " + Frames());
  ASSERT_EQ(mpmd.status, 0) << mpmd.output;
  EXPECT_EQ(ReadAll(dir_ + "/mpmd/markers.csv"), ReadAll(dir_ + "/single/markers.csv"));
  // The wrong number of ranks: one clear message, exit 2.
  const Result wrong = MpiRun(5, "live --mpi" + common + " --out " + dir_ + "/wrong");
  EXPECT_EQ(wrong.status, 2) << wrong.output;
  EXPECT_NE(wrong.output.find("5 ranks; the rig's 6 cameras need 7"), std::string::npos)
      << wrong.output;
}

// oscdump (liblo-tools), an independent OSC decoder, receives the stream; the angles it
// decodes are the pipeline's (joints.csv), to float32 and its six printed decimals.
TEST_F(LiveCli, OscdumpDecodesTheJointAnglesThePipelineComputed) {
  if (std::system("command -v oscdump > /dev/null") != 0)
    GTEST_SKIP() << "oscdump not installed (liblo-tools)";
  const std::string dump = dir_ + "/oscdump.txt";
  Background oscdump("oscdump -L 39539", dump);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // it binds its port
  const Result r = Mocap("live --replay " + Frames() + " --calib " + Calib() +
                         " --realtime --osc 127.0.0.1:39539 --out " + dir_ + "/live");
  ASSERT_EQ(r.status, 0) << r.output;
  std::this_thread::sleep_for(
      std::chrono::milliseconds(500));  // it holds bundles until their timetag
  std::map<int64_t, std::vector<double>> sent;
  {
    std::istringstream in(Body(dir_ + "/live/joints.csv"));
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream row(line);
      std::string cell;
      std::getline(row, cell, ',');
      const int64_t frame = std::stoll(cell);
      while (std::getline(row, cell, ',')) sent[frame].push_back(std::stod(cell));
      sent[frame].pop_back();  // the residual is not streamed
    }
  }
  ASSERT_GT(sent.size(), 50u);
  std::map<int64_t, std::vector<double>> received;
  std::istringstream in(ReadAll(dump));
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string timetag, address, types;
    words >> timetag >> address >> types;
    if (address != "/mocap/v1/joints") continue;
    int64_t frame;
    words >> frame;
    double v;
    while (words >> v) received[frame].push_back(v);
  }
  ASSERT_EQ(received.size(), sent.size()) << "bundles lost on loopback, or not decoded";
  for (const auto& [frame, dofs] : sent) {
    ASSERT_TRUE(received.count(frame)) << "frame " << frame;
    ASSERT_EQ(received[frame].size(), dofs.size());
    for (size_t k = 0; k < dofs.size(); ++k) {
      // float32 (6e-8 relative) then six decimals (5e-7 absolute).
      EXPECT_NEAR(received[frame][k], dofs[k], 5e-7 + 1e-7 * std::abs(dofs[k]))
          << "frame " << frame << " dof " << k;
    }
  }
}

// The twin's pipeline and the live rig track rigid bodies with the same stage
// (recon::TrackBesideSubject): prop_and_drone's blobs replayed through `mocap live --bodies`
// stream the poses the run wrote to rigid_bodies.csv, as oscdump decodes them.
TEST_F(LiveCli, RigidBodiesAreStreamedAsTheTwinsPipelineTrackedThem) {
  if (std::system("command -v oscdump > /dev/null") != 0)
    GTEST_SKIP() << "oscdump not installed (liblo-tools)";
  const std::string scenarios = sim::RepoRoot() + "/scenarios";
  // The first 400 frame sets: the start pose, the first steps, the drone's first turn.
  const std::string dump = RunThenReplay("prop_and_drone.yaml", 400,
                                         "--bodies " + scenarios + "/bodies/prop_and_drone.yaml");
  if (dump.empty()) return;
  // The run's poses: (frame, body) -> state, x, y, z, qw, qx, qy, qz.
  std::map<std::pair<int64_t, std::string>, std::vector<std::string>> ran;
  {
    std::istringstream in(Body(dir_ + "/run/rigid_bodies.csv"));
    std::string line;
    while (std::getline(in, line)) {
      std::vector<std::string> cells;
      std::istringstream row(line);
      for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
      ran[{std::stoll(cells[0]), cells[2]}] =
          std::vector<std::string>(cells.begin() + 3, cells.begin() + 11);
    }
  }
  ASSERT_EQ(ran.size(), 800u);
  static const std::map<std::string, std::string> kStates = {
      {"tracked", "0"}, {"predicted", "1"}, {"lost", "2"}, {"ambiguous", "3"}};
  std::istringstream in(ReadAll(dump));
  std::string line;
  int64_t frame = -1;
  size_t compared = 0, placed = 0;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string timetag, address, types;
    words >> timetag >> address >> types;
    if (address == "/mocap/v1/frame") words >> frame;
    if (address != "/mocap/v1/body") continue;
    std::string name, state;
    std::vector<double> v(7);
    words >> name;
    if (name.size() >= 2 && name.front() == '"')
      name = name.substr(1, name.size() - 2);  // oscdump quotes strings
    for (double& x : v) words >> x;
    words >> state;
    const auto it = ran.find({frame, name});
    ASSERT_NE(it, ran.end()) << "frame " << frame << " " << name;
    const std::vector<std::string>& row = it->second;
    EXPECT_EQ(state, kStates.at(row[0])) << "frame " << frame << " " << name;
    ++compared;
    if (row[1].empty()) continue;
    ++placed;
    // float32 (6e-8 relative) then six decimals (5e-7 absolute).
    for (int k = 0; k < 7; ++k)
      EXPECT_NEAR(v[k], std::stod(row[1 + k]), 5e-7 + 1e-7 * std::abs(v[k])) << "frame " << frame;
  }
  EXPECT_EQ(compared, ran.size()) << "bundles lost on loopback, or not decoded";
  EXPECT_GT(placed, 790u);
  // And the live rig's own rigid_bodies.csv is the run's, byte for byte.
  EXPECT_EQ(ReadAll(dir_ + "/live/rigid_bodies.csv"), ReadAll(dir_ + "/run/rigid_bodies.csv"));
}

// Several subjects and rigid bodies live (issue 26): four_subjects' blobs (four people, a carried
// box, a drone) replayed through `mocap live --subjects --bodies` stream every subject's joints
// (/mocap/v1/subject, as its joints.csv has them) and every body's pose as the twin's pipeline
// tracked it. The live joints agree with the run's within 1e-4 rad after each subject's first
// solved frame (the run solves the frames it waited on once a subject is measured and carries
// on from them; live starts at the measurement, its first frame with no previous pose to hold a
// joint the start pose leaves undetermined at: 4e-4 rad off there).
// Each subject's joints in a run's or a live session's folder: (subject, frame) -> the 34 DOF.
using SubjectJoints = std::map<std::pair<std::string, int64_t>, std::vector<double>>;
SubjectJoints ReadSubjectJoints(const std::string& folder, const std::vector<std::string>& names) {
  SubjectJoints out;
  for (const std::string& name : names) {
    std::istringstream in(Body(folder + "/subjects/" + name + "/joints.csv"));
    for (std::string line; std::getline(in, line);) {
      std::vector<double> cells;
      std::istringstream row(line);
      for (std::string cell; std::getline(row, cell, ',');) cells.push_back(std::stod(cell));
      out[{name, static_cast<int64_t>(cells[0])}] =
          std::vector<double>(cells.begin() + 1, cells.begin() + 35);
    }
  }
  return out;
}

// What oscdump printed of a stream of several subjects and bodies.
struct SeveralStreamed {
  SubjectJoints subjects;                // /mocap/v1/subject: (name, frame) -> the 34 DOF
  std::map<std::string, int> bodies;     // /mocap/v1/body messages, per body
  std::map<int64_t, double> vmc_root_x;  // /mocap/v1/joints (the VMC subject's): frame -> root x
};
SeveralStreamed ReadSeveralStreamed(const std::string& dump) {
  SeveralStreamed out;
  std::istringstream in(ReadAll(dump));
  for (std::string line; std::getline(in, line);) {
    std::istringstream words(line);
    std::string timetag, address, types, name;
    words >> timetag >> address >> types;
    if (address == "/mocap/v1/joints") {
      int64_t frame = -1;
      double root_x = 0;
      words >> frame >> root_x;
      out.vmc_root_x[frame] = root_x;
      continue;
    }
    if (address != "/mocap/v1/subject" && address != "/mocap/v1/body") continue;
    words >> name;
    if (name.size() >= 2 && name.front() == '"')
      name = name.substr(1, name.size() - 2);  // oscdump quotes strings
    if (address == "/mocap/v1/body") {
      ++out.bodies[name];
      continue;
    }
    int64_t frame = -1;
    words >> frame;
    std::vector<double> dofs(34);
    for (double& v : dofs) words >> v;
    out.subjects[{name, frame}] = dofs;
  }
  return out;
}

// Every subject's joints streamed are those solved (float32, then oscdump's six decimals: 5e-7
// absolute), and every frame solved was streamed.
void ExpectStreamedAsSolved(const SubjectJoints& streamed, const SubjectJoints& solved) {
  for (const auto& [key, dofs] : streamed) {
    const auto it = solved.find(key);
    ASSERT_NE(it, solved.end()) << key.first << " frame " << key.second
                                << " streamed, never solved";
    for (size_t k = 0; k < dofs.size(); ++k) {
      EXPECT_NEAR(dofs[k], it->second[k], 5e-7 + 1e-7 * std::abs(dofs[k]))
          << key.first << " " << key.second;
    }
  }
  EXPECT_EQ(streamed.size(), solved.size()) << "bundles lost, or not decoded";
}

// The live session's joints are the run's, frame for frame, up to `last_frame`, but for each
// subject's first five: the live figure starts where the subject is measured, with no frame
// before it (the run solves from the first frame), and each frame's solution weighs the previous
// one's angles in (ik::IkOptions::prior_weight), so the start's difference decays over a few
// frames (below 1e-4 after three to four, measured on rendered frames). Returns the frames solved
// per subject.
std::map<std::string, int> ExpectSolvedAsRan(const SubjectJoints& solved, const SubjectJoints& ran,
                                             int64_t last_frame) {
  constexpr int kSettlingFrames = 5;
  std::map<std::string, int> solved_frames;
  for (const auto& [key, dofs] : solved) {
    if (solved_frames[key.first]++ < kSettlingFrames || key.second > last_frame) continue;
    const auto it = ran.find(key);
    EXPECT_NE(it, ran.end()) << key.first << " frame " << key.second
                             << " solved live, not by the run";
    if (it == ran.end()) continue;
    for (size_t k = 0; k < dofs.size(); ++k)
      EXPECT_NEAR(dofs[k], it->second[k], 1e-4) << key.first << " " << key.second;
  }
  return solved_frames;
}

TEST_F(LiveCli, SeveralSubjectsAndBodiesAreStreamedAsTheTwinsPipelineSolvedThem) {
  if (std::system("command -v oscdump > /dev/null") != 0)
    GTEST_SKIP() << "oscdump not installed (liblo-tools)";
  const std::string scenarios = sim::RepoRoot() + "/scenarios";
  // The start pose (each subject measured after 0.75 s of it) and the first steps.
  const std::string dump =
      RunThenReplay("four_subjects.yaml", 450,
                    "--subjects " + dir_ + "/run/subjects.yaml --bodies " + scenarios +
                        "/bodies/prop_and_drone.yaml --vmc-subject S3");
  if (dump.empty()) return;
  const std::vector<std::string> names = {"S1", "S2", "S3", "S4"};
  const SubjectJoints ran = ReadSubjectJoints(dir_ + "/run", names),
                      solved = ReadSubjectJoints(dir_ + "/live", names);
  std::map<std::string, int> solved_frames =
      ExpectSolvedAsRan(solved, ran, std::numeric_limits<int64_t>::max());
  for (const std::string& name : names) EXPECT_GT(solved_frames[name], 200) << name;
  const SeveralStreamed streamed = ReadSeveralStreamed(dump);
  ExpectStreamedAsSolved(streamed.subjects, solved);
  // /mocap/v1/joints carries the subject VMC carries: --vmc-subject S3.
  for (const auto& [frame, root_x] : streamed.vmc_root_x) {
    const auto it = solved.find({"S3", frame});
    ASSERT_NE(it, solved.end()) << "/mocap/v1/joints of frame " << frame
                                << ", where S3 was not solved";
    EXPECT_NEAR(root_x, it->second[0], 5e-7 + 1e-7 * std::abs(root_x)) << frame;
  }
  EXPECT_EQ(static_cast<int>(streamed.vmc_root_x.size()), solved_frames["S3"]);
  // A subject that is not in the file is named.
  const Result unknown = Mocap(
      "live --replay " + dir_ + "/run/blobs.bin --calib " + dir_ +
      "/run/calibration.yaml --subjects " + dir_ +
      "/run/subjects.yaml --vmc-subject S9 --osc off --control-port 0 --out " + dir_ + "/bad");
  EXPECT_EQ(unknown.status, 2) << unknown.output;
  EXPECT_NE(unknown.output.find("--vmc-subject: no subject 'S9' (the subjects: S1, S2, S3, S4)"),
            std::string::npos)
      << unknown.output;
  EXPECT_EQ(streamed.bodies.at("box"), 450);
  EXPECT_EQ(streamed.bodies.at("drone"), 450);
  // The bodies' poses: the live rig's rigid_bodies.csv is the run's.
  EXPECT_EQ(ReadAll(dir_ + "/live/rigid_bodies.csv"), ReadAll(dir_ + "/run/rigid_bodies.csv"));
  const nlohmann::json m = ReadJson(dir_ + "/live/live_metrics.json");
  for (const std::string& name : names)
    EXPECT_TRUE(m["subjects"][name]["measured"].get<bool>()) << m.dump();
}

// Four subjects and two bodies filmed by the twin's twelve cameras, served through Aravis's fake
// GigE Vision cameras (which render the frames as they serve them) over the real protocol:
// `mocap live` labels and solves every subject, tracks both bodies and streams them all, and
// oscdump reads back what it solved. The run on the same rendered frames, in process, is the
// reference: the same joints up to the first frame set lost on loopback (mostly none).
TEST_F(LiveCli, FourSubjectsAndTwoBodiesThroughTwelveFakeCamerasAreSolvedAndStreamed) {
  if (std::system("command -v oscdump > /dev/null") != 0)
    GTEST_SKIP() << "oscdump not installed (liblo-tools)";
  std::string why;
  ASSERT_TRUE(capture::AddLoopbackAddresses(12, &why)) << why;
  const std::string scenario = sim::RepoRoot() + "/scenarios/four_subjects.yaml";
  const std::string frames =
      "330";  // each subject measured after 0.75 s of the start pose, then the first steps
  const Result run =
      Mocap("run " + scenario + " --observation rendered --calibration truth --frames " + frames +
            " --out " + dir_ + "/run");
  // Exit 3: a threshold of the whole capture missed over this part of it (the files are written).
  ASSERT_TRUE(run.status == 0 || run.status == 3) << run.output;
  // On rendered frames the run meets the targets: every subject labeled, no swap.
  const nlohmann::json ran_metrics = ReadJson(dir_ + "/run/metrics.json");
  for (const auto& [name, subject] : ran_metrics["subjects"].items()) {
    EXPECT_GE(subject["labeling"]["accuracy"].get<double>(), 0.999) << name;
    EXPECT_EQ(subject["labeling"]["swaps"], 0) << name;
  }
  EXPECT_EQ(ran_metrics["labeling"]["cross_subject_swaps"], 0);
  for (const auto& [name, body] : ran_metrics["rigid_bodies"].items())
    EXPECT_GE(body["tracked_share"].get<double>(), 0.995) << name;
  const std::string rig = dir_ + "/rig.yaml";
  Background fake = FakeCameras(
      scenario + " --serve-fps 30 --rig-out " + rig + " --frames " + frames, dir_ + "/fake.log");
  ASSERT_TRUE(fake.WaitForFile(rig, 120)) << ReadAll(dir_ + "/fake.log");
  const std::string dump = dir_ + "/oscdump.txt";
  Background oscdump("oscdump -L 39539", dump);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // it binds its port
  const Result live =
      Mocap("live --rig " + rig + " --calib " + dir_ + "/run/calibration.yaml --subjects " + dir_ +
            "/run/subjects.yaml --bodies " + sim::RepoRoot() +
            "/scenarios/bodies/prop_and_drone.yaml --frames " + frames +
            " --osc 127.0.0.1:39539 --control-port 0 --out " + dir_ + "/live");
  ASSERT_EQ(live.status, 0) << live.output;
  EXPECT_EQ(fake.Wait(), 0) << ReadAll(dir_ + "/fake.log");
  std::this_thread::sleep_for(
      std::chrono::milliseconds(500));  // it holds bundles until their timetag
  const nlohmann::json m = ReadJson(dir_ + "/live/live_metrics.json");
  const std::vector<std::string> names = {"S1", "S2", "S3", "S4"};
  for (const std::string& name : names)
    EXPECT_TRUE(m["subjects"][name]["measured"].get<bool>()) << m.dump();
  // The frame sets that came whole; the first one lost ends the frame-for-frame comparison.
  const std::map<int64_t, std::string> sets = RowsByFrame(dir_ + "/live/markers.csv");
  int64_t last_whole = -1;
  while (sets.count(last_whole + 1)) ++last_whole;
  if (m["source"]["incomplete_sets"].get<int64_t>() > 0) {
    std::printf("note: %lld frame sets lost on loopback; compared up to frame %lld\n",
                static_cast<long long>(m["source"]["incomplete_sets"].get<int64_t>()),
                static_cast<long long>(last_whole));
  }
  const SubjectJoints ran = ReadSubjectJoints(dir_ + "/run", names),
                      solved = ReadSubjectJoints(dir_ + "/live", names);
  const std::map<std::string, int> solved_frames = ExpectSolvedAsRan(solved, ran, last_whole);
  for (const std::string& name : names)
    EXPECT_GT(solved_frames.count(name) ? solved_frames.at(name) : 0, 100) << name;
  const SeveralStreamed streamed = ReadSeveralStreamed(dump);
  ExpectStreamedAsSolved(streamed.subjects, solved);
  // Every frame set brings a pose of each body (tracked, predicted or lost: the state says which).
  const int64_t sets_solved = m["frames"].get<int64_t>();
  for (const char* body : {"box", "drone"}) {
    EXPECT_EQ(streamed.bodies.count(body) ? streamed.bodies.at(body) : 0, sets_solved) << body;
  }
  // With every set whole, both bodies are tracked as the run tracked them.
  if (last_whole + 1 == std::stoll(frames)) {
    EXPECT_EQ(ReadAll(dir_ + "/live/rigid_bodies.csv"), ReadAll(dir_ + "/run/rigid_bodies.csv"));
  }
}

// A live session on the fake cameras, its command port under garbage: every hostile packet is
// refused and counted, a ping is still answered, and the session records every frame set.
TEST_F(LiveCli, HostilePacketsOnTheCommandPortAreRefusedWhileTheRigRuns) {
  std::string why;
  ASSERT_TRUE(capture::AddLoopbackAddresses(6, &why)) << why;
  const std::string rig = dir_ + "/rig.yaml";
  const int frames = 150;
  Background fake =
      FakeCameras(kDefault + " --recording " + Frames() + " --serve-fps 30 --rig-out " + rig +
                      " --frames " + std::to_string(frames),
                  dir_ + "/fake.log");
  ASSERT_TRUE(fake.WaitForFile(rig, 120)) << ReadAll(dir_ + "/fake.log");
  Background live(Bin() + " live --rig " + rig + " --calib " + Calib() + " --frames " +
                      std::to_string(frames) + " --control-port 39570 --osc off --out " + dir_ +
                      "/live",
                  dir_ + "/live.log");
  ASSERT_TRUE(live.WaitForFile(dir_ + "/live/markers.csv", 60)) << ReadAll(dir_ + "/live.log");
  const int sock = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(sock, 0);
  timeval timeout{2, 0};
  setsockopt(sock, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(39570);
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  auto send = [&](const std::string& bytes) {
    sendto(sock, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  };
  std::mt19937 rng(7);
  int hostile = 0;
  // In bursts the server's socket holds between two polls (one a frame), so that none is
  // dropped by the kernel before the server sees it.
  for (int k = 0; k < 200; ++k, ++hostile) {
    std::string junk(1 + rng() % 2000, '\0');
    for (char& c : junk) c = static_cast<char>(rng());
    send(junk);
    if (k % 10 == 9) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  send(std::string("/mocap/v1/ping\0\0", 16) +
       std::string(",i\0\0", 4));  // wrong: no argument for i
  ++hostile;
  send(std::string("/mocap/v1/record\0\0\0\0", 20) + std::string(",s\0\0", 4) +
       std::string("on\0\0", 4));  // wrong type
  ++hostile;
  send(std::string(65000, '/'));
  ++hostile;
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  // A good ping: "/mocap/v1/ping" with no arguments; the pong comes back to this socket.
  send(std::string("/mocap/v1/ping\0\0", 16) + std::string(",\0\0\0", 4));
  char reply[512];
  const ssize_t got = recv(sock, reply, sizeof reply, 0);
  close(sock);
  ASSERT_GT(got, 0) << "no pong";
  EXPECT_EQ(std::string(reply, std::min<ssize_t>(got, 14)), "/mocap/v1/pong");
  EXPECT_EQ(live.Wait(), 0) << ReadAll(dir_ + "/live.log");
  const nlohmann::json m = ReadJson(dir_ + "/live/live_metrics.json");
  EXPECT_GE(m["control"]["rejected"].get<int64_t>(), hostile) << m.dump(2);
  EXPECT_EQ(m["control"]["accepted"].get<int64_t>(), 1) << "only the good ping: " << m.dump(2);
  EXPECT_EQ(m["frames"], frames);
  EXPECT_EQ(m["source"]["incomplete_sets"], 0) << m.dump(2);
  // Each camera's detection thresholds, set from its own frames (the default sensor's).
  ASSERT_FALSE(m["source"]["detection"]["cameras"].empty()) << m.dump(2);
  for (const auto& c : m["source"]["detection"]["cameras"]) {
    EXPECT_TRUE(c["estimated"].get<bool>()) << c.dump();
    EXPECT_EQ(c["seed_threshold"], 40) << c.dump();
  }
}

}  // namespace
}  // namespace mocap
