#pragma once
// What the viewer shows of a folder: a run's output (`mocap run`), a live recording (`mocap
// live`) or a solve (`mocap solve`), read once into the document the page loads
// (/api/capture.json; its fields in docs/viewer.md), and what the camera panel asks of a frame.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "io/marker_recording.h"
#include "recon/observations.h"
#include "recon/rig.h"

namespace mocap::view {

struct CaptureFolder {
  std::string dir;
  std::string kind;                          // "run", "live" or "solve"
  io::MarkerRecording markers;               // the tracker's (or the solve's) markers
  std::optional<io::MarkerRecording> truth;  // the twin's markers, frame by frame, if written
  std::optional<recon::Rig> rig;             // the cameras, when the folder has a calibration
  std::string rig_file;                      // which file gave them
  // A blob recording's detections (blobs.bin), by frame id; empty without one.
  std::vector<recon::ObservationFrame> blobs;
  std::vector<std::string> pictures;  // the folder's PNG files, by name
  nlohmann::json document;            // what /api/capture.json serves
};

// Reads DIR. InputError naming the folder when it is none of the three (no markers.csv,
// markers.c3d or markers.trc), or naming the file and line of any file that does not read.
CaptureFolder LoadCaptureFolder(const std::string& dir);

// The camera panel's frame: each marker the camera sees, projected through its calibration
// (label, pixel), and the camera's detections in that frame where the folder has them.
// InputError for a camera or frame out of range.
nlohmann::json CameraView(const CaptureFolder& folder, int camera, int64_t frame_id);

// The cameras of a rig as the page draws them: name, image size, the model and its parameters,
// the centre, world_from_camera (row-major 3x3), and the world directions of the image corners'
// rays (at unit depth: the frustum, distortion removed).
nlohmann::json CamerasJson(const recon::Rig& rig);

// The figure's tree: segment names and each one's parent (-1 for the root).
nlohmann::json FigureTreeJson();

}  // namespace mocap::view
