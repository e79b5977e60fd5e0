#include "solve/define_body.h"

#include <algorithm>
#include <cstdio>

#include "core/error.h"

namespace mocap::solve {
namespace {

std::vector<int> LabelIndices(const io::MarkerRecording& recording, const std::string& source,
                              const DefineBodyOptions& options) {
  std::vector<int> indices;
  if (options.labels.empty()) {
    for (size_t i = 0; i < recording.labels.size(); ++i) indices.push_back(static_cast<int>(i));
    return indices;
  }
  for (const std::string& label : options.labels) {
    const auto it = std::find(recording.labels.begin(), recording.labels.end(), label);
    if (it == recording.labels.end()) {
      std::string known;
      for (const std::string& l : recording.labels) known += (known.empty() ? "" : ", ") + l;
      throw InputError(source + ": body '" + options.name + "': no marker '" + label +
                       "' (the file's markers: " + known + ")");
    }
    if (std::find(indices.begin(), indices.end(), it - recording.labels.begin()) != indices.end())
      throw InputError(source + ": marker '" + label + "' named twice for body '" + options.name +
                       "'");
    indices.push_back(static_cast<int>(it - recording.labels.begin()));
  }
  return indices;
}

}  // namespace

recon::MeasuredBody DefineBody(const io::MarkerRecording& recording, const std::string& source,
                               const DefineBodyOptions& options) {
  if (options.name.empty()) throw InputError("the body needs a name");
  const std::vector<int> indices = LabelIndices(recording, source, options);
  if (indices.size() < 3)
    throw InputError(source + ": body '" + options.name + "' would have " +
                     std::to_string(indices.size()) + " marker(s); a body needs three or more");
  std::vector<std::vector<std::optional<Eigen::Vector3d>>> frames;
  frames.reserve(recording.frames.size());
  for (const io::MarkerRecordingFrame& frame : recording.frames) {
    frames.emplace_back();
    for (int i : indices) {
      const io::MarkerSample& s = frame.markers[i];
      frames.back().push_back(
          s.state == io::MarkerSampleState::kMeasured ? std::optional(s.position_m) : std::nullopt);
    }
  }
  recon::MeasuredBody measured;
  try {
    measured =
        recon::MeasureRigidBody(options.name, frames, options.pivot_world, options.diameter_m);
    recon::ValidateRigidBody(measured.body, {});
  } catch (const InputError& e) {
    throw InputError(source + ": " + e.what());
  }
  if (measured.spread_mm > options.max_spread_mm) {
    char text[256];
    std::snprintf(text, sizeof text,
                  ": body '%s': its markers did not hold rigid (%.2f mm RMS about their layout "
                  "over %d frames, "
                  "limit %.2f mm): a marker slipped, or a label names a marker off the body",
                  options.name.c_str(), measured.spread_mm, measured.frames, options.max_spread_mm);
    throw InputError(source + text);
  }
  return measured;
}

}  // namespace mocap::solve
