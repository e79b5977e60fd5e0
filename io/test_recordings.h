#pragma once
// The marker-file tests' shared parts: a file's bytes, a temporary path per test file, and a
// random recording with every kind of sample.

#include <cstdint>
#include <string>

#include "io/marker_recording.h"

namespace mocap::io {

// `prefix` + name in the test's temporary folder.
std::string TestPath(const std::string& prefix, const std::string& name);
std::string ReadBytes(const std::string& path);
void WriteBytes(const std::string& path, const std::string& bytes);

// A recording with every kind of sample: measured (residuals 0.05-3 mm, 2-6 of cameras
// 0..max_camera), filled, missing (runs of gaps), positions in a studio a few metres across.
MarkerRecording MakeRecording(int frames, int markers, uint32_t seed, int max_camera = 5);

}  // namespace mocap::io
