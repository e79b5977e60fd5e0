#include "io/trc.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <unordered_set>
#include <utility>

#include "core/error.h"
#include "io/marker_recording_text.h"

namespace mocap::io {
namespace {

using internal::ParseDouble;
using internal::ParseInt64;
using internal::Quote;
using internal::Trim;
using internal::Where;

constexpr const char* kHeaderNames[] = {"DataRate",           "CameraRate",   "NumFrames",
                                        "NumMarkers",         "Units",        "OrigDataRate",
                                        "OrigDataStartFrame", "OrigNumFrames"};

// World (Z up) to the file's axes and back.
Eigen::Vector3d ToFile(const Eigen::Vector3d& p, TrcAxes axes) {
  return axes == TrcAxes::kYUp ? Eigen::Vector3d(p.x(), p.z(), -p.y()) : p;
}
Eigen::Vector3d FromFile(const Eigen::Vector3d& p, TrcAxes axes) {
  return axes == TrcAxes::kYUp ? Eigen::Vector3d(p.x(), -p.z(), p.y()) : p;
}

std::string Number(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string Fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

bool IsNan(std::string_view field) {
  return field == "NaN" || field == "nan" || field == "NAN" || field == "-nan";
}

// The header's values by name (line 2 names, line 3 values).
std::map<std::string, std::string> HeaderValues(std::string_view names_line,
                                                std::string_view values_line) {
  const std::vector<std::string_view> names = internal::Split(names_line, '\t'),
                                      values = internal::Split(values_line, '\t');
  std::map<std::string, std::string> out;
  for (size_t k = 0; k < names.size() && k < values.size(); ++k) {
    if (!Trim(names[k]).empty()) out[std::string(Trim(names[k]))] = std::string(Trim(values[k]));
  }
  return out;
}

}  // namespace

namespace {

void CheckWritable(const MarkerRecording& rec, const TrcOptions& options) {
  if (const std::string problem = rec.Validate(); !problem.empty()) {
    throw InputError("TRC: cannot write an inconsistent recording: " + problem);
  }
  for (const std::string& label : rec.labels) {
    if (label.find_first_of("\t\r\n") != std::string::npos || Trim(label) != label) {
      throw InputError("TRC: marker label " + Quote(label) +
                       " cannot be a TRC field (tab, newline, or edge spaces)");
    }
  }
  if (options.decimals < 0 || options.decimals > 12)
    throw InputError("TRC: decimals must be 0..12");
}

// The lines before the rows: they name the frame count.
std::string FormatHead(const std::vector<std::string>& labels, double rate_hz, int64_t first_frame,
                       size_t frame_count, const std::string& file_name) {
  const std::string rate = Number("%.10g", rate_hz), frames = std::to_string(frame_count);
  std::string out = "PathFileType\t4\t(X/Y/Z)\t" + file_name + "\n";
  for (size_t k = 0; k < std::size(kHeaderNames); ++k)
    out += std::string(k ? "\t" : "") + kHeaderNames[k];
  out += "\n" + rate + "\t" + rate + "\t" + frames + "\t" + std::to_string(labels.size()) +
         "\tmm\t" + rate + "\t" + std::to_string(first_frame + 1) + "\t" + frames + "\n";
  out += "Frame#\tTime";
  for (const std::string& label : labels) out += "\t" + label + "\t\t";
  out += "\n\t";
  for (size_t m = 1; m <= labels.size(); ++m) {
    const std::string k = std::to_string(m);
    out += "\tX" + k + "\tY" + k + "\tZ" + k;
  }
  out += "\n\n";
  return out;
}

void AppendRow(int64_t id, const MarkerRecordingFrame& frame, double rate_hz,
               const TrcOptions& options, std::string* out) {
  *out += std::to_string(id + 1) + "\t" + Number("%.6f", static_cast<double>(id) / rate_hz);
  for (const MarkerSample& s : frame.markers) {
    if (s.state == MarkerSampleState::kMissing) {
      *out += "\t\t\t";
      continue;
    }
    const Eigen::Vector3d p = ToFile(s.position_m, options.axes);
    for (int a = 0; a < 3; ++a) *out += "\t" + Fixed(1000 * p[a], options.decimals);
  }
  *out += "\n";
}

}  // namespace

std::string FormatTrc(const MarkerRecording& rec, const std::string& file_name,
                      const TrcOptions& options) {
  CheckWritable(rec, options);
  std::string out =
      FormatHead(rec.labels, rec.rate_hz, rec.first_frame, rec.frames.size(), file_name);
  for (size_t f = 0; f < rec.frames.size(); ++f)
    AppendRow(rec.FrameId(f), rec.frames[f], rec.rate_hz, options, &out);
  return out;
}

void WriteTrc(const MarkerRecording& recording, const std::string& path,
              const TrcOptions& options) {
  std::string text;
  try {
    text = FormatTrc(recording, std::filesystem::path(path).filename().string(), options);
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
  internal::WriteWholeFile(path, text);
}

// --- Streaming ------------------------------------------------------------------------------

struct TrcWriter::State {
  std::string path;
  TrcOptions options;
  MarkerRecording check;      // rate and labels; frames: the one being appended
  std::FILE* rows = nullptr;  // an unnamed temporary: the header needs the count first
  int64_t first_frame = 0, frames = 0;
  bool closed = false;

  ~State() {
    if (rows) std::fclose(rows);
  }
  [[noreturn]] void Fail(const std::string& what) const {
    throw RuntimeFailure(path + ": " + what);
  }
  void Finish();
};

TrcWriter::TrcWriter(const std::string& path, double rate_hz, std::vector<std::string> labels,
                     const TrcOptions& options)
    : state_(std::make_unique<State>()) {
  state_->path = path;
  state_->options = options;
  state_->check = MarkerRecording{rate_hz, 0, std::move(labels), {}};
  try {
    CheckWritable(state_->check, options);
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
}

TrcWriter::~TrcWriter() {
  try {
    Close();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mocap: %s\n", e.what());
  }
}

void TrcWriter::Append(int64_t frame_id, const MarkerRecordingFrame& frame) {
  State& st = *state_;
  MOCAP_CHECK(!st.closed);
  try {
    if (st.rows && frame_id < st.first_frame + st.frames) {
      throw InputError("TRC: frame " + std::to_string(frame_id) + " after frame " +
                       std::to_string(st.first_frame + st.frames - 1) +
                       " (frames are consecutive)");
    }
    st.check.first_frame = frame_id;
    st.check.frames.assign(1, frame);
    CheckWritable(st.check, st.options);
  } catch (const InputError& e) {
    throw InputError(st.path + ": " + e.what());
  }
  if (!st.rows) {
    st.rows = std::tmpfile();
    if (!st.rows)
      st.Fail(std::string("cannot make a temporary file for the rows: ") + std::strerror(errno));
    st.first_frame = frame_id;
  }
  // Ids skipped (sets the cameras lost) are rows of missing markers, as MarkerRecording keeps them.
  std::string text;
  const MarkerRecordingFrame gap{std::vector<MarkerSample>(st.check.labels.size())};
  for (int64_t id = st.first_frame + st.frames; id <= frame_id; ++id) {
    AppendRow(id, id == frame_id ? frame : gap, st.check.rate_hz, st.options, &text);
  }
  if (std::fwrite(text.data(), 1, text.size(), st.rows) != text.size())
    st.Fail("cannot write the rows (disk full?)");
  st.frames = frame_id + 1 - st.first_frame;
}

int64_t TrcWriter::frames() const { return state_->frames; }

void TrcWriter::Close() {
  State& st = *state_;
  if (st.closed) return;
  st.closed = true;
  if (st.rows) st.Finish();
}

void TrcWriter::State::Finish() {
  std::FILE* out = std::fopen(path.c_str(), "wb");
  if (!out) Fail(std::string("cannot open for writing: ") + std::strerror(errno));
  const std::string head =
      FormatHead(check.labels, check.rate_hz, first_frame, static_cast<size_t>(frames),
                 std::filesystem::path(path).filename().string());
  bool ok = std::fwrite(head.data(), 1, head.size(), out) == head.size() &&
            std::fseek(rows, 0, SEEK_SET) == 0;
  char buffer[1 << 16];
  for (size_t got; ok && (got = std::fread(buffer, 1, sizeof buffer, rows)) > 0;)
    ok = std::fwrite(buffer, 1, got, out) == got;
  ok = !std::ferror(rows) && std::fclose(out) == 0 && ok;
  std::fclose(std::exchange(rows, nullptr));
  if (!ok) Fail("cannot write (disk full?)");
}

MarkerRecording ReadTrc(const std::string& path, const TrcOptions& options) {
  return ParseTrc(internal::ReadWholeFile(path), path, options);
}

namespace {

// A TRC file's lines, each needed one named in the message when the file ends before it.
class TrcLines {
 public:
  TrcLines(std::string_view text, const std::string& name) : lines_(text), name_(name) {}
  std::string_view Next(const char* what) {
    if (!lines_.Next(&line_))
      throw InputError(Where(name_, lines_.line_number() + 1) + "the file ends before " + what);
    return line_;
  }
  bool NextRow(std::string_view* line) { return lines_.Next(line); }
  int line_number() const { return lines_.line_number(); }

 private:
  internal::LineReader lines_;
  std::string_view line_;
  const std::string& name_;
};

// The header's values: rate, counts and units (metres per file unit).
struct TrcHeader {
  double rate_hz = 0;
  int64_t num_frames = 0, num_markers = 0;
  double unit_m = 0.001;
};

TrcHeader ReadTrcHeader(TrcLines* lines, const std::string& name) {
  if (Trim(internal::Split(lines->Next("the PathFileType line"), '\t')[0]) != "PathFileType") {
    throw InputError(Where(name, 1) + "not a TRC file (expected 'PathFileType' first)");
  }
  const std::string_view names_line = lines->Next("the header names");
  const std::string_view values = lines->Next("the header values");
  const int values_line = lines->line_number();
  const std::map<std::string, std::string> header = HeaderValues(names_line, values);
  auto value = [&](const char* key) -> const std::string& {
    const auto it = header.find(key);
    if (it == header.end() || it->second.empty())
      throw InputError(Where(name, values_line) + "no " + key + " in the header");
    return it->second;
  };
  TrcHeader h;
  if (!ParseDouble(value("DataRate"), &h.rate_hz) || h.rate_hz <= 0) {
    throw InputError(Where(name, values_line) + "DataRate: expected a positive number, got " +
                     Quote(value("DataRate")));
  }
  if (!ParseInt64(value("NumFrames"), &h.num_frames) || h.num_frames < 0) {
    throw InputError(Where(name, values_line) + "NumFrames: expected a count, got " +
                     Quote(value("NumFrames")));
  }
  if (!ParseInt64(value("NumMarkers"), &h.num_markers) || h.num_markers < 0) {
    throw InputError(Where(name, values_line) + "NumMarkers: expected a count, got " +
                     Quote(value("NumMarkers")));
  }
  const std::string& units = value("Units");
  if (units == "m") {
    h.unit_m = 1;
  } else if (units == "cm") {
    h.unit_m = 0.01;
  } else if (units != "mm") {
    throw InputError(Where(name, values_line) + "Units: expected mm, cm or m, got " + Quote(units));
  }
  return h;
}

// The marker labels' line (each label once, as many as NumMarkers says) and the X1 Y1 Z1 line.
std::vector<std::string> ReadTrcLabels(TrcLines* lines, const std::string& name,
                                       int64_t num_markers) {
  const std::vector<std::string_view> label_fields =
      internal::Split(lines->Next("the marker labels"), '\t');
  const int labels_line = lines->line_number();
  if (Trim(label_fields[0]) != "Frame#")
    throw InputError(Where(name, labels_line) + "expected 'Frame#' first");
  std::vector<std::string> labels;
  std::unordered_set<std::string> seen;
  for (size_t k = 2; k < label_fields.size(); ++k) {
    const std::string label(Trim(label_fields[k]));
    if (label.empty()) continue;
    if (!seen.insert(label).second)
      throw InputError(Where(name, labels_line) + "marker '" + label + "' appears twice");
    labels.push_back(label);
  }
  if (static_cast<int64_t>(labels.size()) != num_markers) {
    throw InputError(Where(name, labels_line) + std::to_string(labels.size()) +
                     " marker labels, NumMarkers says " + std::to_string(num_markers));
  }
  lines->Next("the X1 Y1 Z1 line");
  return labels;
}

// One row's markers (fields f: Frame#, Time, X Y Z per marker); `where` names the row.
MarkerRecordingFrame ParseTrcMarkers(const std::vector<std::string_view>& f,
                                     const std::vector<std::string>& labels, double unit_m,
                                     const TrcOptions& options, const std::string& where) {
  MarkerRecordingFrame frame;
  frame.markers.resize(labels.size());
  for (size_t m = 0; m < labels.size(); ++m) {
    Eigen::Vector3d p;
    int gaps = 0;
    for (int a = 0; a < 3; ++a) {
      const std::string_view cell = Trim(f[2 + 3 * m + a]);
      if (cell.empty() || IsNan(cell)) {
        ++gaps;
      } else if (!ParseDouble(cell, &p[a])) {
        throw InputError(where + "marker '" + labels[m] + "': not a number: " + Quote(cell));
      }
    }
    if (gaps == 3) continue;  // missing
    if (gaps > 0)
      throw InputError(where + "marker '" + labels[m] + "': some coordinates empty, others not");
    MarkerSample& s = frame.markers[m];
    s.state = MarkerSampleState::kMeasured;
    s.position_m = FromFile(p * unit_m, options.axes);
  }
  return frame;
}

// A data row: as many columns as the labels need (more only if empty), consecutive frame
// numbers, a time; appended to `rec`.
void ReadTrcRow(std::string_view line, const std::string& where, int64_t num_frames, double unit_m,
                const TrcOptions& options, MarkerRecording* rec) {
  if (static_cast<int64_t>(rec->frames.size()) == num_frames) {
    throw InputError(where + "more rows than NumFrames (" + std::to_string(num_frames) + ")");
  }
  const size_t columns = 2 + 3 * rec->labels.size();
  const std::vector<std::string_view> f = internal::Split(line, '\t');
  if (f.size() < columns) {
    throw InputError(where + "expected " + std::to_string(columns) +
                     " columns (Frame#, Time, X Y Z per marker), got " + std::to_string(f.size()));
  }
  for (size_t k = columns; k < f.size(); ++k) {
    if (!Trim(f[k]).empty())
      throw InputError(where + "more than " + std::to_string(columns) + " columns");
  }
  int64_t frame_number = 0;
  if (!ParseInt64(Trim(f[0]), &frame_number) || frame_number <= INT64_MIN + 1 ||
      frame_number == INT64_MAX) {
    throw InputError(where + "Frame#: not an integer: " + Quote(f[0]));
  }
  if (rec->frames.empty()) {
    rec->first_frame = frame_number - 1;
  } else if (frame_number - 1 != rec->FrameId(rec->frames.size())) {
    throw InputError(where + "Frame# " + std::to_string(frame_number) + " follows " +
                     std::to_string(rec->FrameId(rec->frames.size() - 1) + 1) +
                     " (frames are consecutive)");
  }
  double time = 0;
  if (!ParseDouble(Trim(f[1]), &time))
    throw InputError(where + "Time: not a number: " + Quote(f[1]));
  rec->frames.push_back(ParseTrcMarkers(f, rec->labels, unit_m, options, where));
}

}  // namespace

MarkerRecording ParseTrc(std::string_view text, const std::string& name,
                         const TrcOptions& options) {
  TrcLines lines(text, name);
  const TrcHeader header = ReadTrcHeader(&lines, name);
  MarkerRecording rec;
  rec.rate_hz = header.rate_hz;
  rec.labels = ReadTrcLabels(&lines, name, header.num_markers);
  std::string_view line;
  while (lines.NextRow(&line)) {
    if (Trim(line).empty()) continue;
    ReadTrcRow(line, Where(name, lines.line_number()), header.num_frames, header.unit_m, options,
               &rec);
  }
  if (static_cast<int64_t>(rec.frames.size()) != header.num_frames) {
    throw InputError(Where(name, lines.line_number()) + "the file ends after " +
                     std::to_string(rec.frames.size()) + " rows, NumFrames says " +
                     std::to_string(header.num_frames) + ": truncated?");
  }
  return rec;
}

}  // namespace mocap::io
