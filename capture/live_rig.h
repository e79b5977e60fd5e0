#pragma once
// The rig file of a live session: which GenICam cameras make up the rig (by IP address or
// serial number, in the rig's camera order) and how each is to be driven. The calibration
// (io/calibration_file.h) names the same cameras; `mocap fake-cameras` writes one of these for
// the twin's fake cameras.
//
//   live_rig:
//     fps: 262                  # the rig's frame clock: frame id = round(timestamp * fps)
//     acquisition_fps: 30       # omitted: fps. The rate asked of the cameras (free run) or of
//                               # the software trigger, where it differs from the clock's: the
//                               # twin's fake cameras serve a 262 fps capture in slow motion
//     trigger: free_run         # free_run | software (we trigger every camera) | line1 (external)
//     pixel_format: Mono8       # the only format the detector takes
//     packet_size: 8192         # GigE Vision stream packet size, bytes (jumbo frames)
//     socket_buffer_bytes: 4194304
//     exposure_us: 1000         # omitted: leave the camera's
//     gain_db: 0                # omitted: leave the camera's
//     lost_after_s: 0.5         # no frame for this long: the camera is flagged lost
//     reconnect_every_s: 0.5    # how often a lost camera is looked for again
//     end_after_s: 0            # > 0: every camera silent this long ends the session
//   cameras:
//     - {name: cam0, address: 127.0.0.2, width: 512, height: 512}
//     - {name: cam1, serial: "GV0123", width: 512, height: 512}

#include <string>
#include <vector>

namespace mocap::capture {

enum class TriggerMode { kFreeRun, kSoftware, kLine1 };

struct LiveCamera {
  std::string name;           // as in the calibration file
  std::string address;        // IPv4 address (preferred: no discovery broadcast), or
  std::string serial;         // the serial number (found by discovery)
  int width = 0, height = 0;  // region asked of the camera (0: the camera's own)
};

struct LiveRig {
  double fps = 262;
  double acquisition_fps = 0;  // 0: fps
  double AcquisitionFps() const { return acquisition_fps > 0 ? acquisition_fps : fps; }
  TriggerMode trigger = TriggerMode::kFreeRun;
  std::string pixel_format = "Mono8";
  int packet_size = 8192;
  int socket_buffer_bytes = 4 << 20;
  double exposure_us = -1;  // < 0: leave the camera's
  double gain_db = -1;      // < 0: leave the camera's
  double lost_after_s = 0.5;
  double reconnect_every_s = 0.5;
  double end_after_s = 0;
  std::vector<LiveCamera> cameras;
};

// Reads a rig file; InputError naming file, line and key on any problem (unknown keys too).
LiveRig LoadLiveRig(const std::string& path);
// Writes one that LoadLiveRig reads back; RuntimeFailure naming the path when it cannot.
void SaveLiveRig(const LiveRig& rig, const std::string& path);

}  // namespace mocap::capture
