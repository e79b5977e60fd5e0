#pragma once
// TRC marker files, the text format OpenSim's IK tool reads (tab-separated):
//
//   PathFileType  4  (X/Y/Z)  walk.trc
//   DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  OrigDataStartFrame
//   OrigNumFrames 262       262         1000       27          mm     262           1 1000 Frame#
//   Time  LASI        RASI ...
//                 X1  Y1  Z1  X2  Y2  Z2 ...
//   (an empty line)
//   1  0.000000  123.45678  ...
//
// Units mm (the reader also takes m and cm). A missing marker is three empty fields (the reader
// also takes NaN). Frame# is the frame id + 1 (TRC counts frames from 1, as C3D), Time the frame
// id / DataRate. TRC has no state, residual or cameras: the reader reports every marker with a
// position as measured, residual 0, no cameras.
//
// Axes: the world is Z up; OpenSim's ground is Y up (X forward, Y up, Z to the subject's right).
// TrcAxes::kYUp, the default, rotates the world -90 deg about X on writing, so that a subject
// facing +X stands upright in OpenSim: (X, Y, Z)_trc = (x, z, -y)_world; the reader with the same
// option rotates back. kZUp writes world coordinates unchanged.

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "io/marker_recording.h"

namespace mocap::io {

enum class TrcAxes {
  kYUp,  // OpenSim's: (X, Y, Z)_file = (x, z, -y)_world
  kZUp,  // the world's, unchanged
};

struct TrcOptions {
  TrcAxes axes = TrcAxes::kYUp;
  int decimals = 5;  // digits after the point of the mm values written (5: 10 nm)
};

// InputError naming the label when a label cannot be a TRC field (tab, newline, empty), or the
// recording is inconsistent; RuntimeFailure naming the path when it cannot be written.
void WriteTrc(const MarkerRecording& recording, const std::string& path,
              const TrcOptions& options = {});
// The file's text; `file_name` goes on the first line.
std::string FormatTrc(const MarkerRecording& recording, const std::string& file_name,
                      const TrcOptions& options = {});

// Writes a TRC file frame by frame, holding no frames in memory: the same bytes WriteTrc gives
// for the recording of the frames appended. The rows wait in a temporary file until Close()
// (the header names the frame count). No frame appended: no file.
class TrcWriter {
 public:
  // InputError (naming path) for labels or options WriteTrc refuses.
  TrcWriter(const std::string& path, double rate_hz, std::vector<std::string> labels,
            const TrcOptions& options = {});
  // Closes if Close() was not called (an error message on stderr if that fails).
  ~TrcWriter();
  TrcWriter(const TrcWriter&) = delete;
  TrcWriter& operator=(const TrcWriter&) = delete;

  // As C3dWriter::Append: skipped ids are rows of missing markers; InputError naming path for a
  // frame that cannot be written or an id not after the last.
  void Append(int64_t frame_id, const MarkerRecordingFrame& frame);
  // Writes the file (RuntimeFailure naming path if it cannot); later calls do nothing.
  void Close();
  int64_t frames() const;  // appended so far, skipped ids included

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// InputError naming the file and line on bad input (header values, labels, a row's column count
// or number, frame numbers not consecutive, fewer or more rows than NumFrames).
MarkerRecording ReadTrc(const std::string& path, const TrcOptions& options = {});
// The same from the file's text in memory; `name` stands for the file in messages.
MarkerRecording ParseTrc(std::string_view text, const std::string& name,
                         const TrcOptions& options = {});

}  // namespace mocap::io
