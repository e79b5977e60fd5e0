#include "live/camera_node.h"

// The C API only: OpenMPI's deprecated C++ bindings would need their own library.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

#include <cstring>
#include <fstream>
#include <memory>
#include <optional>
#include <vector>

#include "capture/aravis_source.h"
#include "capture/frame_file.h"
#include "capture/frame_set_detector.h"
#include "capture/live_rig.h"
#include "core/error.h"
#include "io/blob_file.h"

namespace mocap::live {

bool IsFrameRecording(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char magic[8] = {};
  f.read(magic, 8);
  return std::memcmp(magic, "MOCAPFRM", 8) == 0;
}

int CameraCount(const CameraNodeOptions& o) {
  if (o.replay.empty()) return static_cast<int>(capture::LoadLiveRig(o.rig).cameras.size());
  if (IsFrameRecording(o.replay)) return capture::FileSource(o.replay).num_cameras();
  return io::BlobFileReader(o.replay).num_cameras();
}

namespace {

void Send(const io::BlobPacket& p) {
  const std::vector<uint8_t> bytes = io::EncodeBlobPacket(p);
  MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, 0, kTagBlobs, MPI_COMM_WORLD);
}

// A blob recording: this camera's blobs of each set, as recorded.
void SendRecordedBlobs(const CameraNodeOptions& o, const std::atomic<bool>* stop) {
  io::BlobFileReader reader(o.replay);
  double t = 0;
  for (int64_t sent = 0; !(stop && stop->load()) && (o.max_frames <= 0 || sent < o.max_frames);
       ++sent) {
    std::optional<recon::ObservationFrame> f = reader.Next(&t);
    if (!f) break;
    Send({o.camera, f->frame_id, t,
          o.camera < static_cast<int>(f->cameras.size()) ? f->cameras[o.camera]
                                                         : std::vector<recon::ImagePoint>{}});
  }
}

// Images, of the camera through Aravis or of a frame recording: this camera's detected.
void SendDetectedBlobs(const CameraNodeOptions& o, const std::atomic<bool>* stop) {
  std::unique_ptr<capture::FrameSource> frames;
  if (!o.replay.empty()) {
    frames = std::make_unique<capture::FileSource>(o.replay);
  } else {
    capture::LiveRig rig = capture::LoadLiveRig(o.rig);
    rig.cameras = {rig.cameras.at(o.camera)};  // this node owns one camera
    frames = std::make_unique<capture::AravisSource>(rig, o.max_frames, stop);
  }
  capture::FrameSetDetector detector(o.num_cameras);
  for (int64_t sent = 0; !(stop && stop->load()) && (o.max_frames <= 0 || sent < o.max_frames);
       ++sent) {
    std::optional<capture::FrameSet> set = frames->Next();
    if (!set) break;
    capture::FrameSet mine;
    mine.frame_id = set->frame_id;
    mine.timestamp_s = set->timestamp_s;
    for (capture::Frame& f : set->frames) {
      if (o.replay.empty()) f.camera = o.camera;  // a one-camera rig's camera 0
      if (f.camera == o.camera) mine.frames.push_back(std::move(f));
    }
    const recon::ObservationFrame obs = detector.Detect(mine);
    Send({o.camera, set->frame_id, set->timestamp_s, obs.cameras[o.camera]});
  }
}

}  // namespace

void RunCameraNode(const CameraNodeOptions& o, const std::atomic<bool>* stop) {
  if (o.camera < 0 || o.camera >= o.num_cameras) {
    throw InputError("camera " + std::to_string(o.camera) + ": the rig has " +
                     std::to_string(o.num_cameras) + " cameras");
  }
  if (!o.replay.empty() && !IsFrameRecording(o.replay)) {
    SendRecordedBlobs(o, stop);
  } else {
    SendDetectedBlobs(o, stop);
  }
  MPI_Send(nullptr, 0, MPI_BYTE, 0, kTagEnd, MPI_COMM_WORLD);
}

}  // namespace mocap::live
