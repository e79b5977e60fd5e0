#include "io/c3d.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <unordered_set>
#include <utility>
#include <vector>

#include "core/error.h"
#include "io/c3d_layout.h"
#include "io/marker_recording_text.h"

namespace mocap::io {
namespace {

using c3d_layout::kBlock;
using c3d_layout::kPointFormat;
constexpr int kEventLabelKey = 0x3039;       // header word 150: four-character event labels
constexpr int kMaxLabelChars = 127;          // keeps 255 labels within one record's 16-bit offset
constexpr size_t kLabelsPerParameter = 255;  // a dimension is one byte: LABELS2, LABELS3... beyond
constexpr int kMaskCameras = 7;              // bit 7 of the high byte is the word's sign

// --- Writing ---------------------------------------------------------------------------------

// Appends numbers in the processor's byte order and float format.
class Encoder {
 public:
  explicit Encoder(C3dProcessor processor) : processor_(processor) {}

  void U8(int v) { out_.push_back(static_cast<char>(v & 0xff)); }
  void I16(int v) {
    const uint16_t u = static_cast<uint16_t>(v & 0xffff);
    if (processor_ == C3dProcessor::kMips) {
      U8(u >> 8);
      U8(u);
    } else {
      U8(u);
      U8(u >> 8);
    }
  }
  void F32(float f) {
    if (processor_ == C3dProcessor::kDec) {
      // DEC F_floating: the IEEE bits of 4 f (exponent bias 128, hidden bit 0.1), its two
      // 16-bit halves swapped.
      const uint32_t u = std::bit_cast<uint32_t>(f * 4.0f);
      U8(u >> 16);
      U8(u >> 24);
      U8(u);
      U8(u >> 8);
      return;
    }
    const uint32_t u = std::bit_cast<uint32_t>(f);
    if (processor_ == C3dProcessor::kMips) {
      U8(u >> 24);
      U8(u >> 16);
      U8(u >> 8);
      U8(u);
    } else {
      U8(u);
      U8(u >> 8);
      U8(u >> 16);
      U8(u >> 24);
    }
  }
  void Text(std::string_view s) { out_.append(s); }
  void PadTo(size_t size) { out_.resize(size, '\0'); }
  size_t size() const { return out_.size(); }
  std::string& bytes() { return out_; }

 private:
  C3dProcessor processor_;
  std::string out_;
};

// Group and parameter records; the last one's next-record offset is 0 (the end).
class ParameterWriter {
 public:
  explicit ParameterWriter(C3dProcessor processor) : e_(processor) {}

  void Group(int id, std::string_view name, std::string_view description) {
    Start(name, -id);
    e_.I16(3 + static_cast<int>(description.size()));
    Description(description);
  }
  void Ints(int group, std::string_view name, const std::vector<int>& values,
            std::string_view description = "") {
    Header(
        group, name, 2,
        values.size() == 1 ? std::vector<int>{} : std::vector<int>{static_cast<int>(values.size())},
        2 * values.size(), description);
    for (int v : values) e_.I16(v);
    Description(description);
  }
  void Float(int group, std::string_view name, float value, std::string_view description = "") {
    Header(group, name, 4, {}, 4, description);
    e_.F32(value);
    Description(description);
  }
  void Text(int group, std::string_view name, std::string_view value,
            std::string_view description = "") {
    Header(group, name, -1, {static_cast<int>(value.size())}, value.size(), description);
    e_.Text(value);
    Description(description);
  }
  // A 2-D character array: `values` padded with spaces to `width`.
  void Texts(int group, std::string_view name, const std::vector<std::string>& values, size_t width,
             std::string_view description = "") {
    Header(group, name, -1, {static_cast<int>(width), static_cast<int>(values.size())},
           width * values.size(), description);
    for (const std::string& v : values) {
      e_.Text(v);
      for (size_t k = v.size(); k < width; ++k) e_.U8(' ');
    }
    Description(description);
  }
  // The records; the caller's section header comes before them.
  std::string Finish() {
    if (last_offset_ != std::string::npos) {
      e_.bytes()[last_offset_] = 0;
      e_.bytes()[last_offset_ + 1] = 0;
    }
    return std::move(e_.bytes());
  }

 private:
  void Start(std::string_view name, int id) {
    e_.U8(static_cast<int>(name.size()));
    e_.U8(id);
    e_.Text(name);
    last_offset_ = e_.size();
  }
  void Header(int group, std::string_view name, int type, const std::vector<int>& dims,
              size_t data_bytes, std::string_view description) {
    Start(name, group);
    const size_t offset = 2 + 1 + 1 + dims.size() + data_bytes + 1 + description.size();
    MOCAP_CHECK(offset <= 32767);
    e_.I16(static_cast<int>(offset));
    e_.U8(type);
    e_.U8(static_cast<int>(dims.size()));
    for (int d : dims) {
      MOCAP_CHECK(d >= 0 && d <= 255);
      e_.U8(d);
    }
  }
  void Description(std::string_view description) {
    e_.U8(static_cast<int>(description.size()));
    e_.Text(description);
  }

  Encoder e_;
  size_t last_offset_ = std::string::npos;
};

void CheckStorable(const MarkerRecording& rec) {
  if (const std::string problem = rec.Validate(); !problem.empty()) {
    throw InputError("C3D: cannot write an inconsistent recording: " + problem);
  }
  if (rec.labels.size() > 65535) {
    throw InputError("C3D: " + std::to_string(rec.labels.size()) +
                     " markers, the format holds at most 65535");
  }
  for (const std::string& label : rec.labels) {
    const bool printable =
        std::all_of(label.begin(), label.end(), [](char c) { return c >= 0x20 && c < 0x7f; });
    if (!printable || label.size() > kMaxLabelChars || label.back() == ' ' ||
        label.front() == ' ') {
      throw InputError("C3D: marker label " + internal::Quote(label) +
                       " cannot be stored (printable ASCII, no leading or trailing space, at most "
                       "127 characters)");
    }
  }
  if (rec.first_frame < 0 ||
      rec.first_frame + static_cast<int64_t>(rec.frames.size()) > 0xffffffffLL) {
    throw InputError("C3D: frame ids " + std::to_string(rec.first_frame) + ".." +
                     std::to_string(rec.FrameId(rec.frames.size()) - 1) +
                     " do not fit C3D's frame numbers (1..2^32-1)");
  }
}

// The scale EncodeC3d chooses for data whose largest |coordinate| is max_mm.
double ScaleForLargest(double max_mm, const C3dWriteOptions& options) {
  const double scale = options.integer_storage ? std::max(max_mm / 32000, 0.01)
                                               : std::clamp(max_mm / 32000, 0.01, 0.1);
  return static_cast<float>(scale);  // the value the file holds
}

// A sample's largest |coordinate| in mm as the file holds it, a float (0 when missing): what
// the scale is chosen from, so that a file read and written again chooses the same scale.
double LargestMm(const MarkerSample& s) {
  return s.state != MarkerSampleState::kMissing
             ? static_cast<float>(1000 * s.position_m.cwiseAbs().maxCoeff())
             : 0.0;
}

double ExplicitScale(const C3dWriteOptions& options) {
  if (!std::isfinite(options.scale_mm)) throw InputError("C3D: scale_mm must be finite");
  return static_cast<float>(options.scale_mm);
}

double ChooseScale(const MarkerRecording& rec, const C3dWriteOptions& options) {
  if (options.scale_mm > 0) return ExplicitScale(options);
  double max_mm = 0;
  for (const MarkerRecordingFrame& f : rec.frames) {
    for (const MarkerSample& s : f.markers) max_mm = std::max(max_mm, LargestMm(s));
  }
  return ScaleForLargest(max_mm, options);
}

// The high byte of a measured sample's fourth word: the cameras that saw it.
int CameraMask(const MarkerSample& s) {
  int mask = 0;
  for (int c : s.cameras) {
    if (c < kMaskCameras) mask |= 1 << c;
  }
  return mask;
}

// The fourth word: -1 missing, 0 filled, camera mask << 8 | residual steps when measured.
int FourthWord(MarkerSampleState state, int mask, double residual_mm, double scale_mm) {
  if (state == MarkerSampleState::kMissing) return -1;
  if (state == MarkerSampleState::kFilled) return 0;
  const double steps = std::round(residual_mm / scale_mm);
  const int residual = static_cast<int>(std::clamp(steps, 1.0, 255.0));
  return mask << 8 | residual;
}

// Header (block 1) and parameter blocks of a file of `frames` frames whose first has the rig's
// frame id `first_frame`: the bytes before the data, (DATA_START - 1) blocks.
std::string EncodeHead(const std::vector<std::string>& labels, double rate_hz, int64_t first_frame,
                       int64_t frames, double scale, const C3dWriteOptions& options) {
  const size_t n = labels.size();
  const int64_t first = first_frame + 1;  // C3D frames count from 1
  const int64_t last = first + frames - 1;
  const bool long_range = last > 65535;
  const float stored_scale = static_cast<float>(options.integer_storage ? scale : -scale);

  // The parameter records, with the data's first block (which depends on their size).
  auto parameters = [&](int data_start) {
    ParameterWriter w(options.processor);
    w.Group(1, "POINT", "3D point parameters");
    w.Ints(1, "USED", {static_cast<int>(n)}, "Number of markers");
    w.Float(1, "SCALE", stored_scale, "Negative: float storage; |SCALE|: residual step (mm)");
    w.Float(1, "RATE", static_cast<float>(rate_hz), "Frames per second");
    w.Ints(1, "DATA_START", {data_start}, "First block of the 3D data");
    if (long_range) {
      w.Float(1, "FRAMES", static_cast<float>(frames), "Number of frames");
      w.Float(1, "LONG_FRAMES", static_cast<float>(frames), "Number of frames");
    } else {
      w.Ints(1, "FRAMES", {static_cast<int>(frames)}, "Number of frames");
    }
    size_t width = 1;
    for (const std::string& label : labels) width = std::max(width, label.size());
    for (size_t start = 0, part = 1; start < n || part == 1; start += kLabelsPerParameter, ++part) {
      const size_t stop = std::min(n, start + kLabelsPerParameter);
      const std::vector<std::string> some(labels.begin() + start, labels.begin() + stop);
      const std::string suffix = part == 1 ? "" : std::to_string(part);
      w.Texts(1, "LABELS" + suffix, some, width, "Marker labels");
      w.Texts(1, "DESCRIPTIONS" + suffix, std::vector<std::string>(some.size()), 1,
              "Marker descriptions");
    }
    w.Text(1, "UNITS", "mm", "Units of the coordinates");
    w.Group(2, "ANALOG", "Analog data parameters");
    w.Ints(2, "USED", {0}, "Number of analog channels");
    w.Float(2, "RATE", 0, "Analog samples per second");
    w.Group(3, "TRIAL", "Frame range (32-bit)");
    w.Ints(3, "ACTUAL_START_FIELD",
           {static_cast<int>(first & 0xffff), static_cast<int>(first >> 16)});
    w.Ints(3, "ACTUAL_END_FIELD", {static_cast<int>(last & 0xffff), static_cast<int>(last >> 16)});
    w.Group(4, "MANUFACTURER", "The software that wrote the file");
    w.Text(4, "COMPANY", "mocap");
    w.Text(4, "SOFTWARE", "mocap io/c3d");
    return w.Finish();
  };
  const size_t records = parameters(0).size();
  const size_t parameter_blocks = (4 + records + kBlock - 1) / kBlock;
  if (parameter_blocks > 255) {
    throw InputError("C3D: the labels need " + std::to_string(parameter_blocks) +
                     " parameter blocks, the format holds 255 (fewer or shorter labels)");
  }
  const int data_start = 2 + static_cast<int>(parameter_blocks);

  Encoder e(options.processor);
  // Header (block 1); word k sits at byte 2 (k - 1).
  e.U8(2);
  e.U8(kPointFormat);
  e.I16(static_cast<int>(n));
  e.I16(0);  // analog measurements per frame
  e.I16(long_range ? 1 : static_cast<int>(first));
  e.I16(long_range ? 65535 : static_cast<int>(last));
  e.I16(0);  // max interpolation gap
  e.F32(stored_scale);
  e.I16(data_start);
  e.I16(0);  // analog samples per frame
  e.F32(static_cast<float>(rate_hz));
  e.PadTo(2 * (148 - 1));
  e.I16(0);  // word 148: no label and range section
  e.I16(0);  // word 149: its block
  e.I16(kEventLabelKey);
  e.I16(0);  // word 151: no events
  e.PadTo(kBlock);
  // Parameter section (block 2...).
  e.U8(1);
  e.U8(kPointFormat);
  e.U8(static_cast<int>(parameter_blocks));
  e.U8(83 + static_cast<int>(options.processor));
  e.Text(parameters(data_start));
  e.PadTo(kBlock * (data_start - 1));
  return std::move(e.bytes());
}

// Bytes one point takes in the data: X Y Z and the fourth word.
size_t PointBytes(const C3dWriteOptions& options) { return options.integer_storage ? 8 : 16; }

// Appends one frame's points.
void EncodeFrame(const MarkerRecordingFrame& frame, double scale, const C3dWriteOptions& options,
                 Encoder* e) {
  for (const MarkerSample& s : frame.markers) {
    const bool missing = s.state == MarkerSampleState::kMissing;
    const int word = FourthWord(s.state, CameraMask(s), s.residual_mm, scale);
    for (int a = 0; a < 3; ++a) {
      const double mm = missing ? 0.0 : 1000 * s.position_m[a];
      if (options.integer_storage) {
        const double steps = std::round(mm / scale);
        if (std::abs(steps) > 32767) {
          throw InputError("C3D: a coordinate of " + std::to_string(mm) +
                           " mm does not fit integer storage with scale " + std::to_string(scale) +
                           " mm");
        }
        e->I16(static_cast<int>(steps));
      } else {
        e->F32(static_cast<float>(mm));
      }
    }
    if (options.integer_storage) {
      e->I16(word);
    } else {
      e->F32(static_cast<float>(word));
    }
  }
}

}  // namespace

std::string EncodeC3d(const MarkerRecording& rec, const C3dWriteOptions& options) {
  CheckStorable(rec);
  const double scale = ChooseScale(rec, options);  // mm, as stored (a float)
  Encoder e(options.processor);
  e.Text(EncodeHead(rec.labels, rec.rate_hz, rec.first_frame,
                    static_cast<int64_t>(rec.frames.size()), scale, options));
  for (const MarkerRecordingFrame& frame : rec.frames) EncodeFrame(frame, scale, options, &e);
  e.PadTo((e.size() + kBlock - 1) / kBlock * kBlock);
  return std::move(e.bytes());
}

void WriteC3d(const MarkerRecording& recording, const std::string& path,
              const C3dWriteOptions& options) {
  std::string bytes;
  try {
    bytes = EncodeC3d(recording, options);
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
  internal::WriteWholeFile(path, bytes);
}

// --- Streaming ------------------------------------------------------------------------------

namespace {

// What a measured point's fourth word needs once the scale is known (the scale chosen from the
// data: its residual steps wait for Close).
struct DeferredWord {
  double residual_mm = 0;
  int32_t state = 0;  // MarkerSampleState
  int32_t mask = 0;
};

// A scale for the provisional fourth words of a deferred file (Close writes the real ones).
constexpr double kProvisionalScale = 0.1;

}  // namespace

struct C3dWriter::State {
  std::string path;
  C3dWriteOptions options;
  MarkerRecording
      check;  // rate and labels; frames: the one being appended (validated as a recording)
  bool deferred = false;  // scale from the data: fourth words rewritten by Close
  double scale = 0;       // the explicit scale (deferred: chosen at Close)
  double max_mm = 0;      // largest |coordinate| so far
  std::FILE* file = nullptr;
  std::FILE* words =
      nullptr;  // deferred: a DeferredWord per point, in file order (an unnamed temporary)
  int64_t first_frame = 0, frames = 0;
  size_t head_bytes = 0;  // header and parameter blocks as first written
  bool closed = false;

  ~State() {
    if (file) std::fclose(file);
    if (words) std::fclose(words);
  }
  [[noreturn]] void Fail(const std::string& what) const {
    throw RuntimeFailure(path + ": " + what);
  }
  // Not inlined: GCC 12, inlining the message's concatenation into every caller, warns of a
  // string bound it misreads (-Warray-bounds).
  [[noreturn, gnu::noinline]] void FailIo(const char* doing, const char* what,
                                          const char* hint) const {
    Fail(std::string(doing) + " " + what + hint);
  }
  void Write(std::FILE* f, const void* data, size_t bytes, const char* what) const {
    if (bytes > 0 && std::fwrite(data, 1, bytes, f) != bytes)
      FailIo("cannot write", what, " (disk full?)");
  }
  void Read(std::FILE* f, void* data, size_t bytes, const char* what) const {
    if (bytes > 0 && std::fread(data, 1, bytes, f) != bytes) FailIo("cannot read back", what, "");
  }
  void Seek(std::FILE* f, long offset) const {
    if (std::fseek(f, offset, SEEK_SET) != 0) Fail("cannot seek");
  }
  void Open(int64_t first);
  void AppendFrame(const MarkerRecordingFrame& frame);
  void Finish();
  void Rewrite(const std::string& head, size_t frame_bytes);
};

C3dWriter::C3dWriter(const std::string& path, double rate_hz, std::vector<std::string> labels,
                     const C3dWriteOptions& options)
    : state_(std::make_unique<State>()) {
  State& st = *state_;
  st.path = path;
  st.options = options;
  st.check = MarkerRecording{rate_hz, 0, std::move(labels), {}};
  try {
    CheckStorable(st.check);
    st.deferred = !(options.scale_mm > 0);
    if (st.deferred && options.integer_storage) {
      throw InputError(
          "C3D: integer storage written frame by frame needs scale_mm (its coordinates are in "
          "scale steps)");
    }
    st.scale = st.deferred ? kProvisionalScale : ExplicitScale(options);
    EncodeHead(st.check.labels, rate_hz, 0, 0, st.scale,
               options);  // the labels fit the parameter blocks
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
}

C3dWriter::~C3dWriter() {
  // An unwinding caller (an error, a stop) still leaves a whole file of the frames written.
  try {
    Close();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mocap: %s\n", e.what());
  }
}

void C3dWriter::State::Open(int64_t first) {
  first_frame = first;
  file = std::fopen(path.c_str(), "w+b");
  if (!file) Fail(std::string("cannot open for writing: ") + std::strerror(errno));
  if (deferred) {
    words = std::tmpfile();
    if (!words)
      Fail(std::string("cannot make a temporary file for the residuals: ") + std::strerror(errno));
  }
  const std::string head = EncodeHead(check.labels, check.rate_hz, first_frame, 0, scale, options);
  head_bytes = head.size();
  Write(file, head.data(), head.size(), "the header");
}

void C3dWriter::State::AppendFrame(const MarkerRecordingFrame& frame) {
  Encoder e(options.processor);
  EncodeFrame(frame, scale, options, &e);
  if (deferred) {
    std::vector<DeferredWord> w(frame.markers.size());
    for (size_t m = 0; m < w.size(); ++m) {
      const MarkerSample& s = frame.markers[m];
      w[m] = {s.residual_mm, static_cast<int32_t>(s.state), CameraMask(s)};
    }
    Write(words, w.data(), w.size() * sizeof(DeferredWord), "the residuals");
  }
  Write(file, e.bytes().data(), e.size(), "a frame");
  for (const MarkerSample& s : frame.markers) max_mm = std::max(max_mm, LargestMm(s));
  ++frames;
}

void C3dWriter::Append(int64_t frame_id, const MarkerRecordingFrame& frame) {
  State& st = *state_;
  MOCAP_CHECK(!st.closed);
  try {
    if (st.file && frame_id < st.first_frame + st.frames) {
      throw InputError("C3D: frame " + std::to_string(frame_id) + " after frame " +
                       std::to_string(st.first_frame + st.frames - 1) +
                       " (frames are consecutive)");
    }
    st.check.first_frame = frame_id;
    st.check.frames.assign(1, frame);
    CheckStorable(st.check);  // the frame, and its id within C3D's 32-bit frame numbers
    if (!st.file) st.Open(frame_id);
    // Ids skipped (sets the cameras lost) are frames of missing markers, as MarkerRecording keeps
    // them.
    if (st.first_frame + st.frames < frame_id) {
      MarkerRecordingFrame gap;
      gap.markers.resize(st.check.labels.size());
      while (st.first_frame + st.frames < frame_id) st.AppendFrame(gap);
    }
    st.AppendFrame(frame);
  } catch (const InputError& e) {
    throw InputError(st.path + ": " + e.what());
  }
}

int64_t C3dWriter::frames() const { return state_->frames; }

void C3dWriter::Close() {
  State& st = *state_;
  if (st.closed) return;
  st.closed = true;
  if (st.file) st.Finish();
}

void C3dWriter::State::Finish() {
  const double final_scale = deferred ? ScaleForLargest(max_mm, options) : scale;
  const std::string head =
      EncodeHead(check.labels, check.rate_hz, first_frame, frames, final_scale, options);
  const size_t frame_bytes = check.labels.size() * PointBytes(options);
  if (deferred || head.size() != head_bytes) {
    Rewrite(head, frame_bytes);
    return;
  }
  // The frame range and counts go into the header and parameters written at the start.
  Seek(file, 0);
  Write(file, head.data(), head.size(), "the header");
  const size_t end = head.size() + static_cast<size_t>(frames) * frame_bytes;
  const std::string pad((kBlock - end % kBlock) % kBlock, '\0');
  Seek(file, static_cast<long>(end));
  Write(file, pad.data(), pad.size(), "the last block");
  if (std::fclose(std::exchange(file, nullptr)) != 0) Fail("cannot close (disk full?)");
}

// The file again, beside it then renamed over it: the real fourth words of a deferred scale, or
// the data moved behind parameters that grew a block (past 65535 frames FRAMES is a float and
// LONG_FRAMES joins it).
void C3dWriter::State::Rewrite(const std::string& head, size_t frame_bytes) {
  const std::string part = path + ".part";
  std::FILE* out = std::fopen(part.c_str(), "wb");
  if (!out) Fail("cannot open " + part + " for writing: " + std::strerror(errno));
  try {
    Write(out, head.data(), head.size(), "the header");
    Seek(file, static_cast<long>(head_bytes));
    if (words) Seek(words, 0);
    const double final_scale = deferred ? ScaleForLargest(max_mm, options) : scale;
    const size_t n = check.labels.size();
    std::string bytes(frame_bytes, '\0');
    std::vector<DeferredWord> w(n);
    for (int64_t f = 0; f < frames; ++f) {
      Read(file, bytes.data(), bytes.size(), "a frame");
      if (deferred) {
        Read(words, w.data(), n * sizeof(DeferredWord), "the residuals");
        for (size_t m = 0; m < n; ++m) {
          Encoder e(options.processor);
          const auto state = static_cast<MarkerSampleState>(w[m].state);
          e.F32(static_cast<float>(FourthWord(state, w[m].mask, w[m].residual_mm, final_scale)));
          bytes.replace(m * 16 + 12, 4, e.bytes());  // float storage: X Y Z, then the word
        }
      }
      Write(out, bytes.data(), bytes.size(), "a frame");
    }
    const size_t end = head.size() + static_cast<size_t>(frames) * frame_bytes;
    const std::string pad((kBlock - end % kBlock) % kBlock, '\0');
    Write(out, pad.data(), pad.size(), "the last block");
  } catch (...) {
    std::fclose(out);
    std::remove(part.c_str());
    throw;
  }
  if (std::fclose(out) != 0) Fail("cannot close " + part + " (disk full?)");
  std::fclose(std::exchange(file, nullptr));
  if (words) std::fclose(std::exchange(words, nullptr));
  if (std::rename(part.c_str(), path.c_str()) != 0)
    Fail("cannot rename " + part + " over it: " + std::strerror(errno));
}

}  // namespace mocap::io
