#pragma once
// Any marker file by its kind: a C3D, a TRC or a markers.csv, told apart by the extension in
// any case (.c3d, .C3D, .Trc...), so that commands taking "a marker file" take them all alike.

#include <string>
#include <vector>

#include "io/marker_recording.h"

namespace mocap::io {

struct MarkerFileOptions {
  double rate_hz = 0;   // a markers.csv's frame rate (the file does not hold it); else unused
  bool strict = false;  // refuse a C3D's bends of the guide (io/c3d.h) instead of reading them
};

// Whether `path` names a marker file by its extension.
bool IsMarkerFile(const std::string& path);
// Reads it. InputError naming the file for another extension, a markers.csv without a rate,
// or bad content; `warnings` (may be null) gets what the reader read past.
MarkerRecording ReadMarkerFile(const std::string& path, const MarkerFileOptions& options = {},
                               std::vector<std::string>* warnings = nullptr);

}  // namespace mocap::io
