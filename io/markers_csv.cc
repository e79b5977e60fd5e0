#include "io/markers_csv.h"

#include <climits>
#include <cstdint>
#include <cstdio>
#include <unordered_map>

#include "core/error.h"
#include "io/marker_recording_text.h"

namespace mocap::io {
namespace {

using internal::ParseDouble;
using internal::ParseInt64;
using internal::Quote;
using internal::Where;

constexpr std::string_view kMarkersHeader = "frame,marker,x_m,y_m,z_m,state,residual_mm,cameras";
constexpr std::string_view kIdsColumn = ",camera_ids";

// The tracker's precision (mocap run printed 10 significant digits): 0.1 um at a metre.
void AppendNumber(double v, std::string* out) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  *out += buf;
}

void CheckLabel(const std::string& path, const std::string& label) {
  if (label.empty() || label.find_first_of(",\"\r\n") != std::string::npos) {
    throw InputError(path + ": marker label " + Quote(label) +
                     " cannot be a markers.csv cell (empty, or has a comma, quote or newline)");
  }
}

void AppendRow(int64_t frame_id, const std::string& label, const MarkerSample& s, bool camera_ids,
               std::string* out) {
  *out += std::to_string(frame_id);
  *out += ',';
  *out += label;
  *out += ',';
  if (s.state == MarkerSampleState::kMissing) {
    *out += ",,,";
  } else {
    for (int a = 0; a < 3; ++a) {
      AppendNumber(s.position_m[a], out);
      *out += ',';
    }
  }
  *out += MarkerSampleStateName(s.state);
  *out += ',';
  AppendNumber(s.residual_mm, out);
  *out += ',';
  *out += std::to_string(s.camera_count);
  if (camera_ids) {
    *out += ',';
    for (size_t c = 0; c < s.cameras.size(); ++c) {
      if (c > 0) *out += ';';
      *out += std::to_string(s.cameras[c]);
    }
  }
  *out += '\n';
}

// One row's sample; `where` is "file:line: ".
MarkerSample ParseSample(const std::vector<std::string_view>& f, bool camera_ids,
                         const std::string& where) {
  MarkerSample s;
  if (!ParseMarkerSampleState(std::string(f[5]), &s.state)) {
    throw InputError(where + "state: expected missing, measured or filled, got " + Quote(f[5]));
  }
  static const char* const kAxis[3] = {"x_m", "y_m", "z_m"};
  for (int a = 0; a < 3; ++a) {
    const std::string_view cell = f[2 + a];
    if (s.state == MarkerSampleState::kMissing && cell.empty()) continue;
    double v = 0;
    if (!ParseDouble(cell, &v)) {
      throw InputError(where + kAxis[a] + ": not a number: " + Quote(cell) +
                       (cell.empty() ? " (only a missing marker has no position)" : ""));
    }
    if (s.state != MarkerSampleState::kMissing) s.position_m[a] = v;
  }
  if (!f[6].empty() && (!ParseDouble(f[6], &s.residual_mm) || s.residual_mm < 0)) {
    throw InputError(where + "residual_mm: expected a number >= 0, got " + Quote(f[6]));
  }
  int64_t count = 0;
  if (!ParseInt64(f[7], &count) || count < 0 || count > INT_MAX) {
    throw InputError(where + "cameras: expected a count >= 0, got " + Quote(f[7]));
  }
  s.camera_count = static_cast<int>(count);
  if (camera_ids && !f[8].empty()) {
    for (std::string_view id : internal::Split(f[8], ';')) {
      int64_t c = 0;
      if (!ParseInt64(id, &c) || c < 0 || c > INT_MAX ||
          (!s.cameras.empty() && c <= s.cameras.back())) {
        throw InputError(where +
                         "camera_ids: expected ascending camera indices separated by ';', got " +
                         Quote(f[8]));
      }
      s.cameras.push_back(static_cast<int>(c));
    }
    if (static_cast<int64_t>(s.cameras.size()) != count) {
      throw InputError(where + "camera_ids lists " + std::to_string(s.cameras.size()) +
                       " cameras, cameras says " + std::to_string(count));
    }
  }
  return s;
}

}  // namespace

MarkersCsvWriter::MarkersCsvWriter(const std::string& path, std::vector<std::string> labels,
                                   bool camera_ids)
    : path_(path), labels_(std::move(labels)), camera_ids_(camera_ids) {
  for (const std::string& label : labels_) CheckLabel(path_, label);
  out_.open(path_, std::ios::binary);
  if (!out_) throw RuntimeFailure(path_ + ": cannot write markers");
  out_ << kMarkersHeader << (camera_ids_ ? kIdsColumn : "") << "\n";
  out_.flush();
  if (!out_) throw RuntimeFailure(path_ + ": write failed");
}

void MarkersCsvWriter::Append(int64_t frame_id, const MarkerRecordingFrame& frame) {
  MOCAP_CHECK(frame.markers.size() == labels_.size());
  std::string rows;
  for (size_t m = 0; m < labels_.size(); ++m)
    AppendRow(frame_id, labels_[m], frame.markers[m], camera_ids_, &rows);
  // Whole rows in one write: an interrupted run leaves no partial frame in the buffer's wake.
  out_.write(rows.data(), static_cast<std::streamsize>(rows.size()));
  if (!out_) throw RuntimeFailure(path_ + ": write failed");
}

void MarkersCsvWriter::Close() {
  out_.close();
  if (!out_) throw RuntimeFailure(path_ + ": write failed");
}

void WriteMarkersCsv(const MarkerRecording& recording, const std::string& path, bool camera_ids) {
  if (const std::string problem = recording.Validate(); !problem.empty()) {
    throw InputError(path + ": cannot write an inconsistent recording: " + problem);
  }
  MarkersCsvWriter writer(path, recording.labels, camera_ids);
  for (size_t k = 0; k < recording.frames.size(); ++k)
    writer.Append(recording.FrameId(k), recording.frames[k]);
  writer.Close();
}

MarkerRecording ReadMarkersCsv(const std::string& path, double rate_hz) {
  return ParseMarkersCsv(internal::ReadWholeFile(path), path, rate_hz);
}

MarkerRecording ParseMarkersCsv(std::string_view text, const std::string& name, double rate_hz) {
  if (!(rate_hz > 0) || rate_hz > 1e9)
    throw InputError(name + ": the frame rate must be positive, not " + std::to_string(rate_hz));
  internal::LineReader lines(text);
  std::string_view line;
  const std::string header(kMarkersHeader),
      header_ids = std::string(kMarkersHeader) + std::string(kIdsColumn);
  if (!lines.Next(&line) || (line != header && line != header_ids)) {
    throw InputError(Where(name, 1) + "not a markers.csv file (expected the header '" + header +
                     "', optionally with '" + std::string(kIdsColumn) + "')");
  }
  const bool camera_ids = line == header_ids;
  const size_t columns = camera_ids ? 9 : 8;

  MarkerRecording rec;
  rec.rate_hz = rate_hz;
  std::unordered_map<std::string, size_t> index;
  std::vector<bool> listed;  // per label: has a row in the current frame
  size_t listed_count = 0;
  bool labels_fixed = false;  // the first frame has ended: it named every marker
  while (lines.Next(&line)) {
    if (line.empty()) continue;
    const std::string where = Where(name, lines.line_number());
    const std::vector<std::string_view> f = internal::Split(line, ',');
    if (f.size() != columns) {
      throw InputError(where + "expected " + std::to_string(columns) + " columns, got " +
                       std::to_string(f.size()));
    }
    int64_t frame = 0;
    if (!ParseInt64(f[0], &frame))
      throw InputError(where + "frame: not an integer: " + Quote(f[0]));
    if (rec.frames.empty() || frame != rec.FrameId(rec.frames.size() - 1)) {
      if (!rec.frames.empty()) {
        const int64_t previous = rec.FrameId(rec.frames.size() - 1);
        if (previous == INT64_MAX || frame != previous + 1) {
          throw InputError(where + "frame " + std::to_string(frame) + " follows frame " +
                           std::to_string(previous) + " (frames are consecutive)");
        }
        if (listed_count != rec.labels.size()) {
          size_t m = 0;
          while (listed[m]) ++m;
          throw InputError(where + "frame " + std::to_string(previous) +
                           " has no row for marker '" + rec.labels[m] +
                           "' (every frame lists every marker)");
        }
        labels_fixed = true;
      } else {
        rec.first_frame = frame;
      }
      rec.frames.push_back({std::vector<MarkerSample>(rec.labels.size())});
      listed.assign(rec.labels.size(), false);
      listed_count = 0;
    }
    const std::string label(f[1]);
    if (label.empty()) throw InputError(where + "marker: empty");
    auto it = index.find(label);
    if (it == index.end()) {
      if (labels_fixed)
        throw InputError(where + "marker '" + label + "' is not in the first frame");
      it = index.emplace(label, rec.labels.size()).first;
      rec.labels.push_back(label);
      rec.frames.back().markers.emplace_back();
      listed.push_back(false);
    }
    if (listed[it->second]) {
      throw InputError(where + "marker '" + label + "' has two rows in frame " +
                       std::to_string(frame));
    }
    listed[it->second] = true;
    ++listed_count;
    rec.frames.back().markers[it->second] = ParseSample(f, camera_ids, where);
  }
  return rec;
}

}  // namespace mocap::io
