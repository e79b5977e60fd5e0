#pragma once
// Blobs (detected marker points) in a compact binary form: one camera's points of one frame as
// a packet (what a camera node sends the server over MPI, as in the paper), and a session's
// packets as a file (`mocap live --record`), which replays through the pipeline exactly: every
// field the tracker reads (pixel, merged, roundness, split, intensity) is kept bit for bit.
//
//   packet (little-endian): "MBLB" (4 bytes), uint16 version = 3, uint16 camera,
//            int64 frame_id, float64 timestamp_s, uint32 count N,
//            N x (float64 u_px, float64 v_px, float32 roundness, uint8 merged,
//                 float32 split_u_px, float32 split_v_px, float32 intensity)
//            (versions 1 and 2, still read: points without the split and the intensity, or
//            without the intensity, which are then zero)
//   file:    "MOCAPBLB" (8 bytes), uint32 version = 1, uint32 camera count,
//            then per frame set: uint32 packet count P, P x (uint32 size, packet)
//
// Packets come from the network and files from anywhere: decoding checks every length and
// value and says what is wrong (InputError); it never reads past what it was given.

#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "recon/observations.h"

namespace mocap::io {

struct BlobPacket {
  int camera = 0;
  int64_t frame_id = 0;
  double timestamp_s = 0;
  std::vector<recon::ImagePoint> points;
};

std::vector<uint8_t> EncodeBlobPacket(const BlobPacket& packet);
// InputError naming `where` (e.g. "rank 3" or "file:set 12") and what is wrong.
BlobPacket DecodeBlobPacket(const uint8_t* data, size_t size, const std::string& where);

// Appends frame sets as they come: a session stopped at any point leaves every whole set.
class BlobFileWriter {
 public:
  BlobFileWriter(const std::string& path, int num_cameras);  // RuntimeFailure naming the path
  ~BlobFileWriter();
  BlobFileWriter(const BlobFileWriter&) = delete;
  BlobFileWriter& operator=(const BlobFileWriter&) = delete;
  // One frame set: every camera's points (cameras[c] of `frame`), stamped `timestamp_s`.
  void Write(const recon::ObservationFrame& frame, double timestamp_s);
  void Close();

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  int num_cameras_;
};

class BlobFileReader {
 public:
  explicit BlobFileReader(const std::string& path);  // InputError: missing, or not a blob file
  ~BlobFileReader();
  BlobFileReader(const BlobFileReader&) = delete;
  BlobFileReader& operator=(const BlobFileReader&) = delete;
  int num_cameras() const { return num_cameras_; }
  // The next set (cameras sized num_cameras()); nullopt at the end, or at a truncated or
  // corrupt set, which sets error().
  std::optional<recon::ObservationFrame> Next(double* timestamp_s = nullptr);
  const std::string& error() const { return error_; }

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  int num_cameras_ = 0;
  int64_t sets_ = 0;
  std::string error_;
};

}  // namespace mocap::io
