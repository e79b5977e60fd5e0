#pragma once
// AravisSource: real GenICam cameras (GigE Vision, through Aravis) as a FrameSource.
//
// One capture thread per camera connects (by IP address, or by serial through discovery),
// configures it (Mono8, region, packet size, socket buffer, exposure, gain, frame rate, free
// run or trigger), and pops its buffers; every buffer's status is checked and counted. A
// camera's timestamp (device clock, ns) is mapped onto the rig's frame clock as
// frame_id = round(t * fps): the cameras of a rig share one clock (PTP, a common trigger, or
// the twin's fake cameras, which stamp each frame with its capture time). Frames are grouped
// into frame sets by frame id. A set is handed on once every connected camera has delivered it;
// a set a connected camera skipped (a lost or incomplete buffer) is dropped and counted. A
// camera that delivers nothing for `lost_after_s` is flagged lost: the rig goes on with the
// others (the sets waiting on it alone go on without it), and the camera is looked for again
// every `reconnect_every_s` and taken back when it answers.

#include <atomic>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "capture/frame_set.h"
#include "capture/live_rig.h"

namespace mocap::capture {

struct CameraLinkStats {
  std::string name;
  bool connected = false;
  int64_t frames = 0;       // good buffers received
  int64_t bad_buffers = 0;  // buffers with any status but success (incomplete, timeout, ...)
  int64_t bad_buffers_at_start = 0;  // ... before a connection's first good one (Aravis gives
                                     // back a few unfilled buffers as a stream starts)
  int64_t losses = 0;                // times it was flagged lost
  int64_t reconnects = 0;            // times it was taken back
  std::string last_problem;          // the last status or error seen, for the operator
};

struct AravisStats {
  int64_t sets = 0;             // frame sets handed on
  int64_t incomplete_sets = 0;  // dropped: a connected camera did not deliver them
  int64_t late_frames = 0;      // frames for sets already handed on or dropped
  std::vector<CameraLinkStats> cameras;
};

class AravisSource : public FrameSource {
 public:
  // Starts connecting to every camera of `rig` at once; a camera that is not there yet is
  // reported and looked for again (it does not stop the rig). `max_sets` > 0 ends the stream
  // after that many frame ids (the first set's id counts as the start); `stop`, when given, is
  // watched as Stop() is (a Ctrl-C flag).
  explicit AravisSource(const LiveRig& rig, int64_t max_sets = 0,
                        const std::atomic<bool>* stop = nullptr);
  ~AravisSource() override;

  // The next complete frame set, waiting for it; nullopt when Stop() was called, `max_sets`
  // were handed on, or (end_after_s > 0) every camera has been silent that long.
  std::optional<FrameSet> Next() override;
  int num_cameras() const override;
  // Ends the stream: Next() returns nullopt (safe from another thread or a signal handler's flag).
  void Stop();
  AravisStats stats() const;
  // Waits up to `timeout_s` for every camera to be connected; false (with who is missing in
  // `missing`) when some are not.
  bool WaitForCameras(double timeout_s, std::string* missing = nullptr);

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

// metrics.json's "capture" block: sets, incomplete sets, and per camera frames, bad buffers,
// losses and reconnections.
nlohmann::json CaptureMetrics(const AravisStats& stats);

}  // namespace mocap::capture
