#pragma once
// The frame container `mocap simulate` writes and FileSource replays: one file, little-endian.
//
//   header:  "MOCAPFRM" (8 bytes), uint32 version = 1, uint32 camera count N,
//            N x (uint32 width, uint32 height)
//   records: one per frame set: int64 frame_id, float64 timestamp_s, uint32 frame count F,
//            F x (uint32 camera, int64 frame_id, float64 timestamp_s, width x height bytes Mono8,
//            top row first; width and height are the camera's from the header)
//
// A record is written whole or not at all (a run that is stopped leaves a valid file of the
// sets already written); a truncated last record is reported, and the sets before it replay.

#include <cstdio>
#include <memory>
#include <string>

#include "capture/frame_set.h"

namespace mocap::capture {

class FrameFileWriter {
 public:
  // Creates (truncates) the file; InputError naming the path when it cannot.
  FrameFileWriter(const std::string& path, const std::vector<std::pair<int, int>>& camera_sizes);
  ~FrameFileWriter();
  // Appends a frame set; RuntimeFailure naming the path on a write error.
  void Write(const FrameSet& set);

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  std::vector<std::pair<int, int>> sizes_;
};

// Replays a frame container.
class FileSource : public FrameSource {
 public:
  // InputError naming the path when the file is missing or its header is not a container.
  explicit FileSource(const std::string& path);
  ~FileSource() override;
  // Next set; nullopt at the end. A truncated or corrupt record ends the stream and sets error().
  std::optional<FrameSet> Next() override;
  int num_cameras() const override { return static_cast<int>(sizes_.size()); }
  // Empty, or what was wrong with the record that ended the stream.
  const std::string& error() const { return error_; }

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  std::vector<std::pair<int, int>> sizes_;
  std::string error_;
  int64_t sets_read_ = 0;
};

}  // namespace mocap::capture
