#include "live/blob_sets.h"

// The C API only: OpenMPI's deprecated C++ bindings would need their own library.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>

#include "core/error.h"
#include "live/camera_node.h"

namespace mocap::live {

double SteadyNowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::optional<BlobSet> DetectingSource::Next() {
  std::optional<capture::FrameSet> set = frames_->Next();
  if (!set) return std::nullopt;
  BlobSet b;
  b.complete_s = SteadyNowS();
  b.first_arrival_s = b.complete_s;
  for (const capture::Frame& f : set->frames) {
    if (f.arrival_s > 0) b.first_arrival_s = std::min(b.first_arrival_s, f.arrival_s);
  }
  b.timestamp_s = set->timestamp_s;
  const auto t0 = std::chrono::steady_clock::now();
  b.blobs = detector_.Detect(*set);
  b.detect_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return b;
}

std::string DetectingSource::Health() const {
  if (!cameras_) return "";
  const capture::AravisStats s = cameras_->stats();
  int connected = 0;
  for (const auto& c : s.cameras) connected += c.connected;
  char text[96];
  std::snprintf(text, sizeof text, "cameras %d/%zu, sets lost %lld", connected, s.cameras.size(),
                static_cast<long long>(s.incomplete_sets));
  return text;
}

std::vector<bool> DetectingSource::Connected() const {
  std::vector<bool> connected;
  if (cameras_) {
    for (const auto& c : cameras_->stats().cameras) connected.push_back(c.connected);
  }
  return connected;
}

nlohmann::json DetectingSource::Metrics() const {
  nlohmann::json m =
      cameras_ ? capture::CaptureMetrics(cameras_->stats()) : nlohmann::json::object();
  m["detection"] = capture::DetectionJson(detector_.cameras(), {});
  return m;
}

std::optional<BlobSet> BlobReplaySource::Next() {
  BlobSet b;
  std::optional<recon::ObservationFrame> f = reader_.Next(&b.timestamp_s);
  if (!f) {
    if (!reader_.error().empty()) std::fprintf(stderr, "mocap live: %s\n", reader_.error().c_str());
    return std::nullopt;
  }
  b.blobs = std::move(*f);
  b.first_arrival_s = b.complete_s = SteadyNowS();
  return b;
}

std::optional<BlobSet> MpiBlobSource::TakeReady() {
  auto it = pending_.begin();
  bool whole = true;
  for (int r = 1; r <= num_cameras_; ++r) whole &= ended_[r] || last_id_[r] >= it->first;
  if (!whole && !(give_up_s_ > 0 && SteadyNowS() - it->second.first_arrival_s > give_up_s_))
    return std::nullopt;
  if (!whole) ++given_up_;
  BlobSet b = std::move(it->second);
  b.complete_s = SteadyNowS();
  pending_.erase(it);
  next_ = b.blobs.frame_id + 1;
  return b;
}

void MpiBlobSource::Receive(int rank, int tag, const std::vector<uint8_t>& buffer, int size) {
  const std::string where = "rank " + std::to_string(rank);
  if (rank < 1 || rank > num_cameras_) throw InputError(where + ": sent blobs but owns no camera");
  if (tag == kTagEnd) {
    ended_[rank] = true;
    return;
  }
  if (tag != kTagBlobs) throw InputError(where + ": unknown message tag " + std::to_string(tag));
  io::BlobPacket p = io::DecodeBlobPacket(buffer.data(), static_cast<size_t>(size), where);
  if (p.camera != rank - 1) {
    throw InputError(where + ": sent camera " + std::to_string(p.camera) +
                     "'s blobs; it owns camera " + std::to_string(rank - 1));
  }
  last_id_[rank] = std::max(last_id_[rank], p.frame_id);
  if (p.frame_id < next_) {
    ++late_;
    return;
  }
  BlobSet& b = pending_[p.frame_id];
  if (b.blobs.cameras.empty()) {
    b.blobs.frame_id = p.frame_id;
    b.blobs.cameras.resize(num_cameras_);
    b.timestamp_s = p.timestamp_s;
    b.first_arrival_s = SteadyNowS();
  }
  b.blobs.cameras[p.camera] = std::move(p.points);
}

std::optional<BlobSet> MpiBlobSource::Next() {
  std::vector<uint8_t> buffer;
  while (!(stop_ && stop_->load())) {
    if (!pending_.empty()) {
      if (std::optional<BlobSet> ready = TakeReady()) return ready;
    } else if (std::all_of(ended_.begin() + 1, ended_.end(), [](bool e) { return e; })) {
      return std::nullopt;
    }
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
    if (!flag) {
      std::this_thread::sleep_for(std::chrono::microseconds(100));
      continue;
    }
    int size = 0;
    MPI_Get_count(&status, MPI_BYTE, &size);
    buffer.resize(static_cast<size_t>(std::max(size, 1)));
    MPI_Recv(buffer.data(), size, MPI_BYTE, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD,
             MPI_STATUS_IGNORE);
    Receive(status.MPI_SOURCE, status.MPI_TAG, buffer, size);
  }
  return std::nullopt;
}

std::string MpiBlobSource::Health() const {
  char text[64];
  std::snprintf(text, sizeof text, "sets given up on %lld", static_cast<long long>(given_up_));
  return text;
}

nlohmann::json MpiBlobSource::Metrics() const {
  return {
      {"mpi_camera_ranks", num_cameras_}, {"sets_given_up", given_up_}, {"late_packets", late_}};
}

}  // namespace mocap::live
