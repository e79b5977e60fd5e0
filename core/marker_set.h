#pragma once
// The marker set: names, the segment each marker is fixed to and its offset there. Loaded from
// one data file (models/markers.yaml) that every stage reads.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace mocap {

// One marker: a label, the segment (body) it sits on and its centre in that segment's frame.
struct MarkerSpec {
  std::string name;
  std::string body;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // metres, reference (1.70 m) figure
};

// A named list of markers of one sphere diameter.
struct MarkerSet {
  std::string name;
  double diameter_m = 0.025;
  std::vector<MarkerSpec> markers;

  // Reads a marker-set YAML file; bad content is an InputError naming file, line and key.
  static MarkerSet Load(const std::string& path);
  // Index of the marker with this name, or -1.
  int Find(const std::string& marker_name) const;
  int size() const { return static_cast<int>(markers.size()); }
};

}  // namespace mocap
