#pragma once
// markers.csv: the tracker's labeled markers as `mocap run` writes them, one row per frame and
// marker, readable by any CSV reader:
//
//   frame,marker,x_m,y_m,z_m,state,residual_mm,cameras[,camera_ids]
//   131,LASI,0.1234567891,0.2345678912,0.9876543219,measured,0.31,4,0;1;3;5
//   131,RASI,,,,missing,0,0,
//
// Positions in metres, world frame (Z up), empty when missing; `state` is missing, measured or
// filled; `cameras` is how many cameras saw the marker; the optional `camera_ids` column lists
// their indices in the rig, ';'-separated (the reader takes files with or without it). Every
// frame lists every marker and frames are consecutive (a frame with nothing seen still has a
// row per marker, state missing); the last frame may stop short (a run interrupted while
// writing it): its markers not listed are missing.

#include <cstdint>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "io/marker_recording.h"

namespace mocap::io {

// Writes markers.csv frame by frame, so that an interrupted run keeps every frame written so
// far: each Append is one write of whole rows. Throws RuntimeFailure naming the path when the
// file cannot be written, InputError when a label cannot be a CSV cell (comma, quote, newline).
class MarkersCsvWriter {
 public:
  // camera_ids: add the camera_ids column (the tracker knows the indices).
  MarkersCsvWriter(const std::string& path, std::vector<std::string> labels,
                   bool camera_ids = true);
  MarkersCsvWriter(const MarkersCsvWriter&) = delete;
  MarkersCsvWriter& operator=(const MarkersCsvWriter&) = delete;

  // One frame, a sample per label (in the constructor's order).
  void Append(int64_t frame_id, const MarkerRecordingFrame& frame);
  // Flushes; RuntimeFailure if anything failed to reach the file.
  void Close();

 private:
  std::string path_;
  std::vector<std::string> labels_;
  bool camera_ids_;
  std::ofstream out_;
};

// The whole recording (rate_hz is not stored: markers.csv has no time column).
void WriteMarkersCsv(const MarkerRecording& recording, const std::string& path,
                     bool camera_ids = true);

// Reads markers.csv; rate_hz is the recording's frame rate (the scenario's fps), which the file
// does not hold. InputError naming the file and line on a bad row (wrong column count, bad
// number, unknown state, a frame out of order or without every marker, a marker twice).
MarkerRecording ReadMarkersCsv(const std::string& path, double rate_hz);
// The same from the file's text in memory; `name` stands for the file in messages.
MarkerRecording ParseMarkersCsv(std::string_view text, const std::string& name, double rate_hz);

}  // namespace mocap::io
