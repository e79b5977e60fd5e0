// End-to-end tests of the live rig, run as a user would run it: `mocap fake-cameras` serves the
// twin's frames through Aravis's fake GigE Vision cameras (one per loopback address, inside a
// network namespace this test makes), and `mocap run --cameras` films them with AravisSource
// over the real protocol, then is compared with the in-process SimSource run.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "capture/private_network_test_support.h"
#include "sim/test_support.h"

namespace mocap {
namespace {

struct Result {
  int status = -1;
  std::string output;  // stdout + stderr
};

std::string Bin() {
  const char* bin = std::getenv("MOCAP_BIN");
  return std::string(bin ? bin : "build/bin") + "/mocap";
}

Result Mocap(const std::string& args) {
  const std::string cmd = Bin() + " " + args + " 2>&1 < /dev/null";
  Result r;
  FILE* p = popen(cmd.c_str(), "r");
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(p);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string ReadAll(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

nlohmann::json ReadJson(const std::string& path) { return nlohmann::json::parse(ReadAll(path)); }

// `mocap fake-cameras` in the background, its output in `log`.
class FakeCameras {
 public:
  FakeCameras(const std::string& args, const std::string& log) {
    pid_ = fork();
    if (pid_ == 0) {
      const std::string cmd = "exec " + Bin() + " fake-cameras " + args + " > " + log + " 2>&1 < /dev/null";
      execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
  }
  ~FakeCameras() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      Wait();
    }
  }
  // Waits for the rig file it writes once its cameras listen; false when it exits first.
  bool WaitForRigFile(const std::string& path, double timeout_s) {
    const auto t0 = std::chrono::steady_clock::now();
    while (!std::filesystem::exists(path)) {
      int status;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return false;
      }
      if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > timeout_s) return false;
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

const std::string kDefault = sim::RepoRoot() + "/scenarios/default.yaml";
constexpr int kFrames = 300;  // the start pose and the first steps: the subject is measured

class LiveRigCli : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string why;
    if (!capture::EnterPrivateNetwork(6, &why)) GTEST_SKIP() << why;
    dir_ = testing::TempDir() + "/live_cli_" + testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  // The in-process SimSource run the camera runs are compared with (made once).
  static const std::string& ReferenceRun() {
    static const std::string dir = [] {
      const std::string d = testing::TempDir() + "/live_cli_reference";
      const Result r = Mocap("run " + kDefault + " --frames " + std::to_string(kFrames) + " --calibration truth --out " + d);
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
  FakeCameras fake(kDefault + " --rig-out " + rig + " --frames " + std::to_string(kFrames), dir_ + "/fake.log");
  ASSERT_TRUE(fake.WaitForRigFile(rig, 120)) << ReadAll(dir_ + "/fake.log");
  const Result r = Mocap("run " + kDefault + " --cameras " + rig + " --frames " + std::to_string(kFrames) +
                         " --calibration truth --out " + dir_ + "/live");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(fake.Wait(), 0) << ReadAll(dir_ + "/fake.log");
  const nlohmann::json live = ReadJson(dir_ + "/live/metrics.json");
  const nlohmann::json ref = ReadJson(ReferenceRun() + "/metrics.json");
  const nlohmann::json& capture = live["capture"];
  // Every frame set is accounted for: handed on, or skipped (a buffer lost on the way).
  EXPECT_EQ(capture["sets"].get<int64_t>() + capture["skipped_frames"].get<int64_t>(), kFrames) << capture.dump();
  int64_t bad_buffers = 0;
  for (const auto& c : capture["cameras"]) bad_buffers += c["bad_buffers"].get<int64_t>();
  EXPECT_LE(capture["skipped_frames"].get<int64_t>(), bad_buffers) << "sets lost without a lost buffer: " << capture.dump();
  const auto live_rows = RowsByFrame(dir_ + "/live/markers.csv"), ref_rows = RowsByFrame(ReferenceRun() + "/markers.csv");
  if (capture["skipped_frames"].get<int64_t>() == 0) {
    // The same images, so the same detections, labels and joints, to the last digit.
    for (const char* block : {"marker3d", "labeling", "gaps", "joints"}) EXPECT_EQ(live[block], ref[block]) << block;
    EXPECT_EQ(ReadAll(dir_ + "/live/markers.csv"), ReadAll(ReferenceRun() + "/markers.csv"));
    EXPECT_EQ(ReadAll(dir_ + "/live/joints.csv"), ReadAll(ReferenceRun() + "/joints.csv"));
  } else {
    // What packet timing explains: identical up to the first lost set, the same labels after.
    std::printf("note: %lld frame sets lost on loopback\n", static_cast<long long>(capture["skipped_frames"].get<int64_t>()));
    for (const auto& [frame, row] : live_rows) {
      if (!ref_rows.count(frame) || row.find(",missing,") != std::string::npos) break;
      EXPECT_EQ(row, ref_rows.at(frame)) << "frame " << frame;
    }
    EXPECT_EQ(live["labeling"]["accuracy"], ref["labeling"]["accuracy"]);
  }
}

TEST_F(LiveRigCli, ACameraPulledMidRunIsFlaggedTheOthersGoOnAndItIsTakenBack) {
  const std::string rig = dir_ + "/rig.yaml";
  // cam2 vanishes from the network 0.4 s into the capture for 0.4 s (105 frames: 3.5 s at 30 fps).
  FakeCameras fake(kDefault + " --rig-out " + rig + " --frames " + std::to_string(kFrames) + " --outage 2:0.4:0.4",
                   dir_ + "/fake.log");
  ASSERT_TRUE(fake.WaitForRigFile(rig, 120)) << ReadAll(dir_ + "/fake.log");
  const Result r = Mocap("run " + kDefault + " --cameras " + rig + " --frames " + std::to_string(kFrames) +
                         " --calibration truth --out " + dir_ + "/live");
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
    for (int k = 0; k < 6; ++k) out << "  - {name: cam" << k << ", address: 127.0.0." << (k == 3 ? 99 : k + 2) << "}\n";
  }
  // Nothing serves in this namespace; the error lists every camera that did not answer.
  const Result r = Mocap("run " + kDefault + " --cameras " + rig + " --frames 10 --calibration truth --out " + dir_ + "/live");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(rig), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("cam3 at 127.0.0.99"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("internal check"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace mocap
