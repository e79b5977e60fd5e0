#pragma once
// The live-rig side of the command line: `mocap fake-cameras` (the twin's frames served through
// Aravis's fake GigE Vision cameras) and opening a rig file's cameras for `mocap run --cameras`.

#include <atomic>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "capture/aravis_source.h"
#include "recon/rig.h"

namespace mocap::apps {

struct FakeCamerasArgs {
  std::string scenario, rig_out, recording, gl;
  std::string first_address = "127.0.0.2";
  double serve_fps = 30;
  int64_t max_frames = 0;
  bool loop = false;                 // play the recording again and again
  int queue_frames = 2;              // frames a camera may run ahead of the slowest (their skew)
  std::vector<std::string> outages;  // "camera:start_s:duration_s"
};

// Serves until the frames are done (or `stop`); 0, or 2 on bad arguments (InputError).
int FakeCameras(const FakeCamerasArgs& args, const std::atomic<bool>* stop);

// Opens the cameras of a rig file that films `rig` (same cameras, by name, in its order) and
// waits for all of them: InputError naming the rig file and every camera that does not answer.
std::unique_ptr<capture::AravisSource> OpenCameras(const std::string& rig_file,
                                                   const recon::Rig& rig, int64_t max_sets,
                                                   const std::atomic<bool>* stop);

}  // namespace mocap::apps
