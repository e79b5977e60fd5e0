#pragma once
// Where the live server's frame sets come from: images detected here (live cameras through
// Aravis, or a frame recording), a blob recording replayed, or the camera ranks of an MPI session
// (live/camera_node.h), their packets grouped into frame sets by frame id. `mocap live` runs
// each through live::LivePipeline alike.

#include <atomic>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "capture/aravis_source.h"
#include "capture/frame_set.h"
#include "capture/frame_set_detector.h"
#include "io/blob_file.h"
#include "recon/observations.h"

namespace mocap::live {

// Seconds on the steady clock: the times a BlobSet carries.
double SteadyNowS();

// One frame set's blobs and when they came.
struct BlobSet {
  recon::ObservationFrame blobs;
  double timestamp_s = 0;
  double first_arrival_s = 0;  // the first of its frames reached this machine (steady clock)
  double complete_s = 0;       // the set was whole (or given up on)
  double detect_ms = 0;        // detection of every camera (0 when detected elsewhere)
};

class BlobSetSource {
 public:
  virtual ~BlobSetSource() = default;
  // The next frame set; nullopt at the end (or when stopped).
  virtual std::optional<BlobSet> Next() = 0;
  // The cameras' state for the live display ("cameras 6/6, sets lost 0").
  virtual std::string Health() const { return ""; }
  // Which cameras are connected now (empty: the source cannot lose one, a replay).
  virtual std::vector<bool> Connected() const { return {}; }
  // The source's block of live_metrics.json.
  virtual nlohmann::json Metrics() const { return nlohmann::json::object(); }
};

// Images (cameras or a frame recording), detected here; `cameras` (may be null): the Aravis
// cameras behind `frames`, for their health and figures.
class DetectingSource : public BlobSetSource {
 public:
  DetectingSource(capture::FrameSource* frames, capture::AravisSource* cameras, int num_cameras)
      : frames_(frames), cameras_(cameras), detector_(num_cameras) {}
  std::optional<BlobSet> Next() override;
  std::string Health() const override;
  std::vector<bool> Connected() const override;
  // The capture's figures, and each camera's detection thresholds and the background they were
  // set from.
  nlohmann::json Metrics() const override;

 private:
  capture::FrameSource* frames_;
  capture::AravisSource* cameras_;
  capture::FrameSetDetector detector_;
};

// A blob recording, replayed (a file that breaks off: its error printed, the sets before it
// kept).
class BlobReplaySource : public BlobSetSource {
 public:
  explicit BlobReplaySource(const std::string& path) : reader_(path) {}
  int num_cameras() const { return reader_.num_cameras(); }
  std::optional<BlobSet> Next() override;

 private:
  io::BlobFileReader reader_;
};

// Rank 0 of an MPI session: the camera ranks' packets, grouped into frame sets by frame id. A
// set is handed on once every camera rank has sent it or gone past it (a rank whose camera lost
// that frame); with live cameras, also once `give_up_s` has passed since its first packet (a
// rank whose camera is gone). Replays never give up: every rank sends every frame. A packet that
// is not a camera rank's own is an InputError naming the rank. MPI must be initialised.
class MpiBlobSource : public BlobSetSource {
 public:
  MpiBlobSource(int num_cameras, double give_up_s, const std::atomic<bool>* stop)
      : num_cameras_(num_cameras),
        give_up_s_(give_up_s),
        stop_(stop),
        last_id_(num_cameras + 1, INT64_MIN),
        ended_(num_cameras + 1, false) {}
  std::optional<BlobSet> Next() override;
  std::string Health() const override;
  nlohmann::json Metrics() const override;

 private:
  // The oldest pending set, when it is whole or given up on.
  std::optional<BlobSet> TakeReady();
  // One message from a camera rank (its packet or its end), received.
  void Receive(int rank, int tag, const std::vector<uint8_t>& buffer, int size);

  int num_cameras_;
  double give_up_s_;
  const std::atomic<bool>* stop_;
  std::vector<int64_t> last_id_;
  std::vector<bool> ended_;
  std::map<int64_t, BlobSet> pending_;
  int64_t next_ = INT64_MIN;
  int64_t given_up_ = 0, late_ = 0;
};

}  // namespace mocap::live
