#include "io/test_recordings.h"

#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <sstream>

#include "core/random_draws.h"

namespace mocap::io {

std::string TestPath(const std::string& prefix, const std::string& name) {
  return testing::TempDir() + "/" + prefix + name;
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

MarkerRecording MakeRecording(int frames, int markers, uint32_t seed, int max_camera) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> xy(-2.0, 2.0), z(0.0, 2.2), residual(0.05, 3.0), u(0, 1);
  MarkerRecording rec;
  rec.rate_hz = 262;
  rec.first_frame = 17;
  for (int m = 0; m < markers; ++m) {
    // Long labels too: C3D's are often 4 characters, ours are not.
    rec.labels.push_back(m % 3 == 0 ? "M" + std::to_string(m)
                                    : "LeftSuperiorIliacSpine_marker_" + std::to_string(m));
  }
  std::vector<int> gap(markers, 0);
  for (int f = 0; f < frames; ++f) {
    MarkerRecordingFrame frame;
    for (int m = 0; m < markers; ++m) {
      MarkerSample s;
      if (gap[m] == 0 && u(rng) < 0.02) gap[m] = 1 + static_cast<int>(u(rng) * 20);
      const double kind = u(rng);
      if (gap[m] > 0) {
        --gap[m];
        s.state = kind < 0.5 ? MarkerSampleState::kMissing : MarkerSampleState::kFilled;
      } else {
        s.state = MarkerSampleState::kMeasured;
      }
      if (s.state != MarkerSampleState::kMissing) s.position_m = Draw3(xy, xy, z, rng);
      if (s.state == MarkerSampleState::kMeasured) {
        s.residual_mm = residual(rng);
        for (int c = 0; c <= max_camera; ++c) {
          if (u(rng) < 0.6 || s.cameras.size() < 2) s.cameras.push_back(c);
        }
        s.camera_count = static_cast<int>(s.cameras.size());
      }
      frame.markers.push_back(s);
    }
    rec.frames.push_back(std::move(frame));
  }
  return rec;
}

}  // namespace mocap::io
