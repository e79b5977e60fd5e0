#pragma once
// FakeGvCameras: serves a FrameSource's frames (the twin's, or a recording's) through Aravis's
// own fake GigE Vision cameras, one per IP address, so that AravisSource and everything after
// it run over the real protocol (GVCP control, GVSP stream) exactly as with real cameras.
//
// Every frame is stamped with its capture time on the rig's clock (timestamp = frame id / fps)
// and served once, in order: how fast the cameras stream only decides when frames arrive, not
// which. When a camera's next frame is not ready when its period is up (the source is slower
// than the asked rate), it serves its last frame again; a receiver keeps the first copy of a
// frame id. Outages make a camera vanish from the network for a while (its sockets closed) and
// come back at the same address, as a camera whose cable is pulled and put back.

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "capture/frame_set.h"

namespace mocap::capture {

struct FakeCameraOutage {
  int camera = 0;
  double start_s = 0;     // capture time (the frames' timestamps) it vanishes at
  double duration_s = 0;  // and comes back after
};

struct FakeGvCamerasOptions {
  std::vector<std::string> addresses;  // one IPv4 address per camera of the source, on this machine
  std::vector<std::string> serials;    // serial numbers (the cameras' names); empty: "MOCAP<k>"
  double fps = 262;                    // the rig's clock (timestamps)
  int queue_frames = 8;                // frames rendered ahead per camera
  std::vector<FakeCameraOutage> outages;
  double linger_s = 1.0;  // after the last frame, keep answering this long
  int64_t max_sets = 0;   // > 0: serve this many of the source's frame sets
};

struct FakeGvCamerasStats {
  int64_t sets = 0;              // frame sets taken from the source
  std::vector<int64_t> served;   // per camera: frames served (first copies)
  std::vector<int64_t> repeats;  // per camera: a frame served again (next one not ready)
  std::vector<int64_t> skipped;  // per camera: frames dropped during its outages
};

class FakeGvCameras {
 public:
  // Opens one fake camera per address: InputError naming both cameras when two are given one
  // address; RuntimeFailure naming the camera and the address when one cannot listen there (not
  // an address of this machine), the cameras opened before it closed again.
  FakeGvCameras(FrameSource* source, const FakeGvCamerasOptions& options);
  ~FakeGvCameras();
  // Serves the source to its end (then lingers), or until `stop` is set.
  void Serve(const std::atomic<bool>* stop);
  FakeGvCamerasStats stats() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mocap::capture
