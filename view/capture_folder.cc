#include "view/capture_folder.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/marker_set.h"
#include "core/number_text.h"
#include "figure_io/joints_csv.h"
#include "ik/figure.h"
#include "io/blob_file.h"
#include "io/calibration_file.h"
#include "io/marker_file.h"
#include "io/markers_csv.h"

namespace mocap::view {
namespace {

namespace fs = std::filesystem;

// Micrometres: the page's positions to far better than the 0.1 mm a test holds them to, in
// about half the text of full precision.
nlohmann::json ReadJsonIfThere(const std::string& path) {
  if (!fs::exists(path)) return nullptr;
  std::ifstream in(path);
  nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded()) throw InputError(path + ": not valid JSON");
  return j;
}

// The folder's kind by the file only that kind writes.
std::string KindOf(const std::string& dir) {
  if (fs::exists(dir + "/live_metrics.json")) return "live";
  if (fs::exists(dir + "/solve.json")) return "solve";
  return "run";
}

// The cameras: the tracker's calibration, else the twin's true one.
void ReadRig(CaptureFolder* f) {
  for (const char* name : {"calibration.yaml", "calibration_true.yaml"}) {
    const std::string path = f->dir + "/" + name;
    if (!fs::exists(path)) continue;
    f->rig = io::ReadCalibration(path);
    f->rig_file = name;
    return;
  }
}

// markers.csv holds no rate: the calibration's (the rig's frame rate), else the metrics'.
double CsvRate(const CaptureFolder& f, const nlohmann::json& metrics) {
  if (f.rig) return f.rig->fps;
  if (metrics.is_object() && metrics.contains("fps") && metrics["fps"].is_number())
    return metrics["fps"].get<double>();
  return 0;
}

void ReadMarkers(CaptureFolder* f, const nlohmann::json& metrics) {
  const std::string csv = f->dir + "/markers.csv";
  if (fs::exists(csv) && CsvRate(*f, metrics) > 0) {
    f->markers = io::ReadMarkersCsv(csv, CsvRate(*f, metrics));
    return;
  }
  for (const char* name : {"markers.c3d", "markers.trc"}) {
    if (fs::exists(f->dir + "/" + name)) {
      f->markers = io::ReadMarkerFile(f->dir + "/" + name);
      return;
    }
  }
  if (fs::exists(csv))
    throw InputError(csv +
                     ": no frame rate for it (no calibration.yaml beside it, and no markers.c3d)");
  throw InputError(f->dir +
                   ": not a run, a live recording or a solve folder (no markers.csv, markers.c3d "
                   "or markers.trc in it)");
}

// Flat x, y, z per frame and label (null where there is no position) and the state per sample
// (0 missing, 1 measured, 2 filled: io::MarkerSampleState).
void AddTrack(const io::MarkerRecording& rec, const io::MarkerRecording& layout,
              nlohmann::json* positions, nlohmann::json* states) {
  *positions = nlohmann::json::array();
  if (states) *states = nlohmann::json::array();
  std::vector<int> column(layout.labels.size(), -1);
  for (size_t k = 0; k < layout.labels.size(); ++k) {
    const auto it = std::find(rec.labels.begin(), rec.labels.end(), layout.labels[k]);
    if (it != rec.labels.end()) column[k] = static_cast<int>(it - rec.labels.begin());
  }
  for (size_t i = 0; i < layout.frames.size(); ++i) {
    const int64_t index = layout.FrameId(i) - rec.first_frame;
    const bool have = index >= 0 && index < static_cast<int64_t>(rec.frames.size());
    for (size_t k = 0; k < layout.labels.size(); ++k) {
      const io::MarkerSample* s =
          have && column[k] >= 0
              ? &rec.frames[static_cast<size_t>(index)].markers[static_cast<size_t>(column[k])]
              : nullptr;
      const bool missing = !s || s->state == io::MarkerSampleState::kMissing;
      for (int axis = 0; axis < 3; ++axis)
        positions->push_back(missing ? nlohmann::json(nullptr)
                                     : nlohmann::json(RoundedToMicrometre(s->position_m[axis])));
      if (states) states->push_back(s ? static_cast<int>(s->state) : 0);
    }
  }
}

// joint_centres.csv on the markers' frames: the segments, each one's parent, and the centres per
// frame (null in frames without a figure).
nlohmann::json FigureJson(const CaptureFolder& f) {
  const std::string path = f.dir + "/joint_centres.csv";
  if (!fs::exists(path)) return nullptr;
  const figure_io::JointCentresTrack track = figure_io::ReadJointCentresCsv(path);
  const nlohmann::json tree = FigureTreeJson();
  nlohmann::json parents = nlohmann::json::array();
  for (const std::string& s : track.segments) {
    int parent = -1;
    const auto& names = tree["segments"];
    for (size_t i = 0; i < names.size(); ++i) {
      if (names[i] != s) continue;
      const int p = tree["parents"][i].get<int>();
      if (p >= 0) {
        const auto it = std::find(track.segments.begin(), track.segments.end(),
                                  names[static_cast<size_t>(p)].get<std::string>());
        if (it != track.segments.end()) parent = static_cast<int>(it - track.segments.begin());
      }
    }
    parents.push_back(parent);
  }
  nlohmann::json centres = nlohmann::json::array();
  size_t row = 0;
  for (size_t i = 0; i < f.markers.frames.size(); ++i) {
    const int64_t id = f.markers.FrameId(i);
    while (row < track.frames.size() && track.frames[row] < id) ++row;
    const bool posed = row < track.frames.size() && track.frames[row] == id;
    for (size_t s = 0; s < track.segments.size(); ++s) {
      for (int axis = 0; axis < 3; ++axis) {
        centres.push_back(posed ? nlohmann::json(RoundedToMicrometre(track.centres[row][s][axis]))
                                : nlohmann::json(nullptr));
      }
    }
  }
  return {{"segments", track.segments}, {"parents", parents}, {"centres", centres}};
}

void ReadBlobs(CaptureFolder* f) {
  const std::string path = f->dir + "/blobs.bin";
  if (!fs::exists(path)) return;
  io::BlobFileReader reader(path);
  while (std::optional<recon::ObservationFrame> set = reader.Next())
    f->blobs.push_back(std::move(*set));
  if (!reader.error().empty()) throw InputError(path + ": " + reader.error());
}

std::vector<std::string> Pictures(const std::string& dir) {
  std::vector<std::string> names;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file() && e.path().extension() == ".png")
      names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace

nlohmann::json FigureTreeJson() {
  const ik::Figure figure = ik::Figure::Reference(MarkerSet{});
  nlohmann::json names = nlohmann::json::array(), parents = nlohmann::json::array();
  for (const ik::Segment& s : figure.segments) {
    names.push_back(s.name);
    parents.push_back(s.parent);
  }
  return {{"segments", names}, {"parents", parents}};
}

nlohmann::json CamerasJson(const recon::Rig& rig) {
  nlohmann::json cameras = nlohmann::json::array();
  for (const recon::RigCamera& c : rig.cameras) {
    const Eigen::Matrix3d world_from_cam = c.cam_from_world.rotation.conjugate().toRotationMatrix();
    const Eigen::Vector3d centre = c.CenterInWorld();
    nlohmann::json rotation = nlohmann::json::array(), corners = nlohmann::json::array();
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) rotation.push_back(world_from_cam(r, k));
    }
    const double w = c.intrinsics.width, h = c.intrinsics.height;
    for (const Eigen::Vector2d& pixel :
         {Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(w - 0.5, -0.5),
          Eigen::Vector2d(w - 0.5, h - 0.5), Eigen::Vector2d(-0.5, h - 0.5)}) {
      const Eigen::Vector2d ray = recon::CamFromImg(c.intrinsics, pixel);
      const Eigen::Vector3d d = world_from_cam * Eigen::Vector3d(ray.x(), ray.y(), 1);
      corners.push_back({d.x(), d.y(), d.z()});
    }
    cameras.push_back({{"name", c.name},
                       {"width", c.intrinsics.width},
                       {"height", c.intrinsics.height},
                       {"model", recon::CameraModelName(c.intrinsics.model_id)},
                       {"params", c.intrinsics.params},
                       {"centre", {centre.x(), centre.y(), centre.z()}},
                       {"worldFromCamera", rotation},
                       {"corners", corners}});
  }
  return cameras;
}

CaptureFolder LoadCaptureFolder(const std::string& dir) {
  if (!fs::is_directory(dir))
    throw InputError(dir +
                     ": not a folder (expected a run's, a live recording's or a solve's output)");
  CaptureFolder f;
  f.dir = dir;
  f.kind = KindOf(dir);
  const std::string metrics_file = f.kind == "live"    ? "live_metrics.json"
                                   : f.kind == "solve" ? "solve.json"
                                                       : "metrics.json";
  const nlohmann::json metrics = ReadJsonIfThere(dir + "/" + metrics_file);
  ReadRig(&f);
  ReadMarkers(&f, metrics);
  if (fs::exists(dir + "/truth_markers.csv"))
    f.truth = io::ReadMarkersCsv(dir + "/truth_markers.csv", f.markers.rate_hz);
  ReadBlobs(&f);
  f.pictures = Pictures(dir);

  nlohmann::json& d = f.document;
  d["live"] = false;
  d["kind"] = f.kind;
  d["name"] = fs::path(dir).lexically_normal().filename().string();
  d["fps"] = f.markers.rate_hz;
  d["firstFrame"] = f.markers.first_frame;
  d["frameCount"] = f.markers.frames.size();
  d["labels"] = f.markers.labels;
  AddTrack(f.markers, f.markers, &d["markers"]["positions"], &d["markers"]["states"]);
  d["truth"] = nullptr;
  if (f.truth) AddTrack(*f.truth, f.markers, &d["truth"]["positions"], nullptr);
  d["figure"] = FigureJson(f);
  d["cameras"] = f.rig ? CamerasJson(*f.rig) : nlohmann::json::array();
  d["camerasFrom"] = f.rig_file;
  d["metrics"] = metrics;
  d["metricsFile"] = metrics.is_null() ? "" : metrics_file;
  d["pictures"] = f.pictures;
  d["hasDetections"] = !f.blobs.empty();
  return f;
}

nlohmann::json CameraView(const CaptureFolder& f, int camera, int64_t frame_id) {
  if (!f.rig || camera < 0 || camera >= static_cast<int>(f.rig->cameras.size())) {
    throw InputError("camera " + std::to_string(camera) + ": the folder has " +
                     std::to_string(f.rig ? f.rig->cameras.size() : 0) + " cameras");
  }
  const int64_t index = frame_id - f.markers.first_frame;
  if (index < 0 || index >= static_cast<int64_t>(f.markers.frames.size())) {
    throw InputError(
        "frame " + std::to_string(frame_id) + ": the capture holds frames " +
        std::to_string(f.markers.first_frame) + " to " +
        std::to_string(f.markers.first_frame + static_cast<int64_t>(f.markers.frames.size()) - 1));
  }
  const recon::RigCamera& c = f.rig->cameras[static_cast<size_t>(camera)];
  nlohmann::json markers = nlohmann::json::array();
  const io::MarkerRecordingFrame& frame = f.markers.frames[static_cast<size_t>(index)];
  for (size_t k = 0; k < frame.markers.size(); ++k) {
    const io::MarkerSample& s = frame.markers[k];
    if (s.state == io::MarkerSampleState::kMissing) continue;
    const std::optional<Eigen::Vector2d> pixel = c.Project(s.position_m);
    if (!pixel || pixel->x() < -0.5 || pixel->y() < -0.5 || pixel->x() > c.intrinsics.width - 0.5 ||
        pixel->y() > c.intrinsics.height - 0.5)
      continue;
    const bool seen = std::find(s.cameras.begin(), s.cameras.end(), camera) != s.cameras.end();
    markers.push_back({{"label", f.markers.labels[k]},
                       {"u", pixel->x()},
                       {"v", pixel->y()},
                       {"state", static_cast<int>(s.state)},
                       {"seen", seen}});
  }
  nlohmann::json detections = nlohmann::json::array();
  const auto it = std::lower_bound(
      f.blobs.begin(), f.blobs.end(), frame_id,
      [](const recon::ObservationFrame& o, int64_t id) { return o.frame_id < id; });
  if (it != f.blobs.end() && it->frame_id == frame_id &&
      camera < static_cast<int>(it->cameras.size())) {
    for (const recon::ImagePoint& p : it->cameras[static_cast<size_t>(camera)])
      detections.push_back({p.pixel.x(), p.pixel.y()});
  }
  return {{"camera", c.name},
          {"frame", frame_id},
          {"width", c.intrinsics.width},
          {"height", c.intrinsics.height},
          {"markers", markers},
          {"detections", detections},
          {"hasDetections", !f.blobs.empty()}};
}

}  // namespace mocap::view
