#include "io/c3d.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <unordered_set>
#include <utility>
#include <vector>

#include "core/error.h"
#include "io/marker_recording_text.h"

namespace mocap::io {
namespace {

constexpr size_t kBlock = 512;
constexpr uint8_t kPointFormat = 0x50;  // 'P': frames of 3D points (and analog samples)
constexpr int kEventLabelKey = 0x3039;  // header word 150: four-character event labels
constexpr int kMaxLabelChars = 127;     // keeps 255 labels within one record's 16-bit offset
constexpr size_t kLabelsPerParameter = 255;  // a dimension is one byte: LABELS2, LABELS3... beyond
constexpr int kMaskCameras = 7;         // bit 7 of the high byte is the word's sign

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
  void Ints(int group, std::string_view name, const std::vector<int>& values, std::string_view description = "") {
    Header(group, name, 2, values.size() == 1 ? std::vector<int>{} : std::vector<int>{static_cast<int>(values.size())},
           2 * values.size(), description);
    for (int v : values) e_.I16(v);
    Description(description);
  }
  void Float(int group, std::string_view name, float value, std::string_view description = "") {
    Header(group, name, 4, {}, 4, description);
    e_.F32(value);
    Description(description);
  }
  void Text(int group, std::string_view name, std::string_view value, std::string_view description = "") {
    Header(group, name, -1, {static_cast<int>(value.size())}, value.size(), description);
    e_.Text(value);
    Description(description);
  }
  // A 2-D character array: `values` padded with spaces to `width`.
  void Texts(int group, std::string_view name, const std::vector<std::string>& values, size_t width,
             std::string_view description = "") {
    Header(group, name, -1, {static_cast<int>(width), static_cast<int>(values.size())}, width * values.size(), description);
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
  void Header(int group, std::string_view name, int type, const std::vector<int>& dims, size_t data_bytes,
              std::string_view description) {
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
    throw InputError("C3D: " + std::to_string(rec.labels.size()) + " markers, the format holds at most 65535");
  }
  for (const std::string& label : rec.labels) {
    const bool printable = std::all_of(label.begin(), label.end(), [](char c) { return c >= 0x20 && c < 0x7f; });
    if (!printable || label.size() > kMaxLabelChars || label.back() == ' ' || label.front() == ' ') {
      throw InputError("C3D: marker label " + internal::Quote(label) +
                       " cannot be stored (printable ASCII, no leading or trailing space, at most 127 characters)");
    }
  }
  if (rec.first_frame < 0 || rec.first_frame + static_cast<int64_t>(rec.frames.size()) > 0xffffffffLL) {
    throw InputError("C3D: frame ids " + std::to_string(rec.first_frame) + ".." +
                     std::to_string(rec.FrameId(rec.frames.size()) - 1) + " do not fit C3D's frame numbers (1..2^32-1)");
  }
}

// The scale EncodeC3d chooses for data whose largest |coordinate| is max_mm.
double ScaleForLargest(double max_mm, const C3dWriteOptions& options) {
  const double scale = options.integer_storage ? std::max(max_mm / 32000, 0.01) : std::clamp(max_mm / 32000, 0.01, 0.1);
  return static_cast<float>(scale);  // the value the file holds
}

// A sample's largest |coordinate| in mm (0 when missing): what the scale is chosen from.
double LargestMm(const MarkerSample& s) {
  return s.state != MarkerSampleState::kMissing ? 1000 * s.position_m.cwiseAbs().maxCoeff() : 0.0;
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
std::string EncodeHead(const std::vector<std::string>& labels, double rate_hz, int64_t first_frame, int64_t frames,
                       double scale, const C3dWriteOptions& options) {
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
      w.Texts(1, "DESCRIPTIONS" + suffix, std::vector<std::string>(some.size()), 1, "Marker descriptions");
    }
    w.Text(1, "UNITS", "mm", "Units of the coordinates");
    w.Group(2, "ANALOG", "Analog data parameters");
    w.Ints(2, "USED", {0}, "Number of analog channels");
    w.Float(2, "RATE", 0, "Analog samples per second");
    w.Group(3, "TRIAL", "Frame range (32-bit)");
    w.Ints(3, "ACTUAL_START_FIELD", {static_cast<int>(first & 0xffff), static_cast<int>(first >> 16)});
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
void EncodeFrame(const MarkerRecordingFrame& frame, double scale, const C3dWriteOptions& options, Encoder* e) {
  for (const MarkerSample& s : frame.markers) {
    const bool missing = s.state == MarkerSampleState::kMissing;
    const int word = FourthWord(s.state, CameraMask(s), s.residual_mm, scale);
    for (int a = 0; a < 3; ++a) {
      const double mm = missing ? 0.0 : 1000 * s.position_m[a];
      if (options.integer_storage) {
        const double steps = std::round(mm / scale);
        if (std::abs(steps) > 32767) {
          throw InputError("C3D: a coordinate of " + std::to_string(mm) + " mm does not fit integer storage with scale " +
                           std::to_string(scale) + " mm");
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

// --- Reading ---------------------------------------------------------------------------------

// Bounds-checked numbers at byte offsets, in the file's byte order.
class Bytes {
 public:
  Bytes(std::string_view data, const std::string& name) : data_(data), name_(name) {}
  void set_processor(C3dProcessor p) { processor_ = p; }
  size_t size() const { return data_.size(); }

  std::string At(size_t offset) const { return name_ + ": byte " + std::to_string(offset) + ": "; }
  // InputError unless [offset, offset + n) is inside the file.
  void Need(size_t offset, uint64_t n, const std::string& what) const {
    if (offset > data_.size() || n > data_.size() - offset) {
      throw InputError(At(offset) + what + " (" + std::to_string(n) + " bytes) runs past the end of the file (" +
                       std::to_string(data_.size()) + " bytes): truncated?");
    }
  }
  uint8_t U8(size_t offset) const {
    Need(offset, 1, "a byte");
    return static_cast<uint8_t>(data_[offset]);
  }
  int8_t I8(size_t offset) const { return static_cast<int8_t>(U8(offset)); }
  uint16_t U16(size_t offset) const {
    Need(offset, 2, "a 16-bit word");
    const uint16_t a = U8Raw(offset), b = U8Raw(offset + 1);
    return processor_ == C3dProcessor::kMips ? static_cast<uint16_t>(a << 8 | b) : static_cast<uint16_t>(b << 8 | a);
  }
  int16_t I16(size_t offset) const { return static_cast<int16_t>(U16(offset)); }
  float F32(size_t offset) const {
    Need(offset, 4, "a float");
    const uint32_t b0 = U8Raw(offset), b1 = U8Raw(offset + 1), b2 = U8Raw(offset + 2), b3 = U8Raw(offset + 3);
    switch (processor_) {
      case C3dProcessor::kMips: return std::bit_cast<float>(b0 << 24 | b1 << 16 | b2 << 8 | b3);
      case C3dProcessor::kDec: return std::bit_cast<float>(b2 | b3 << 8 | b0 << 16 | b1 << 24) / 4.0f;
      case C3dProcessor::kIntel: break;
    }
    return std::bit_cast<float>(b0 | b1 << 8 | b2 << 16 | b3 << 24);
  }
  std::string_view Text(size_t offset, size_t n) const {
    Need(offset, n, "text");
    return data_.substr(offset, n);
  }

 private:
  uint8_t U8Raw(size_t offset) const { return static_cast<uint8_t>(data_[offset]); }

  std::string_view data_;
  const std::string& name_;
  C3dProcessor processor_ = C3dProcessor::kIntel;
};

struct Parameter {
  int group_id = 0;
  std::string group;  // resolved after the walk (groups may follow their parameters)
  std::string name;
  int type = 0;       // -1 char, 1 byte, 2 int16, 4 float
  std::vector<int> dims;
  size_t count = 0;   // elements: the product of dims (1 when scalar)
  size_t data = 0;    // byte offset of the values
  size_t record = 0;  // byte offset of the record, for messages
};

std::string Upper(std::string_view s) {
  std::string u(s);
  for (char& c : u) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return u;
}

std::string TrimPadding(std::string_view s) {
  const size_t last = s.find_last_not_of(std::string_view(" \0", 2));
  if (last == std::string_view::npos) return "";
  s = s.substr(0, last + 1);
  return std::string(s.substr(std::min(s.find_first_not_of(' '), s.size())));
}

class Parameters {
 public:
  Parameters(const Bytes& bytes, size_t start, size_t end) : b_(bytes) { Walk(start, end); }

  const Parameter* Find(std::string_view group, std::string_view name) const {
    for (const Parameter& p : params_) {
      if (p.group == group && p.name == name) return &p;
    }
    return nullptr;
  }
  // Element i as a number; a 16-bit integer read as unsigned where the guide says so.
  double Number(const Parameter& p, size_t i, bool unsigned16 = false) const {
    const std::string what = p.group + ":" + p.name;
    if (i >= p.count) throw InputError(b_.At(p.record) + what + " has " + std::to_string(p.count) + " values, expected more");
    switch (p.type) {
      case 1: return b_.U8(p.data + i);
      case 2: return unsigned16 ? b_.U16(p.data + 2 * i) : b_.I16(p.data + 2 * i);
      case 4: return b_.F32(p.data + 4 * i);
      default: throw InputError(b_.At(p.record) + what + " is text, expected a number");
    }
  }
  // A character parameter's strings: dims [length, count...] (one string when 1-D).
  std::vector<std::string> Strings(const Parameter& p) const {
    if (p.type != -1) throw InputError(b_.At(p.record) + p.group + ":" + p.name + " is not text");
    std::vector<std::string> out;
    const size_t width = p.dims.empty() ? 1 : static_cast<size_t>(p.dims[0]);
    if (width == 0) return out;
    for (size_t k = 0; k * width < p.count; ++k) out.push_back(TrimPadding(b_.Text(p.data + k * width, width)));
    return out;
  }

 private:
  void Walk(size_t pos, size_t end) {
    std::vector<std::pair<int, std::string>> groups;
    while (pos + 2 <= end) {
      const int name_chars = std::abs(static_cast<int>(b_.I8(pos)));  // negative: locked
      const int id = b_.I8(pos + 1);
      if (name_chars == 0 || id == 0) break;  // past the last record
      const std::string at = b_.At(pos) + "parameter record: ";
      const size_t offset_at = pos + 2 + name_chars;
      if (offset_at + 2 > end) throw InputError(at + "runs past the end of the parameter section (byte " + std::to_string(end) + ")");
      const std::string name = Upper(b_.Text(pos + 2, name_chars));
      const int offset = b_.I16(offset_at);
      const size_t body = offset_at + 2;
      if (offset < 0 || (offset > 0 && offset_at + offset < body + 1)) {
        throw InputError(at + "'" + name + "': the offset to the next record (" + std::to_string(offset) + ") points backwards");
      }
      const size_t limit = offset == 0 ? end : offset_at + static_cast<size_t>(offset);
      if (limit > end) {
        throw InputError(at + "'" + name + "': the next record (byte " + std::to_string(limit) +
                         ") lies past the end of the parameter section (byte " + std::to_string(end) + ")");
      }
      auto need = [&](size_t upto, const char* what) {
        if (upto > limit) {
          throw InputError(at + "'" + name + "': its " + what + " runs past " +
                           (offset == 0 ? "the end of the parameter section" : "the start of the next record") +
                           " (byte " + std::to_string(limit) + ")");
        }
      };
      if (id < 0) {
        need(body + 1, "description");
        need(body + 1 + b_.U8(body), "description");
        groups.emplace_back(-id, name);
      } else {
        Parameter p;
        p.group_id = id;
        p.name = name;
        p.record = pos;
        need(body + 2, "type");
        p.type = b_.I8(body);
        const int ndims = b_.U8(body + 1);
        if (p.type != -1 && p.type != 1 && p.type != 2 && p.type != 4) {
          throw InputError(at + "'" + name + "': unknown data type " + std::to_string(p.type) + " (expected -1, 1, 2 or 4)");
        }
        if (ndims > 7) throw InputError(at + "'" + name + "': " + std::to_string(ndims) + " dimensions (at most 7)");
        need(body + 2 + ndims, "dimensions");
        uint64_t count = 1;  // at most 255^7: no overflow
        for (int d = 0; d < ndims; ++d) {
          p.dims.push_back(b_.U8(body + 2 + d));
          count *= static_cast<uint64_t>(p.dims.back());
        }
        p.data = body + 2 + ndims;
        const uint64_t data_bytes = count * static_cast<uint64_t>(std::abs(p.type));
        if (data_bytes > limit - p.data) need(limit + 1, "data");
        p.count = static_cast<size_t>(count);
        need(p.data + data_bytes + 1, "description");
        need(p.data + data_bytes + 1 + b_.U8(p.data + data_bytes), "description");
        params_.push_back(std::move(p));
      }
      if (offset == 0) break;
      pos = limit;
    }
    for (Parameter& p : params_) {
      for (const auto& [id, name] : groups) {
        if (id == p.group_id) p.group = name;
      }
    }
  }

  const Bytes& b_;
  std::vector<Parameter> params_;
};

}  // namespace

std::string EncodeC3d(const MarkerRecording& rec, const C3dWriteOptions& options) {
  CheckStorable(rec);
  const double scale = ChooseScale(rec, options);  // mm, as stored (a float)
  Encoder e(options.processor);
  e.Text(EncodeHead(rec.labels, rec.rate_hz, rec.first_frame, static_cast<int64_t>(rec.frames.size()), scale, options));
  for (const MarkerRecordingFrame& frame : rec.frames) EncodeFrame(frame, scale, options, &e);
  e.PadTo((e.size() + kBlock - 1) / kBlock * kBlock);
  return std::move(e.bytes());
}

void WriteC3d(const MarkerRecording& recording, const std::string& path, const C3dWriteOptions& options) {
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
  MarkerRecording check;   // rate and labels; frames: the one being appended (validated as a recording)
  bool deferred = false;   // scale from the data: fourth words rewritten by Close
  double scale = 0;        // the explicit scale (deferred: chosen at Close)
  double max_mm = 0;       // largest |coordinate| so far
  std::FILE* file = nullptr;
  std::FILE* words = nullptr;  // deferred: a DeferredWord per point, in file order (an unnamed temporary)
  int64_t first_frame = 0, frames = 0;
  size_t head_bytes = 0;   // header and parameter blocks as first written
  bool closed = false;

  ~State() {
    if (file) std::fclose(file);
    if (words) std::fclose(words);
  }
  [[noreturn]] void Fail(const std::string& what) const { throw RuntimeFailure(path + ": " + what); }
  void Write(std::FILE* f, const void* data, size_t bytes, const char* what) const {
    if (bytes > 0 && std::fwrite(data, 1, bytes, f) != bytes) Fail(std::string("cannot write ") + what + " (disk full?)");
  }
  void Read(std::FILE* f, void* data, size_t bytes, const char* what) const {
    if (bytes > 0 && std::fread(data, 1, bytes, f) != bytes) Fail(std::string("cannot read back ") + what);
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
      throw InputError("C3D: integer storage written frame by frame needs scale_mm (its coordinates are in scale steps)");
    }
    st.scale = st.deferred ? kProvisionalScale : ExplicitScale(options);
    EncodeHead(st.check.labels, rate_hz, 0, 0, st.scale, options);  // the labels fit the parameter blocks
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
    if (!words) Fail(std::string("cannot make a temporary file for the residuals: ") + std::strerror(errno));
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
                       std::to_string(st.first_frame + st.frames - 1) + " (frames are consecutive)");
    }
    st.check.first_frame = frame_id;
    st.check.frames.assign(1, frame);
    CheckStorable(st.check);  // the frame, and its id within C3D's 32-bit frame numbers
    if (!st.file) st.Open(frame_id);
    // Ids skipped (sets the cameras lost) are frames of missing markers, as MarkerRecording keeps them.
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
  const std::string head = EncodeHead(check.labels, check.rate_hz, first_frame, frames, final_scale, options);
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
  if (std::rename(part.c_str(), path.c_str()) != 0) Fail("cannot rename " + part + " over it: " + std::strerror(errno));
}

MarkerRecording ReadC3d(const std::string& path) { return ParseC3d(internal::ReadWholeFile(path), path); }

MarkerRecording ParseC3d(std::string_view data, const std::string& name) {
  Bytes b(data, name);
  b.Need(0, kBlock, "the header block");
  const int parameter_block = b.U8(0);
  if (b.U8(1) != kPointFormat) {
    throw InputError(b.At(1) + "not a C3D file of 3D points (second byte " + std::to_string(b.U8(1)) + ", expected 0x50)");
  }
  if (parameter_block < 2) {
    throw InputError(b.At(0) + "the parameter section's block is " + std::to_string(parameter_block) + " (block 1 is the header)");
  }
  const size_t param_start = (parameter_block - 1) * kBlock;
  b.Need(param_start, 4, "the parameter section header");
  const int processor = b.U8(param_start + 3) - 83;
  if (processor < 1 || processor > 3) {
    throw InputError(b.At(param_start + 3) + "unknown processor type " + std::to_string(processor + 83) +
                     " (84 Intel, 85 DEC, 86 MIPS)");
  }
  b.set_processor(static_cast<C3dProcessor>(processor));
  const int parameter_blocks = b.U8(param_start + 2);
  if (parameter_blocks == 0) throw InputError(b.At(param_start + 2) + "the parameter section has 0 blocks");
  b.Need(param_start, static_cast<uint64_t>(parameter_blocks) * kBlock, "the parameter section");
  const Parameters params(b, param_start + 4, param_start + parameter_blocks * kBlock);

  auto number = [&](const char* group, const char* pname, double fallback, bool unsigned16 = false) {
    const Parameter* p = params.Find(group, pname);
    return p ? params.Number(*p, 0, unsigned16) : fallback;
  };
  auto at = [&](const char* group, const char* pname, size_t fallback) {
    const Parameter* p = params.Find(group, pname);
    return p ? b.At(p->record) + group + ":" + pname + " " : b.At(fallback);
  };

  // A count or block number the file gives: a whole number in [0, max].
  auto whole = [&](double v, double max, const std::string& where) {
    if (!(v >= 0 && v <= max) || v != std::floor(v)) throw InputError(where + "is " + std::to_string(v) + ", expected a whole number up to " + std::to_string(static_cast<int64_t>(max)));
    return static_cast<size_t>(v);
  };
  const size_t used = whole(number("POINT", "USED", b.U16(2), true), 65535, at("POINT", "USED", 2));
  const double scale = number("POINT", "SCALE", b.F32(12));
  if (!std::isfinite(scale) || scale == 0) throw InputError(at("POINT", "SCALE", 12) + "is " + std::to_string(scale));
  const bool floats = scale < 0;
  const double rate = number("POINT", "RATE", b.F32(20));
  if (!std::isfinite(rate) || rate <= 0) throw InputError(at("POINT", "RATE", 20) + "is " + std::to_string(rate) + ", not a frame rate");
  const size_t data_block = whole(number("POINT", "DATA_START", b.U16(16), true), 65535, at("POINT", "DATA_START", 16));
  if (data_block <= static_cast<size_t>(parameter_block)) {
    throw InputError(at("POINT", "DATA_START", 16) + "is block " + std::to_string(data_block) +
                     ", not after the parameter section's first block " + std::to_string(parameter_block));
  }
  const size_t data_start = (data_block - 1) * kBlock;

  // Frame count: POINT:FRAMES (unsigned 16-bit, or a float), beyond 65535 POINT:LONG_FRAMES or
  // the TRIAL range; without POINT:FRAMES the header's range.
  // TRIAL:ACTUAL_*_FIELD: two unsigned words, least significant first (the guide's formula
  // multiplies the second by 65535, an evident slip for 65536; they agree below 65536 frames).
  auto trial = [&](const char* pname, int64_t* frame) {
    const Parameter* p = params.Find("TRIAL", pname);
    if (!p || p->type != 2 || p->count < 2) return false;
    *frame = static_cast<int64_t>(params.Number(*p, 0, true)) + 65536 * static_cast<int64_t>(params.Number(*p, 1, true));
    return true;
  };
  int64_t trial_start = 0, trial_end = 0;
  const bool have_trial = trial("ACTUAL_START_FIELD", &trial_start) && trial("ACTUAL_END_FIELD", &trial_end) && trial_end >= trial_start;
  const int64_t header_first = b.U16(6), header_last = b.U16(8);
  double frames_value = static_cast<double>(std::max<int64_t>(0, header_last - header_first + 1));
  if (const Parameter* p = params.Find("POINT", "FRAMES")) {
    frames_value = params.Number(*p, 0, true);
    if (p->type != 4 && frames_value == 65535) {
      if (const Parameter* lp = params.Find("POINT", "LONG_FRAMES")) {
        frames_value = params.Number(*lp, 0);
      } else if (have_trial) {
        frames_value = static_cast<double>(trial_end - trial_start + 1);
      }
    }
  }
  const size_t frames = whole(frames_value, 4294967295.0, at("POINT", "FRAMES", 8));
  const int64_t first = std::max<int64_t>(1, have_trial ? trial_start : header_first);  // no frame 0 in C3D

  // Analog samples are interleaved after each frame's points: their size sets the stride.
  uint64_t analog_per_frame = b.U16(4);
  if (const Parameter* p = params.Find("ANALOG", "USED")) {
    const double channels = static_cast<double>(whole(params.Number(*p, 0, true), 65535, at("ANALOG", "USED", 0)));
    const double analog_rate = number("ANALOG", "RATE", 0);
    const double per_point_frame = analog_rate / rate;
    analog_per_frame = channels == 0 ? 0 : analog_per_frame;
    if (channels > 0 && std::isfinite(per_point_frame) && per_point_frame >= 1 && per_point_frame < 65536 &&
        per_point_frame == std::round(per_point_frame)) {
      analog_per_frame = static_cast<uint64_t>(channels) * static_cast<uint64_t>(per_point_frame);
    }
  }
  const uint64_t word_bytes = floats ? 4 : 2;
  const uint64_t stride = (4 * static_cast<uint64_t>(used) + analog_per_frame) * word_bytes;
  if (stride == 0 && frames > 0) {
    throw InputError(at("POINT", "FRAMES", 8) + "says " + std::to_string(frames) + " frames of no points and no analog data");
  }
  const uint64_t data_bytes = static_cast<uint64_t>(frames) * stride;
  b.Need(data_start, data_bytes,
         "the data section (" + std::to_string(frames) + " frames of " + std::to_string(used) + " points, " +
             std::to_string(stride) + " bytes each)");

  // Labels: POINT:LABELS, then LABELS2, LABELS3... (255 a parameter); padding trimmed.
  MarkerRecording rec;
  rec.rate_hz = rate;
  rec.first_frame = first - 1;
  for (int part = 1; rec.labels.size() < used; ++part) {
    const std::string pname = part == 1 ? "LABELS" : "LABELS" + std::to_string(part);
    const Parameter* p = params.Find("POINT", pname);
    if (!p) break;
    for (std::string& label : params.Strings(*p)) {
      if (rec.labels.size() < used) rec.labels.push_back(std::move(label));
    }
  }
  rec.labels.resize(used);
  std::unordered_set<std::string> seen;
  for (size_t m = 0; m < used; ++m) {
    if (rec.labels[m].empty()) rec.labels[m] = "POINT" + std::to_string(m + 1);  // unnamed: by position
    if (!seen.insert(rec.labels[m]).second) {
      throw InputError(at("POINT", "LABELS", 0) + "names marker '" + rec.labels[m] + "' twice");
    }
  }

  double unit_mm = 1;  // the file's unit, in mm
  if (const Parameter* p = params.Find("POINT", "UNITS")) {
    const std::vector<std::string> units = params.Strings(*p);
    const std::string u = units.empty() ? "" : units[0];
    if (u == "mm" || u.empty()) {
      unit_mm = 1;
    } else if (u == "cm") {
      unit_mm = 10;
    } else if (u == "m") {
      unit_mm = 1000;
    } else {
      throw InputError(b.At(p->record) + "POINT:UNITS '" + u + "': expected mm, cm or m");
    }
  }
  const double unit_m = unit_mm / 1000;
  const double step_mm = std::abs(scale) * unit_mm;  // a residual byte, in mm
  if (!std::isfinite(255 * step_mm)) throw InputError(at("POINT", "SCALE", 12) + "is too large: " + std::to_string(scale));
  const double int_scale_m = scale * unit_m;                // integer storage: a step, in metres

  rec.frames.resize(frames);
  for (size_t f = 0; f < frames; ++f) {
    std::vector<MarkerSample>& markers = rec.frames[f].markers;
    markers.resize(used);
    for (size_t m = 0; m < used; ++m) {
      const size_t at_point = data_start + f * stride + m * 4 * word_bytes;
      double xyz[3];
      int word = 0;
      if (floats) {
        for (int a = 0; a < 3; ++a) xyz[a] = static_cast<double>(b.F32(at_point + 4 * a)) * unit_m;
        const float w = b.F32(at_point + 12);
        if (!(w >= 0)) {
          word = -1;  // negative (or NaN): a gap
        } else if (w > 32767) {
          throw InputError(b.At(at_point + 12) + "frame " + std::to_string(first + f) + ", marker '" + rec.labels[m] +
                           "': residual word " + std::to_string(w) + " is not a 16-bit value");
        } else {
          word = static_cast<int>(w);
        }
      } else {
        for (int a = 0; a < 3; ++a) xyz[a] = b.I16(at_point + 2 * a) * int_scale_m;
        word = b.I16(at_point + 6);
      }
      MarkerSample& s = markers[m];
      if (word < 0 || !std::isfinite(xyz[0]) || !std::isfinite(xyz[1]) || !std::isfinite(xyz[2])) continue;  // missing
      s.position_m = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
      const int residual = word & 0xff, mask = (word >> 8) & 0x7f;
      s.state = residual > 0 ? MarkerSampleState::kMeasured : MarkerSampleState::kFilled;
      s.residual_mm = residual * step_mm;
      for (int c = 0; c < kMaskCameras; ++c) {
        if (mask & (1 << c)) s.cameras.push_back(c);
      }
      s.camera_count = static_cast<int>(s.cameras.size());
    }
  }
  return rec;
}

}  // namespace mocap::io
