#include "io/detections_file.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "core/error.h"

namespace mocap::io {
namespace {

constexpr const char* kDetectionsHeader = "frame,camera,u_px,v_px,merged";

}  // namespace

void WriteDetections(const std::vector<recon::ObservationFrame>& frames, const recon::Rig& rig,
                     const std::string& path) {
  std::ofstream out(path);
  if (!out) throw RuntimeFailure(path + ": cannot write detections");
  out.precision(10);
  out << kDetectionsHeader << "\n";
  for (const recon::ObservationFrame& f : frames) {
    for (size_t c = 0; c < f.cameras.size() && c < rig.cameras.size(); ++c) {
      for (const recon::ImagePoint& p : f.cameras[c]) {
        out << f.frame_id << "," << rig.cameras[c].name << "," << p.pixel.x() << "," << p.pixel.y()
            << "," << (p.merged ? 1 : 0) << "\n";
      }
    }
  }
  if (!out) throw RuntimeFailure(path + ": write failed");
}

std::vector<recon::ObservationFrame> ReadDetections(const std::string& path,
                                                    const recon::Rig& rig) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open detections file");
  std::map<std::string, int> index;
  for (size_t c = 0; c < rig.cameras.size(); ++c) index[rig.cameras[c].name] = static_cast<int>(c);
  std::string line;
  const std::string header = kDetectionsHeader;
  if (!std::getline(in, line) ||
      (line != header &&
       !(line.size() == header.size() + 1 && line.starts_with(header) && line.back() == '\r'))) {
    throw InputError(path + ":1: not a detections file (expected the header '" + kDetectionsHeader +
                     "')");
  }
  std::vector<recon::ObservationFrame> frames;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::string where = path + ":" + std::to_string(line_no) + ": ";
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (cells.size() != 5)
      throw InputError(where + "expected 5 columns (" + kDetectionsHeader + "), got " +
                       std::to_string(cells.size()));
    int64_t frame = 0;
    const auto fr = std::from_chars(cells[0].data(), cells[0].data() + cells[0].size(), frame);
    if (fr.ec != std::errc() || fr.ptr != cells[0].data() + cells[0].size())
      throw InputError(where + "frame: not an integer: '" + cells[0] + "'");
    const auto cam = index.find(cells[1]);
    if (cam == index.end()) throw InputError(where + "camera '" + cells[1] + "' is not in the rig");
    double uv[2];
    for (int k = 0; k < 2; ++k) {
      size_t used = 0;
      try {
        uv[k] = std::stod(cells[2 + k], &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != cells[2 + k].size() || !std::isfinite(uv[k])) {
        throw InputError(where + (k == 0 ? "u_px" : "v_px") + ": not a number: '" + cells[2 + k] +
                         "'");
      }
    }
    if (cells[4] != "0" && cells[4] != "1")
      throw InputError(where + "merged: expected 0 or 1, got '" + cells[4] + "'");
    if (frames.empty() || frames.back().frame_id != frame) {
      if (!frames.empty() && frame < frames.back().frame_id) {
        throw InputError(where + "frame " + std::to_string(frame) + " comes after frame " +
                         std::to_string(frames.back().frame_id));
      }
      frames.push_back({frame, std::vector<std::vector<recon::ImagePoint>>(rig.cameras.size())});
    }
    frames.back().cameras[cam->second].push_back({Eigen::Vector2d(uv[0], uv[1]), cells[4] == "1"});
  }
  return frames;
}

}  // namespace mocap::io
