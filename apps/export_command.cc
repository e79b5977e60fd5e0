#include "apps/export_command.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.h"
#include "core/marker_set.h"
#include "figure_io/bvh_writer.h"
#include "figure_io/gltf_writer.h"
#include "ik/subject.h"
#include "io/c3d.h"
#include "io/marker_file.h"
#include "io/markers_csv.h"
#include "io/trc.h"

namespace mocap::apps {
namespace {

namespace fs = std::filesystem;

// The frame rate of a run folder (metrics.json's fps).
double RunRate(const std::string& folder) {
  const std::string path = folder + "/metrics.json";
  std::ifstream in(path);
  if (!in)
    throw InputError(path + ": cannot be read (is '" + folder + "' a folder `mocap run` wrote?)");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": not valid JSON: " + e.what());
  }
  if (!j.contains("fps") || !j["fps"].is_number() || !(j["fps"].get<double>() > 0)) {
    throw InputError(path + ": no positive 'fps' (written by an older mocap? give --rate)");
  }
  return j["fps"].get<double>();
}

io::MarkerRecording ReadMarkers(const ExportArgs& a) {
  if (fs::is_directory(a.input)) {
    return io::ReadMarkersCsv(a.input + "/markers.csv",
                              a.rate_hz > 0 ? a.rate_hz : RunRate(a.input));
  }
  if (!io::IsMarkerFile(a.input)) {
    throw InputError(
        a.input +
        ": expected a run folder, a .c3d, a .trc or a markers .csv (extensions in any case)");
  }
  std::vector<std::string> warnings;
  io::MarkerRecording recording = io::ReadMarkerFile(a.input, {a.rate_hz, a.strict}, &warnings);
  for (const std::string& w : warnings) std::fprintf(stderr, "mocap: warning: %s\n", w.c_str());
  return recording;
}

// joints.csv: frame, the figure's DOF in Figure::DofNames order, residual_rms_mm.
struct JointRows {
  std::vector<int64_t> frame;
  std::vector<std::vector<double>> dofs;
};

JointRows ReadJoints(const std::string& path, const ik::Figure& figure) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot be read");
  std::string line;
  std::getline(in, line);
  std::string expected = "frame";
  for (const std::string& name : figure.DofNames()) expected += "," + name;
  expected += ",residual_rms_mm";
  if (line != expected)
    throw InputError(path + ":1: header is not the figure's: expected '" + expected + "'");
  JointRows rows;
  const size_t columns = figure.DofNames().size() + 2;
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    std::vector<double> values;
    std::stringstream cells(line);
    std::string cell;
    while (std::getline(cells, cell, ',')) {
      double v = 0;
      const auto [end, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
      if (ec != std::errc() || end != cell.data() + cell.size() || !std::isfinite(v)) {
        throw InputError(path + ":" + std::to_string(number) + ": '" + cell + "' is not a number");
      }
      values.push_back(v);
    }
    if (values.size() != columns) {
      throw InputError(path + ":" + std::to_string(number) + ": " + std::to_string(values.size()) +
                       " columns, expected " + std::to_string(columns));
    }
    const auto frame = static_cast<int64_t>(values[0]);
    if (!rows.frame.empty() && frame <= rows.frame.back()) {
      throw InputError(path + ":" + std::to_string(number) + ": frame " + std::to_string(frame) +
                       " after " + std::to_string(rows.frame.back()));
    }
    rows.frame.push_back(frame);
    rows.dofs.emplace_back(values.begin() + 1, values.end() - 1);
  }
  if (rows.frame.empty()) throw InputError(path + ": no frames");
  return rows;
}

}  // namespace

figure_io::MarkerTracks MarkerTracksOf(const io::MarkerRecording& recording) {
  figure_io::MarkerTracks tracks;
  tracks.names = recording.labels;
  for (const io::MarkerRecordingFrame& frame : recording.frames) {
    std::vector<figure_io::MarkerSample> row;
    for (const io::MarkerSample& m : frame.markers)
      row.push_back({m.position_m, m.state != io::MarkerSampleState::kMissing});
    tracks.frames.push_back(std::move(row));
  }
  return tracks;
}

int Export(const ExportArgs& a) {
  const std::string& f = a.format;
  if (f == "c3d" || f == "trc" || f == "csv") {
    const io::MarkerRecording recording = ReadMarkers(a);
    if (f == "c3d") io::WriteC3d(recording, a.out);
    if (f == "trc") io::WriteTrc(recording, a.out);
    if (f == "csv") io::WriteMarkersCsv(recording, a.out);
    std::printf("%s: %zu frames of %zu markers at %.6g Hz\n", a.out.c_str(),
                recording.frames.size(), recording.labels.size(), recording.rate_hz);
    return 0;
  }
  if (f != "bvh" && f != "glb")
    throw InputError("--format: expected c3d, trc, csv, bvh or glb, got '" + f + "'");
  if (!fs::is_directory(a.input))
    throw InputError(a.input + ": the figure (--format " + f + ") needs a run folder");
  const ik::SubjectCalibration subject =
      ik::LoadSubject(a.input + "/subject.yaml", MarkerSet::Load(a.marker_set));
  const JointRows joints = ReadJoints(a.input + "/joints.csv", subject.figure);
  const io::MarkerRecording markers = ReadMarkers(a);
  // One pose per marker frame; frames the figure was not solved for stay empty (the writers
  // hold the previous pose there).
  std::vector<ik::Pose> poses(markers.frames.size());
  for (size_t i = 0; i < joints.frame.size(); ++i) {
    const int64_t index = joints.frame[i] - markers.first_frame;
    if (index < 0 || index >= static_cast<int64_t>(poses.size())) {
      throw InputError(a.input + "/joints.csv: frame " + std::to_string(joints.frame[i]) +
                       " is not in markers.csv");
    }
    poses[static_cast<size_t>(index)] = ik::Pose::FromDofs(subject.figure, joints.dofs[i]);
  }
  if (f == "bvh") {
    figure_io::WriteBvh(a.out, subject.figure, poses, markers.rate_hz);
  } else {
    figure_io::WriteGlb(a.out, subject.figure, poses, markers.rate_hz, MarkerTracksOf(markers));
  }
  std::printf("%s: %zu frames (%zu solved) of the figure at %.6g Hz\n", a.out.c_str(), poses.size(),
              joints.frame.size(), markers.rate_hz);
  return 0;
}

}  // namespace mocap::apps
