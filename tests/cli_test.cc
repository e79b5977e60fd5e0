// End-to-end tests of the `mocap` command line, run as a user would run it.

#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "capture/frame_file.h"
#include "sim/test_support.h"

namespace mocap {
namespace {

struct Result {
  int status = -1;
  std::string output;  // stdout + stderr
};

Result Mocap(const std::string& args) {
  const char* bin = std::getenv("MOCAP_BIN");
  const std::string cmd = std::string(bin ? bin : "build/bin") + "/mocap " + args + " 2>&1 < /dev/null";
  Result r;
  FILE* p = popen(cmd.c_str(), "r");
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(p);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

const std::string kDefault = sim::RepoRoot() + "/scenarios/default.yaml";

TEST(Cli, InfoPrintsTheModel) {
  const Result r = Mocap("info --scenario " + kDefault);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("15 links, nv = 34 DOF"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("27 markers"), std::string::npos);
  EXPECT_NE(r.output.find("cam5"), std::string::npos);
}

// EGL and OSMesa (separate processes: MuJoCo takes one GL per process) give the same frames.
TEST(Cli, EglAndOsmesaFramesAgree) {
  const std::string dir = testing::TempDir() + "/gl_compare";
  const Result egl = Mocap("simulate " + kDefault + " --out " + dir + "/egl --gl egl --frames 8");
  ASSERT_EQ(egl.status, 0) << egl.output;
  const Result osm = Mocap("simulate " + kDefault + " --out " + dir + "/osmesa --gl osmesa --frames 8");
  ASSERT_EQ(osm.status, 0) << osm.output;
  EXPECT_NE(osm.output.find("OSMesa"), std::string::npos) << osm.output;
  EXPECT_NE(egl.output.find("EGL"), std::string::npos) << egl.output;
  capture::FileSource a(dir + "/egl/frames.bin"), b(dir + "/osmesa/frames.bin");
  int sets = 0;
  int64_t differing = 0, pixels = 0;
  while (auto sa = a.Next()) {
    auto sb = b.Next();
    ASSERT_TRUE(sb);
    for (size_t c = 0; c < sa->frames.size(); ++c) {
      const auto& pa = sa->frames[c].image.pixels;
      const auto& pb = sb->frames[c].image.pixels;
      for (size_t i = 0; i < pa.size(); ++i) differing += pa[i] != pb[i];
      pixels += pa.size();
    }
    ++sets;
  }
  EXPECT_EQ(sets, 8);
  EXPECT_EQ(differing, 0) << "of " << pixels << " pixels";
}

TEST(Cli, RunWritesMetricsAndSummary) {
  const std::string dir = testing::TempDir() + "/run_default";
  const Result r = Mocap("run " + kDefault + " --out " + dir + " --frames 30");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("timing.render_fps"), std::string::npos);
  std::ifstream f(dir + "/metrics.json");
  const nlohmann::json m = nlohmann::json::parse(f);
  EXPECT_EQ(m["frames"], 30);
  EXPECT_EQ(m["cameras"], 6);
  EXPECT_EQ(m["markers"], 27);
  EXPECT_GT(m["timing"]["render_fps"].get<double>(), 0);
}

TEST(Cli, BadInputIsOneLineAndNonZeroFast) {
  const std::string dir = testing::TempDir();
  std::ofstream(dir + "/typo.yaml") << "name: t\nsubject: {}\nmotion:\n  - {type: walk, sped: 1}\n";
  const auto t0 = std::chrono::steady_clock::now();
  Result r = Mocap("run " + dir + "/typo.yaml --out " + dir + "/typo_out");
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(1));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("typo.yaml:4: motion[0].sped: unknown key"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;

  r = Mocap("run /nonexistent/s.yaml --out " + dir + "/x");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("/nonexistent/s.yaml: cannot open"), std::string::npos) << r.output;

  // A broken model file and a broken BVH clip.
  std::filesystem::create_directories(dir + "/badmodels");
  std::filesystem::copy_file(sim::RepoRoot() + "/models/studio.xml", dir + "/badmodels/studio.xml",
                             std::filesystem::copy_options::overwrite_existing);
  std::ofstream(dir + "/badmodels/humanoid.xml") << "<mujoco><default/><worldbody><body name=\"pelvis\"><geom size=\"1\" type=\"nope\"/></body></worldbody></mujoco>";
  std::ofstream(dir + "/badmodel.yaml") << "name: t\nsubject: {models_dir: badmodels, marker_set: "
                                        << sim::RepoRoot() << "/models/markers.yaml}\nmotion: [{type: walk}]\n";
  r = Mocap("run " + dir + "/badmodel.yaml --out " + dir + "/y");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("humanoid.xml"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;

  std::ofstream(dir + "/broken.bvh") << "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n";
  std::ofstream(dir + "/badbvh.yaml") << "name: t\nsubject: {models_dir: " << sim::RepoRoot()
                                      << "/models, marker_set: " << sim::RepoRoot()
                                      << "/models/markers.yaml}\nmotion: [{type: bvh, file: broken.bvh}]\n";
  r = Mocap("run " + dir + "/badbvh.yaml --out " + dir + "/z");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("broken.bvh:"), std::string::npos) << r.output;

  r = Mocap("simulate");
  EXPECT_EQ(r.status, 2);
}

}  // namespace
}  // namespace mocap

namespace mocap {
namespace {

// Ctrl-C stops a run cleanly: a non-zero exit, and what it wrote is valid (metrics for the frames
// done, CSVs with whole rows for exactly those frames).
TEST(Cli, InterruptedRunKeepsValidOutput) {
  const std::string dir = testing::TempDir() + "/interrupted";
  std::filesystem::remove_all(dir);
  const char* bin = std::getenv("MOCAP_BIN");
  const std::string cmd = "timeout --preserve-status -s INT 3 " + std::string(bin ? bin : "build/bin") +
                          "/mocap run " + sim::RepoRoot() + "/scenarios/default.yaml --out " + dir +
                          " > /dev/null 2>&1 < /dev/null";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  std::ifstream f(dir + "/metrics.json");
  const nlohmann::json m = nlohmann::json::parse(f);
  EXPECT_TRUE(m["interrupted"].get<bool>());
  const int64_t frames = m["frames"].get<int64_t>();
  EXPECT_GT(frames, 0);
  EXPECT_LT(frames, 787);
  std::ifstream qpos(dir + "/truth_qpos.csv");
  std::string line;
  int64_t rows = -1;  // header
  size_t columns = 0;
  while (std::getline(qpos, line)) {
    const size_t c = std::count(line.begin(), line.end(), ',');
    if (rows >= 0) {
      EXPECT_EQ(c, columns) << "a partial row";
    }
    columns = c;
    ++rows;
  }
  EXPECT_EQ(rows, frames);
}

}  // namespace
}  // namespace mocap
