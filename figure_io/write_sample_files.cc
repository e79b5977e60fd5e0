// figure_sample_files OUT_DIR [MARKERS_YAML]: writes the sample motion (figure_io/sample_motion.h)
// of the reference figure as OUT_DIR/figure.bvh and OUT_DIR/figure.glb, and what a reader must
// find in them as OUT_DIR/expected.json, for the Blender import check (tests/blender/).
//
// expected.json: in the files' axes (Y up, file (x, y, z) = world (y, z, x)) and metres:
//   {"rate_hz", "frames", "bvh_units_per_metre",
//    "samples": [{"frame": f, "segments": {NAME: {"position": [x, y, z],
//                                                  "rotation_wxyz": [w, x, y, z]}},
//                 "markers": {NAME: [x, y, z] or null (hidden)}}]}
// rotation_wxyz is world_from_segment; in the zero pose every segment is parallel to the axes.

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "figure_io/bvh_writer.h"
#include "figure_io/gltf_writer.h"
#include "figure_io/sample_motion.h"

namespace {

using nlohmann::json;
using namespace mocap;

json Array(const Eigen::Vector3d& v) { return {v.y(), v.z(), v.x()}; }  // to the files' axes

json Rotation(const Eigen::Quaterniond& world_from_segment) {
  Eigen::Matrix3d c;
  c << 0, 1, 0, 0, 0, 1, 1, 0, 0;
  const Eigen::Quaterniond q(c * world_from_segment.toRotationMatrix() * c.transpose());
  return {q.w(), q.x(), q.y(), q.z()};
}

int Main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::cerr << "usage: figure_sample_files OUT_DIR [MARKERS_YAML]\n";
    return 2;
  }
  const std::string out = argv[1];
  const char* root = std::getenv("MOCAP_ROOT");
  const std::string markers_file =
      argc == 3 ? argv[2] : std::string(root != nullptr ? root : ".") + "/models/markers.yaml";
  const ik::Figure figure = ik::Figure::Reference(MarkerSet::Load(markers_file));

  constexpr double kRate = 120;
  constexpr int kFrames = 240;
  std::vector<ik::Pose> poses = figure_io::SamplePoses(figure, kFrames, kRate);
  for (int f = 100; f < 104; ++f) poses[f] = ik::Pose{};  // not solved: the files repeat frame 99
  const figure_io::MarkerTracks markers = figure_io::SampleMarkers(figure, poses);

  std::filesystem::create_directories(out);
  const figure_io::BvhOptions bvh;
  figure_io::WriteBvh(out + "/figure.bvh", figure, poses, kRate, bvh);
  figure_io::WriteGlb(out + "/figure.glb", figure, poses, kRate, markers);

  json expected = {
      {"rate_hz", kRate}, {"frames", kFrames}, {"bvh_units_per_metre", bvh.units_per_metre}};
  json samples = json::array();
  for (const int f : {0, 1, 29, 77, 99, 101, 160, kFrames - 1}) {
    int shown = f;
    while (poses[shown].rotation.empty()) --shown;
    const ik::PoseInWorld w = figure.Place(poses[shown]);
    json segments = json::object(), marker_positions = json::object();
    for (size_t s = 0; s < figure.segments.size(); ++s) {
      segments[figure.segments[s].name] = {{"position", Array(w.joint_centre[s])},
                                           {"rotation_wxyz", Rotation(w.rotation[s])}};
    }
    for (size_t m = 0; m < markers.names.size(); ++m) {
      const figure_io::MarkerSample& sample = markers.frames[f][m];
      marker_positions[markers.names[m]] = sample.present ? Array(sample.position) : json(nullptr);
    }
    samples.push_back({{"frame", f}, {"segments", segments}, {"markers", marker_positions}});
  }
  expected["samples"] = samples;
  std::ofstream file(out + "/expected.json");
  file << expected.dump(1) << "\n";
  if (!file) throw RuntimeFailure(out + "/expected.json: write failed");
  std::cout << "wrote " << out << "/figure.bvh, figure.glb, expected.json\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Main(argc, argv);
  } catch (const mocap::InputError& e) {
    std::cerr << "figure_sample_files: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "figure_sample_files: " << e.what() << "\n";
    return 1;
  }
}
