#pragma once
// A made-up motion of the figure for the figure_io tests and the Blender check's sample files:
// every joint swings sinusoidally (each at its own frequency and phase; hinges within their
// range), the root walks forward while turning about the vertical, and the markers follow, each
// hidden for a stretch. Not a human motion; it only has to exercise every degree of freedom.

#include <cmath>
#include <vector>

#include "figure_io/gltf_writer.h"
#include "ik/figure.h"

namespace mocap::figure_io {

inline ik::Pose SamplePose(const ik::Figure& figure, double t) {
  ik::Pose pose = figure.ZeroPose();
  pose.root_position =
      Eigen::Vector3d(0.6 * t, 0.1 * std::sin(1.3 * t), 0.9 + 0.05 * std::sin(2.1 * t));
  for (size_t s = 0; s < figure.segments.size(); ++s) {
    const ik::Segment& seg = figure.segments[s];
    const double k = static_cast<double>(s);
    auto wave = [&](double amplitude, int i) {
      return amplitude * std::sin((0.7 + 0.23 * k + 0.31 * i) * t + 0.9 * k + i);
    };
    switch (seg.kind) {
      case ik::JointKind::kFree:
        // Turns past 180 deg within 2 s: the writers' angle wrapping is exercised.
        pose.rotation[s] = Eigen::AngleAxisd(1.7 * t, Eigen::Vector3d::UnitZ()) *
                           Eigen::AngleAxisd(wave(0.3, 0), Eigen::Vector3d::UnitX()) *
                           Eigen::AngleAxisd(wave(0.2, 1), Eigen::Vector3d::UnitY());
        break;
      case ik::JointKind::kBall:
        pose.rotation[s] = Eigen::Quaterniond(
            ik::FromXyzAngles(Eigen::Vector3d(wave(0.8, 0), wave(1.1, 1), wave(0.7, 2))));
        break;
      case ik::JointKind::kHinge:
        pose.rotation[s] =
            Eigen::AngleAxisd(0.5 * (seg.lower + seg.upper) +
                                  0.45 * (seg.upper - seg.lower) * std::sin((1.1 + 0.2 * k) * t),
                              seg.axis);
        break;
      case ik::JointKind::kTwoHinges:
        pose.rotation[s] =
            Eigen::AngleAxisd(wave(0.6, 0), seg.axis) * Eigen::AngleAxisd(wave(0.3, 1), seg.axis2);
        break;
    }
  }
  return pose;
}

inline std::vector<ik::Pose> SamplePoses(const ik::Figure& figure, int frames, double rate_hz) {
  std::vector<ik::Pose> poses;
  poses.reserve(frames);
  for (int f = 0; f < frames; ++f) poses.push_back(SamplePose(figure, f / rate_hz));
  return poses;
}

// The figure's markers on `poses` (frames without a pose: none present); marker m is hidden
// from frame 7 m + 5 for m % 4 + 1 frames, and marker 0 also for frames 0-2 (hidden at first).
inline MarkerTracks SampleMarkers(const ik::Figure& figure, const std::vector<ik::Pose>& poses) {
  MarkerTracks tracks;
  for (const ik::FigureMarker& m : figure.markers) tracks.names.push_back(m.name);
  for (size_t f = 0; f < poses.size(); ++f) {
    std::vector<MarkerSample> frame(figure.markers.size());
    if (!poses[f].rotation.empty()) {
      const ik::PoseInWorld w = figure.Place(poses[f]);
      for (size_t m = 0; m < frame.size(); ++m) {
        const int from = static_cast<int>(7 * m + 5), to = from + static_cast<int>(m % 4) + 1;
        const int fi = static_cast<int>(f);
        frame[m] = {w.marker[m], !(fi >= from && fi < to) && !(m == 0 && fi < 3)};
      }
    }
    tracks.frames.push_back(std::move(frame));
  }
  return tracks;
}

}  // namespace mocap::figure_io
