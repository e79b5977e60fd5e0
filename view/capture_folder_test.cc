// The viewer's document of a folder: a run-like folder written with the project's own writers
// (random markers, a ring rig, the figure's centres, the twin's truth) read back as the page
// will read it; folders that are not captures refused by name.
#include "view/capture_folder.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "core/error.h"
#include "core/random_draws.h"
#include "io/calibration_file.h"
#include "io/markers_csv.h"
#include "sim/studio.h"

namespace mocap::view {
namespace {

namespace fs = std::filesystem;

std::string FreshDir(const std::string& name) {
  const std::string dir = testing::TempDir() + "/view_" + name + "_" + std::to_string(::getpid());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Random markers round the volume: measured, filled and missing, a few cameras each.
io::MarkerRecording RandomRecording(std::mt19937* rng, int frames, int labels) {
  io::MarkerRecording r;
  r.rate_hz = 262;
  r.first_frame = std::uniform_int_distribution<int>(0, 500)(*rng);
  for (int k = 0; k < labels; ++k) r.labels.push_back("M" + std::to_string(k));
  std::uniform_real_distribution<double> pos(-1.0, 1.0);
  std::uniform_int_distribution<int> state(0, 5);
  for (int f = 0; f < frames; ++f) {
    io::MarkerRecordingFrame frame;
    for (int k = 0; k < labels; ++k) {
      io::MarkerSample s;
      const int draw = state(*rng);
      s.state = draw == 0   ? io::MarkerSampleState::kMissing
                : draw == 1 ? io::MarkerSampleState::kFilled
                            : io::MarkerSampleState::kMeasured;
      if (s.state != io::MarkerSampleState::kMissing)
        s.position_m =
            Draw3(pos, *rng).cwiseProduct(Eigen::Vector3d(1, 1, 0.8)) + Eigen::Vector3d(0, 0, 1);
      if (s.state == io::MarkerSampleState::kMeasured) {
        s.cameras = {0, 2, 3};
        s.camera_count = 3;
        s.residual_mm = 0.2;
      }
      frame.markers.push_back(s);
    }
    r.frames.push_back(frame);
  }
  return r;
}

TEST(CaptureFolder, ARunFolderReadsAsThePageWillShowIt) {
  std::mt19937 rng(20261222);
  const std::string dir = FreshDir("run");
  const io::MarkerRecording rec = RandomRecording(&rng, 40, 7);
  io::WriteMarkersCsv(rec, dir + "/markers.csv");
  io::MarkerRecording truth = rec;
  for (auto& frame : truth.frames) {
    for (auto& m : frame.markers) {
      m.state = io::MarkerSampleState::kMeasured;
      m.position_m += Eigen::Vector3d(0.001, 0, 0);
    }
  }
  io::WriteMarkersCsv(truth, dir + "/truth_markers.csv", false);
  recon::Rig rig = sim::MakeRingRig({});
  rig.fps = rec.rate_hz;
  io::WriteCalibration(rig, dir + "/calibration.yaml");
  std::ofstream(dir + "/metrics.json") << R"({"frames": 40, "labeling": {"accuracy": 0.5}})";
  std::ofstream(dir + "/visibility.png") << "png";
  // The figure posed in every other frame.
  const nlohmann::json tree = FigureTreeJson();
  {
    std::ofstream c(dir + "/joint_centres.csv");
    c << "frame";
    for (const auto& s : tree["segments"])
      c << "," << s.get<std::string>() << "_x," << s.get<std::string>() << "_y,"
        << s.get<std::string>() << "_z";
    c << "\n";
    for (size_t i = 0; i < rec.frames.size(); i += 2) {
      c << rec.FrameId(i);
      for (size_t s = 0; s < tree["segments"].size(); ++s)
        c << "," << 0.1 * s << "," << 0.01 * i << ",1.5";
      c << "\n";
    }
  }

  const CaptureFolder f = LoadCaptureFolder(dir);
  const nlohmann::json& d = f.document;
  EXPECT_EQ(d["kind"], "run");
  EXPECT_EQ(d["frameCount"], rec.frames.size());
  EXPECT_EQ(d["firstFrame"], rec.first_frame);
  EXPECT_EQ(d["fps"], 262);
  EXPECT_EQ(d["labels"], rec.labels);
  const size_t n = rec.labels.size();
  for (size_t i = 0; i < rec.frames.size(); ++i) {
    for (size_t k = 0; k < n; ++k) {
      const io::MarkerSample& s = rec.frames[i].markers[k];
      const nlohmann::json& state = d["markers"]["states"][i * n + k];
      EXPECT_EQ(state, static_cast<int>(s.state));
      for (int axis = 0; axis < 3; ++axis) {
        const nlohmann::json& p = d["markers"]["positions"][3 * (i * n + k) + axis];
        const nlohmann::json& t = d["truth"]["positions"][3 * (i * n + k) + axis];
        if (s.state == io::MarkerSampleState::kMissing) {
          EXPECT_TRUE(p.is_null());
        } else {
          EXPECT_NEAR(p.get<double>(), s.position_m[axis], 1e-6);
          EXPECT_NEAR(t.get<double>(), truth.frames[i].markers[k].position_m[axis], 1e-6);
        }
      }
    }
  }
  ASSERT_EQ(d["cameras"].size(), rig.cameras.size());
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const Eigen::Vector3d centre = rig.cameras[c].CenterInWorld();
    for (int axis = 0; axis < 3; ++axis)
      EXPECT_NEAR(d["cameras"][c]["centre"][axis].get<double>(), centre[axis], 1e-9);
    // The frustum's corner rays leave the centre through the image's corners.
    const auto& corner = d["cameras"][c]["corners"][2];
    const Eigen::Vector3d through = centre + Eigen::Vector3d(corner[0], corner[1], corner[2]);
    const Eigen::Vector2d pixel = *rig.cameras[c].Project(through);
    EXPECT_NEAR(pixel.x(), rig.cameras[c].intrinsics.width - 0.5, 1e-6);
    EXPECT_NEAR(pixel.y(), rig.cameras[c].intrinsics.height - 0.5, 1e-6);
  }
  EXPECT_EQ(d["camerasFrom"], "calibration.yaml");
  EXPECT_EQ(d["metrics"]["labeling"]["accuracy"], 0.5);
  EXPECT_EQ(d["pictures"], nlohmann::json::array({"visibility.png"}));
  // Centres in posed frames, nulls between; every parent a segment before its child.
  const size_t segments = d["figure"]["segments"].size();
  ASSERT_EQ(segments, tree["segments"].size());
  for (size_t s = 0; s < segments; ++s)
    EXPECT_LT(d["figure"]["parents"][s].get<int>(), static_cast<int>(s));
  EXPECT_NEAR(d["figure"]["centres"][3 * (2 * segments + 1) + 1].get<double>(), 0.02, 1e-9);
  EXPECT_TRUE(d["figure"]["centres"][3 * segments].is_null());

  // The camera panel: every marker projected inside the image is listed where it projects.
  for (size_t i = 0; i < rec.frames.size(); i += 7) {
    const nlohmann::json view = CameraView(f, 2, rec.FrameId(i));
    for (const auto& m : view["markers"]) {
      const size_t k =
          std::find(rec.labels.begin(), rec.labels.end(), m["label"].get<std::string>()) -
          rec.labels.begin();
      ASSERT_LT(k, n);
      const Eigen::Vector2d pixel = *rig.cameras[2].Project(rec.frames[i].markers[k].position_m);
      EXPECT_NEAR(m["u"].get<double>(), pixel.x(), 1e-4);  // markers.csv holds 10 digits
      EXPECT_EQ(m["seen"], rec.frames[i].markers[k].state == io::MarkerSampleState::kMeasured);
    }
  }
  EXPECT_THROW(CameraView(f, 6, rec.first_frame), InputError);
  EXPECT_THROW(CameraView(f, 0, rec.first_frame - 1), InputError);
}

// The message a folder is refused with; empty when it was read.
std::string Refusal(const std::string& dir) {
  try {
    LoadCaptureFolder(dir);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CaptureFolder, AFolderThatIsNoCaptureIsRefusedByName) {
  const std::string dir = FreshDir("empty");
  std::ofstream(dir + "/notes.txt") << "hello";
  EXPECT_NE(Refusal(dir).find("not a run, a live recording or a solve folder"), std::string::npos)
      << Refusal(dir);
  EXPECT_NE(Refusal(dir + "/nowhere").find("not a folder"), std::string::npos);
  // A markers.csv with nothing that gives its rate; then one that is not a markers.csv.
  std::ofstream(dir + "/markers.csv") << "frame,marker,x_m,y_m,z_m,state,residual_mm,cameras\n";
  EXPECT_NE(Refusal(dir).find("no frame rate"), std::string::npos) << Refusal(dir);
  recon::Rig rig = sim::MakeRingRig({});
  io::WriteCalibration(rig, dir + "/calibration.yaml");
  std::ofstream(dir + "/markers.csv")
      << "frame,marker,x_m,y_m,z_m,state,residual_mm,cameras\n0,A,1,2,x,measured,0,2\n";
  EXPECT_NE(Refusal(dir).find("markers.csv:2"), std::string::npos) << Refusal(dir);
}

}  // namespace
}  // namespace mocap::view
