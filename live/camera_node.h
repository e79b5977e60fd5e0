#pragma once
// One camera computer of an MPI session (the paper's camera PCs): its camera's frames, or a
// recording's, detected there, each frame's blobs sent to rank 0 as one packet. Built from the
// detector, Aravis and the blob packets only, so that `mocap-camera` links neither the twin
// (MuJoCo, GL) nor the tracker.

#include <atomic>
#include <cstdint>
#include <string>

namespace mocap::live {

// The session's MPI message tags.
constexpr int kTagBlobs = 1;   // camera rank -> 0: one camera's blob packet of a frame
constexpr int kTagEnd = 2;     // no more messages from this rank
constexpr int kTagJoints = 3;  // 0 -> controller: frame id, the DOFs, the IK residual (doubles)

struct CameraNodeOptions {
  int camera = 0;          // the camera this rank owns: rank - 1
  int num_cameras = 0;     // the rig's
  std::string rig;         // a live rig file (the camera through Aravis), or
  std::string replay;      // a frame recording or a blob recording (this camera's part of it)
  int64_t max_frames = 0;  // 0: every frame
};

// Whether `path` is a frame recording (images), not a blob recording.
bool IsFrameRecording(const std::string& path);
// The number of cameras of the rig file or the recording the options name.
int CameraCount(const CameraNodeOptions& options);

// Sends the camera's blobs frame by frame until the frames end, `stop` is set or max_frames are
// sent; then the end message. MPI must be initialised. InputError for a file that cannot be read.
void RunCameraNode(const CameraNodeOptions& options, const std::atomic<bool>* stop);

}  // namespace mocap::live
