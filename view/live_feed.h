#pragma once
// `mocap live --web`: the live pipeline's frames to the viewer's page over its WebSocket,
// decimated to the display's rate. The pipeline's thread only asks whether a frame is due (a
// clock read) and, a few dozen times a second, hands one over by value; a thread of the feed's
// own turns it into JSON and sends it, so that no client, slow or hostile, delays the pipeline.
//
// Messages from the page (JSON text): {"type": "record", "on": true|false} starts or stops the
// blob recording, as the command port's /mocap/v1/record. Anything else is refused with
// {"type": "error", "message": ...} to that client and counted; the pipeline never sees it.

#include <Eigen/Core>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "io/marker_recording.h"
#include "recon/rig.h"
#include "view/web_server.h"

namespace mocap::view {

// One frame as the page shows it.
struct LiveUpdate {
  int64_t frame_id = 0;
  double timestamp_s = 0;
  io::MarkerRecordingFrame markers;                 // in the feed's label order
  std::vector<Eigen::Vector3d> joint_centres;       // the figure's segments; empty: no figure yet
  std::vector<std::vector<Eigen::Vector2d>> blobs;  // per camera, this frame's detections
  nlohmann::json status;  // stages' latency, frame sets lost, cameras lost, recording...
};

struct LiveFeedOptions {
  WebServerOptions server;
  double display_hz = 60;  // updates sent per second at most
};

class LiveFeed {
 public:
  // Starts the server (InputError as WebServer's). `labels`: the marker set's order.
  LiveFeed(const LiveFeedOptions& options, const recon::Rig& rig, std::vector<std::string> labels);
  ~LiveFeed();
  LiveFeed(const LiveFeed&) = delete;
  LiveFeed& operator=(const LiveFeed&) = delete;

  // Whether the next frame should be handed over (the display's period has passed).
  bool Due();
  // The same at a given steady-clock time (seconds): the decimation alone, for its tests.
  bool DueAt(double now_s);
  // Hands a frame over: it replaces one not yet sent.
  void Publish(LiveUpdate update);
  // A record request from the page since the last call: true start, false stop.
  std::optional<bool> TakeRecordRequest();

  std::string url() const { return server_.url(); }
  int64_t updates_sent() const { return sent_; }
  int64_t messages_refused() const { return refused_; }
  int clients() const { return server_.clients(); }

 private:
  std::string OnMessage(const std::string& text);
  void SendLoop();

  LiveFeedOptions options_;
  recon::Rig rig_;
  nlohmann::json document_;  // /api/capture.json: the live capture's fixed part
  double period_s_;
  double next_due_s_ = 0;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<LiveUpdate> pending_;
  bool stopping_ = false;
  std::atomic<int> record_request_{-1};  // -1 none, 0 stop, 1 start
  std::atomic<int64_t> sent_{0}, refused_{0};
  WebServer server_;  // after what its handlers use: it serves from its constructor on
  std::thread sender_;
};

// A frame as the page reads it (the message's fields in docs/viewer.md), with each marker's
// pixel in every camera of `rig` whose image it falls in (the camera panel's reprojection).
std::string LiveUpdateJson(const LiveUpdate& update, const recon::Rig& rig);

}  // namespace mocap::view
