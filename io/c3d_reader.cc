// Reading C3D files as other systems write them (io/c3d.h says what is read past and how).
#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <unordered_set>
#include <utility>
#include <vector>

#include "core/error.h"
#include "io/c3d.h"
#include "io/c3d_layout.h"
#include "io/marker_recording_text.h"

namespace mocap::io {
namespace {

using c3d_layout::kBlock;
using c3d_layout::kPointFormat;

// Bounds-checked numbers at byte offsets, in the file's byte order.
class Bytes {
 public:
  Bytes(std::string_view data, const std::string& name) : data_(data), name_(name) {}
  void set_processor(C3dProcessor p) { processor_ = p; }
  size_t size() const { return data_.size(); }

  std::string At(size_t offset) const { return name_ + ": byte " + std::to_string(offset) + ": "; }
  // InputError unless [offset, offset + n) is inside the file.
  void Need(size_t offset, uint64_t n, const std::string& what) const {
    if (!Has(offset, n)) {
      throw InputError(At(offset) + what + " (" + std::to_string(n) +
                       " bytes) runs past the end of the file (" + std::to_string(data_.size()) +
                       " bytes): truncated?");
    }
  }
  bool Has(size_t offset, uint64_t n) const {
    return offset <= data_.size() && n <= data_.size() - offset;
  }
  uint8_t U8(size_t offset) const {
    Need(offset, 1, "a byte");
    return static_cast<uint8_t>(data_[offset]);
  }
  int8_t I8(size_t offset) const { return static_cast<int8_t>(U8(offset)); }
  uint16_t U16(size_t offset) const {
    Need(offset, 2, "a 16-bit word");
    const uint16_t a = Raw(offset), b = Raw(offset + 1);
    return processor_ == C3dProcessor::kMips ? static_cast<uint16_t>(a << 8 | b)
                                             : static_cast<uint16_t>(b << 8 | a);
  }
  int16_t I16(size_t offset) const { return static_cast<int16_t>(U16(offset)); }
  float F32(size_t offset) const {
    Need(offset, 4, "a float");
    const uint32_t b0 = Raw(offset), b1 = Raw(offset + 1), b2 = Raw(offset + 2),
                   b3 = Raw(offset + 3);
    switch (processor_) {
      case C3dProcessor::kMips:
        return std::bit_cast<float>(b0 << 24 | b1 << 16 | b2 << 8 | b3);
      case C3dProcessor::kDec:
        return std::bit_cast<float>(b2 | b3 << 8 | b0 << 16 | b1 << 24) / 4.0f;
      case C3dProcessor::kIntel:
        break;
    }
    return std::bit_cast<float>(b0 | b1 << 8 | b2 << 16 | b3 << 24);
  }
  std::string_view Text(size_t offset, size_t n) const {
    Need(offset, n, "text");
    return data_.substr(offset, n);
  }

 private:
  uint8_t Raw(size_t offset) const { return static_cast<uint8_t>(data_[offset]); }

  std::string_view data_;
  const std::string& name_;
  C3dProcessor processor_ = C3dProcessor::kIntel;
};

// The bends of the guide read past: one warning per kind (the first place, and how many more),
// or, reading strictly, an InputError at the first.
class Bends {
 public:
  Bends(const C3dReadOptions& options, std::vector<std::string>* out)
      : strict_(options.strict), out_(out) {}

  void Note(const std::string& kind, const std::string& message) {
    if (strict_) throw InputError(message + " (refused: reading strictly)");
    auto [it, fresh] = kinds_.try_emplace(kind);
    if (fresh) {
      order_.push_back(kind);
      it->second.first = message;
    }
    ++it->second.count;
  }
  // Hands the warnings over (at the end of a file read whole).
  void Flush() {
    if (!out_) return;
    for (const std::string& kind : order_) {
      const Kind& k = kinds_.at(kind);
      out_->push_back(k.count > 1
                          ? k.first + " (and " + std::to_string(k.count - 1) + " more like it)"
                          : k.first);
    }
  }

 private:
  struct Kind {
    std::string first;
    int64_t count = 0;
  };
  bool strict_;
  std::vector<std::string>* out_;
  std::map<std::string, Kind> kinds_;
  std::vector<std::string> order_;
};

struct Parameter {
  int group_id = 0;
  std::string group;  // resolved after the walk (groups may follow their parameters)
  std::string name;
  int type = 0;  // -1 char, 1 byte, 2 int16, 4 float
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

// The parameter section's records, walked by their own offsets from `start`. `end` is where the
// header's block count ends the section; records pointing past it are walked on up to
// `hard_end` (the data, or the file's end) as a bend.
class Parameters {
 public:
  Parameters(const Bytes& bytes, size_t start, size_t end, size_t hard_end, Bends* bends)
      : b_(bytes), bends_(bends) {
    Walk(start, end, hard_end);
  }

  bool empty() const { return params_.empty(); }
  const Parameter* Find(std::string_view group, std::string_view name) const {
    for (const Parameter& p : params_) {
      if (p.group == group && p.name == name) return &p;
    }
    return nullptr;
  }
  // Element i as a number; a 16-bit integer read as unsigned where the guide says so.
  double Number(const Parameter& p, size_t i, bool unsigned16 = false) const {
    const std::string what = p.group + ":" + p.name;
    if (i >= p.count)
      throw InputError(b_.At(p.record) + what + " has " + std::to_string(p.count) +
                       " values, expected more");
    switch (p.type) {
      case 1:
        return b_.U8(p.data + i);
      case 2:
        return unsigned16 ? b_.U16(p.data + 2 * i) : b_.I16(p.data + 2 * i);
      case 4:
        return b_.F32(p.data + 4 * i);
      default:
        throw InputError(b_.At(p.record) + what + " is text, expected a number");
    }
  }
  // A character parameter's strings: dims [length, count...] (one string when 1-D).
  std::vector<std::string> Strings(const Parameter& p) const {
    if (p.type != -1) throw InputError(b_.At(p.record) + p.group + ":" + p.name + " is not text");
    std::vector<std::string> out;
    const size_t width = p.dims.empty() ? 1 : static_cast<size_t>(p.dims[0]);
    if (width == 0) return out;
    for (size_t k = 0; k * width < p.count; ++k)
      out.push_back(TrimPadding(b_.Text(p.data + k * width, width)));
    return out;
  }

 private:
  // Walks the records from `pos`. A record that cannot be read stops the walk (the records
  // before it are kept, as a bend); one whose offset to the next is wrong (past the section's
  // end, or into itself) is followed by the next byte after its own content, as a bend.
  void Walk(size_t pos, size_t end, size_t hard_end) {
    std::vector<std::pair<int, std::string>> groups;
    while (pos + 2 <= end) {
      size_t next = 0;
      try {
        next = ReadRecord(pos, &end, hard_end, &groups);
      } catch (const InputError& e) {
        bends_->Note("walk", std::string(e.what()) + ": the parameter walk stops there, the " +
                                 std::to_string(params_.size()) + " parameters before it kept");
        break;
      }
      if (next == 0) break;
      pos = next;
    }
    for (Parameter& p : params_) {
      for (const auto& [id, name] : groups) {
        if (id == p.group_id) p.group = name;
      }
    }
  }

  // Reads the record at `pos` (a group into `groups`, a parameter into params_); returns where
  // the next one starts, 0 after the last. `end` grows up to hard_end for a record pointing
  // past the section's block count.
  size_t ReadRecord(size_t pos, size_t* end, size_t hard_end,
                    std::vector<std::pair<int, std::string>>* groups) {
    const int name_chars = std::abs(static_cast<int>(b_.I8(pos)));  // negative: locked
    const int id = b_.I8(pos + 1);
    if (name_chars == 0 || id == 0) return 0;  // past the last record
    const std::string at = b_.At(pos) + "parameter record: ";
    const size_t offset_at = pos + 2 + name_chars;
    if (offset_at + 2 > hard_end) {
      throw InputError(at + "runs past the end of the parameter section (byte " +
                       std::to_string(hard_end) + ")");
    }
    const std::string name = Upper(b_.Text(pos + 2, name_chars));
    for (char c : name) {
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) {
        throw InputError(at + "the name " + internal::Quote(name) +
                         " is not a parameter's (letters, digits, _)");
      }
    }
    const int offset = b_.I16(offset_at);
    const size_t body = offset_at + 2;
    const size_t claimed = offset > 0 ? offset_at + static_cast<size_t>(offset) : 0;
    // Past the block count, but within the data's start: the count is wrong, not the pointer.
    if (claimed > *end && claimed <= hard_end) {
      bends_->Note("section",
                   at + "'" + name + "': the next record (byte " + std::to_string(claimed) +
                       ") lies past the parameter section's block count (byte " +
                       std::to_string(*end) + "): read on up to byte " + std::to_string(hard_end));
      *end = hard_end;
    }
    const bool trusted = claimed > body && claimed <= *end;
    const size_t limit = trusted ? claimed : *end;
    auto need = [&](size_t upto, const char* what) {
      if (upto > limit) {
        throw InputError(
            at + "'" + name + "': its " + what + " runs past " +
            (trusted ? "the start of the next record" : "the end of the parameter section") +
            " (byte " + std::to_string(limit) + ")");
      }
    };
    // A description is only read past: one running on past the record is cut there.
    auto description_end = [&](size_t length_at) {
      if (length_at + 1 > limit || length_at + 1 + b_.U8(length_at) > limit) {
        bends_->Note("description", at + "'" + name + "': its description runs past byte " +
                                        std::to_string(limit) +
                                        " (the next record, or the section's end): cut there");
        return limit;
      }
      return length_at + 1 + b_.U8(length_at);
    };
    size_t own_end = 0;
    if (id < 0) {
      own_end = description_end(body);
      groups->emplace_back(-id, name);
    } else {
      Parameter p;
      p.group_id = id;
      p.name = name;
      p.record = pos;
      need(body + 2, "type");
      p.type = b_.I8(body);
      const int ndims = b_.U8(body + 1);
      if (p.type != -1 && p.type != 1 && p.type != 2 && p.type != 4) {
        throw InputError(at + "'" + name + "': unknown data type " + std::to_string(p.type) +
                         " (expected -1, 1, 2 or 4)");
      }
      if (ndims > 7)
        throw InputError(at + "'" + name + "': " + std::to_string(ndims) +
                         " dimensions (at most 7)");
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
      own_end = description_end(p.data + data_bytes);
      params_.push_back(std::move(p));
    }
    if (offset == 0) return 0;
    if (trusted && claimed >= own_end) return claimed;
    bends_->Note("pointer", at + "'" + name + "': the offset to the next record (" +
                                std::to_string(offset) + ", byte " +
                                std::to_string(offset_at + offset) +
                                ") is not past its own content: the next record taken at byte " +
                                std::to_string(own_end));
    return own_end;
  }

  const Bytes& b_;
  Bends* bends_;
  std::vector<Parameter> params_;
};

const char* ProcessorName(C3dProcessor p) {
  switch (p) {
    case C3dProcessor::kIntel:
      return "Intel";
    case C3dProcessor::kDec:
      return "DEC";
    case C3dProcessor::kMips:
      return "MIPS";
  }
  return "?";
}

// Whether the header reads sensibly in processor p's byte order: a frame rate, a scale and a
// data block after the parameters that the file holds.
bool HeaderMakesSense(Bytes b, C3dProcessor p, int parameter_block) {
  b.set_processor(p);
  const float rate = b.F32(20), scale = b.F32(12);
  const size_t data_block = b.U16(16);
  return std::isfinite(rate) && rate > 0 && rate < 1e6 && std::isfinite(scale) && scale != 0 &&
         data_block > static_cast<size_t>(parameter_block) && (data_block - 1) * kBlock <= b.size();
}

// The processor the parameter section names (its fourth byte, 83 + C3dProcessor), or where it
// names none (0 in some writers' files), the one whose byte order the header makes sense in.
C3dProcessor ChooseProcessor(const Bytes& b, size_t param_start, int parameter_block,
                             Bends* bends) {
  const int byte = b.U8(param_start + 3);
  if (byte >= 84 && byte <= 86) return static_cast<C3dProcessor>(byte - 83);
  C3dProcessor chosen = C3dProcessor::kIntel;
  std::string why = "no byte order makes sense of the header: Intel assumed";
  for (C3dProcessor p : {C3dProcessor::kIntel, C3dProcessor::kDec, C3dProcessor::kMips}) {
    if (HeaderMakesSense(b, p, parameter_block)) {
      chosen = p;
      why = std::string("read as ") + ProcessorName(p) +
            ", the byte order the header's frame rate and data block make sense in";
      break;
    }
  }
  bends->Note("processor", b.At(param_start + 3) + "processor type " + std::to_string(byte) +
                               " is none of 84 (Intel), 85 (DEC), 86 (MIPS): " + why);
  return chosen;
}

// Where the points are and how they are stored.
struct PointLayout {
  size_t used = 0;   // points per frame
  double scale = 0;  // POINT:SCALE (negative: floats)
  bool floats = false;
  double rate = 0;        // frames per second
  size_t data_start = 0;  // byte offset of frame 1
  size_t frames = 0;      // whole frames the file holds
  int64_t first = 1;      // C3D frame number of the first
  uint64_t word_bytes = 4;
  uint64_t stride = 0;  // bytes per frame: points, then analog samples
};

// A count or block number the file gives: a whole number in [0, max].
size_t Whole(double v, double max, const std::string& where) {
  if (!(v >= 0 && v <= max) || v != std::floor(v)) {
    throw InputError(where + "is " + std::to_string(v) + ", expected a whole number up to " +
                     std::to_string(static_cast<int64_t>(max)));
  }
  return static_cast<size_t>(v);
}

class LayoutReader {
 public:
  LayoutReader(const Bytes& b, const Parameters& params) : b_(b), params_(params) {}

  double Number(const char* group, const char* pname, double fallback,
                bool unsigned16 = false) const {
    const Parameter* p = params_.Find(group, pname);
    return p ? params_.Number(*p, 0, unsigned16) : fallback;
  }
  std::string At(const char* group, const char* pname, size_t fallback) const {
    const Parameter* p = params_.Find(group, pname);
    return p ? b_.At(p->record) + group + ":" + pname + " " : b_.At(fallback);
  }

  // Frame count: POINT:FRAMES (unsigned 16-bit, or a float), beyond 65535 POINT:LONG_FRAMES or
  // the TRIAL range; without POINT:FRAMES the header's range. TRIAL:ACTUAL_*_FIELD: two
  // unsigned words, least significant first (the guide's formula multiplies the second by
  // 65535, an evident slip for 65536; they agree below 65536 frames).
  void FrameRange(PointLayout* l) const {
    int64_t trial_start = 0, trial_end = 0;
    const bool have_trial = Trial("ACTUAL_START_FIELD", &trial_start) &&
                            Trial("ACTUAL_END_FIELD", &trial_end) && trial_end >= trial_start;
    const int64_t header_first = b_.U16(6), header_last = b_.U16(8);
    double frames = static_cast<double>(std::max<int64_t>(0, header_last - header_first + 1));
    if (const Parameter* p = params_.Find("POINT", "FRAMES")) {
      frames = params_.Number(*p, 0, true);
      if (p->type != 4 && frames == 65535) {
        if (const Parameter* lp = params_.Find("POINT", "LONG_FRAMES")) {
          frames = params_.Number(*lp, 0);
        } else if (have_trial) {
          frames = static_cast<double>(trial_end - trial_start + 1);
        }
      }
    }
    l->frames = Whole(frames, 4294967295.0, At("POINT", "FRAMES", 8));
    l->first = std::max<int64_t>(1, have_trial ? trial_start : header_first);  // no frame 0 in C3D
  }

  // Analog samples are interleaved after each frame's points: their size sets the stride.
  uint64_t AnalogWordsPerFrame(double rate) const {
    uint64_t words = b_.U16(4);
    if (const Parameter* p = params_.Find("ANALOG", "USED")) {
      const double channels =
          static_cast<double>(Whole(params_.Number(*p, 0, true), 65535, At("ANALOG", "USED", 0)));
      const double per_point_frame = Number("ANALOG", "RATE", 0) / rate;
      if (channels == 0) return 0;
      if (std::isfinite(per_point_frame) && per_point_frame >= 1 && per_point_frame < 65536 &&
          per_point_frame == std::round(per_point_frame)) {
        words = static_cast<uint64_t>(channels) * static_cast<uint64_t>(per_point_frame);
      }
    }
    return words;
  }

 private:
  bool Trial(const char* pname, int64_t* frame) const {
    const Parameter* p = params_.Find("TRIAL", pname);
    if (!p || p->type != 2 || p->count < 2) return false;
    *frame = static_cast<int64_t>(params_.Number(*p, 0, true)) +
             65536 * static_cast<int64_t>(params_.Number(*p, 1, true));
    return true;
  }

  const Bytes& b_;
  const Parameters& params_;
};

PointLayout ReadLayout(const Bytes& b, const Parameters& params, int parameter_block,
                       Bends* bends) {
  const LayoutReader r(b, params);
  PointLayout l;
  l.used = Whole(r.Number("POINT", "USED", b.U16(2), true), 65535, r.At("POINT", "USED", 2));
  if (l.used == 0) {
    throw InputError(params.Find("POINT", "USED")
                         ? r.At("POINT", "USED", 2) +
                               "is 0: the file holds no 3D points (no marker data)"
                         : b.At(2) +
                               "the header's point count is 0 and no POINT:USED: the file holds no "
                               "3D points (no marker data)");
  }
  l.scale = r.Number("POINT", "SCALE", b.F32(12));
  if (!std::isfinite(l.scale) || l.scale == 0)
    throw InputError(r.At("POINT", "SCALE", 12) + "is " + std::to_string(l.scale));
  l.floats = l.scale < 0;
  l.word_bytes = l.floats ? 4 : 2;
  l.rate = r.Number("POINT", "RATE", b.F32(20));
  if (!std::isfinite(l.rate) || l.rate <= 0) {
    throw InputError(r.At("POINT", "RATE", 20) + "is " + std::to_string(l.rate) +
                     ", not a frame rate");
  }
  size_t data_block = Whole(r.Number("POINT", "DATA_START", b.U16(16), true), 65535,
                            r.At("POINT", "DATA_START", 16));
  if (data_block == 0 && b.U16(16) > parameter_block) {
    bends->Note("data_start", r.At("POINT", "DATA_START", 16) + "is 0: the header's data block " +
                                  std::to_string(b.U16(16)) + " used");
    data_block = b.U16(16);
  }
  if (data_block <= static_cast<size_t>(parameter_block)) {
    throw InputError(r.At("POINT", "DATA_START", 16) + "is block " + std::to_string(data_block) +
                     ", not after the parameter section's first block " +
                     std::to_string(parameter_block));
  }
  l.data_start = (data_block - 1) * kBlock;
  r.FrameRange(&l);
  l.stride = (4 * static_cast<uint64_t>(l.used) + r.AnalogWordsPerFrame(l.rate)) * l.word_bytes;
  // Data shorter than the header says: the whole frames there are.
  const uint64_t available = b.size() > l.data_start ? b.size() - l.data_start : 0;
  const uint64_t whole_frames = available / l.stride;
  if (l.frames > whole_frames) {
    const std::string what = b.At(l.data_start) + "the data section (" + std::to_string(l.frames) +
                             " frames of " + std::to_string(l.used) + " points, " +
                             std::to_string(l.stride) + " bytes each)";
    if (whole_frames == 0)
      b.Need(l.data_start, l.frames * l.stride, "the data section: not one whole frame");
    bends->Note("short", what + " runs past the end of the file (" + std::to_string(b.size()) +
                             " bytes): read the " + std::to_string(whole_frames) +
                             " whole frames there");
    l.frames = static_cast<size_t>(whole_frames);
  }
  return l;
}

// POINT:LABELS, then LABELS2, LABELS3... (255 a parameter); padding trimmed; unnamed points by
// position; a label given twice made unique (LABEL_2, LABEL_3...).
std::vector<std::string> ReadLabels(const Bytes& b, const Parameters& params, size_t used,
                                    Bends* bends) {
  std::vector<std::string> labels;
  const Parameter* first = params.Find("POINT", "LABELS");
  for (int part = 1; labels.size() < used; ++part) {
    const Parameter* p =
        params.Find("POINT", part == 1 ? "LABELS" : "LABELS" + std::to_string(part));
    if (!p) break;
    for (std::string& label : params.Strings(*p)) {
      if (labels.size() < used) labels.push_back(std::move(label));
    }
  }
  labels.resize(used);
  std::unordered_set<std::string> seen;
  for (size_t m = 0; m < used; ++m) {
    if (labels[m].empty()) labels[m] = "POINT" + std::to_string(m + 1);
    if (seen.insert(labels[m]).second) continue;
    std::string unique;
    for (int k = 2; unique.empty() || seen.count(unique); ++k)
      unique = labels[m] + "_" + std::to_string(k);
    bends->Note("label", b.At(first ? first->record : 0) + "POINT:LABELS names '" + labels[m] +
                             "' again for point " + std::to_string(m + 1) + ": read as '" + unique +
                             "'");
    labels[m] = unique;
    seen.insert(unique);
  }
  return labels;
}

// The file's unit in mm: POINT:UNITS mm, cm or m in any case (none given: mm).
double UnitMm(const Bytes& b, const Parameters& params, Bends* bends) {
  const Parameter* p = params.Find("POINT", "UNITS");
  if (!p) return 1;
  const std::vector<std::string> units = params.Strings(*p);
  const std::string u = units.empty() ? "" : Upper(units[0]);
  if (u == "MM" || u.empty()) return 1;
  if (u == "CM") return 10;
  if (u == "M") return 1000;
  bends->Note("units",
              b.At(p->record) + "POINT:UNITS '" + units[0] + "' is none of mm, cm, m: mm assumed");
  return 1;
}

// One point's sample from its X Y Z (metres) and the fourth word.
class PointDecoder {
 public:
  PointDecoder(const Bytes& b, const PointLayout& l, double unit_mm, Bends* bends)
      : b_(b),
        l_(l),
        unit_m_(unit_mm / 1000),
        step_mm_(std::abs(l.scale) * unit_mm),
        bends_(bends) {
    if (!std::isfinite(255 * step_mm_))
      throw InputError(b.At(12) + "POINT:SCALE is too large: " + std::to_string(l.scale));
  }

  MarkerSample Decode(size_t at, int64_t frame, const std::string& label) const {
    double xyz[3];
    double word = 0;
    if (l_.floats) {
      for (int a = 0; a < 3; ++a) xyz[a] = static_cast<double>(b_.F32(at + 4 * a)) * unit_m_;
      word = b_.F32(at + 12);
    } else {
      for (int a = 0; a < 3; ++a) xyz[a] = b_.I16(at + 2 * a) * l_.scale * unit_m_;
      word = b_.I16(at + 6);
    }
    MarkerSample s;
    // Negative (or NaN) is a gap, as the guide says.
    if (!(word >= 0) || !std::isfinite(xyz[0]) || !std::isfinite(xyz[1]) || !std::isfinite(xyz[2]))
      return s;
    s.position_m = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
    int word16 = 0;
    const bool whole_word = word == std::floor(word) && word <= 65535;
    if (whole_word) {
      word16 = static_cast<int>(word);
    } else {
      // Some writers copy an integer file's 16-bit word (and a copy, or padding) into the
      // float's four bytes: its first half, in the file's byte order, is the word.
      word16 = b_.U16(at + 12);
      bends_->Note("word",
                   b_.At(at + 12) + "frame " + std::to_string(frame) + ", marker '" + label +
                       "': fourth word " + std::to_string(word) +
                       " is not a 16-bit word as a float: its first two bytes read as the word (" +
                       std::to_string(word16) + ")");
    }
    // The word is a signed 16-bit value: one stored unsigned (65535 for -1) is negative, a gap.
    if (word16 > 32767) {
      if (l_.floats && whole_word) {
        bends_->Note("unsigned", b_.At(at + 12) + "frame " + std::to_string(frame) + ", marker '" +
                                     label + "': fourth word " + std::to_string(word16) +
                                     " is a negative 16-bit word stored unsigned: a gap");
      }
      return MarkerSample{};
    }
    const int steps = word16 & 0xff, mask = word16 >> 8;
    // Residual 0 with no cameras is a filled point (Vicon's interpolation); with cameras, a
    // measured one whose residual was not stored.
    s.state = steps > 0 || mask != 0 ? MarkerSampleState::kMeasured : MarkerSampleState::kFilled;
    s.residual_mm = steps * step_mm_;
    for (int c = 0; c < 8; ++c) {
      if (mask & (1 << c)) s.cameras.push_back(c);
    }
    s.camera_count = static_cast<int>(s.cameras.size());
    return s;
  }

 private:
  const Bytes& b_;
  const PointLayout& l_;
  double unit_m_, step_mm_;
  Bends* bends_;
};

}  // namespace

MarkerRecording ReadC3d(const std::string& path, const C3dReadOptions& options,
                        std::vector<std::string>* warnings) {
  return ParseC3d(internal::ReadWholeFile(path), path, options, warnings);
}

MarkerRecording ParseC3d(std::string_view data, const std::string& name,
                         const C3dReadOptions& options, std::vector<std::string>* warnings) {
  Bends bends(options, warnings);
  Bytes b(data, name);
  b.Need(0, kBlock, "the header block");
  const int parameter_block = b.U8(0);
  if (b.U8(1) != kPointFormat) {
    throw InputError(b.At(1) + "not a C3D file of 3D points (second byte " +
                     std::to_string(b.U8(1)) + ", expected 0x50)");
  }
  if (parameter_block < 2) {
    throw InputError(b.At(0) + "the parameter section's block is " +
                     std::to_string(parameter_block) + " (block 1 is the header)");
  }
  const size_t param_start = (parameter_block - 1) * kBlock;
  b.Need(param_start, 4, "the parameter section header");
  b.set_processor(ChooseProcessor(b, param_start, parameter_block, &bends));
  // Records may run past the block count, but not into the data (the header's data block) or
  // past the file.
  const size_t header_data = (static_cast<size_t>(std::max<int>(b.U16(16), 1)) - 1) * kBlock;
  const size_t hard_end =
      header_data > param_start + 4 ? std::min(header_data, b.size()) : b.size();
  const int parameter_blocks = b.U8(param_start + 2);
  size_t end = param_start + static_cast<size_t>(parameter_blocks) * kBlock;
  if (parameter_blocks == 0) {
    bends.Note("section", b.At(param_start + 2) +
                              "the parameter section has 0 blocks: its records walked up to byte " +
                              std::to_string(hard_end));
    end = hard_end;
  } else {
    b.Need(param_start, static_cast<uint64_t>(parameter_blocks) * kBlock, "the parameter section");
  }
  const Parameters params(b, param_start + 4, end, std::max(end, hard_end), &bends);
  if (params.empty())
    bends.Note("no parameters",
               b.At(param_start + 4) + "no parameter records: the header's numbers used");

  const PointLayout layout = ReadLayout(b, params, parameter_block, &bends);
  MarkerRecording rec;
  rec.rate_hz = layout.rate;
  rec.first_frame = layout.first - 1;
  rec.labels = ReadLabels(b, params, layout.used, &bends);
  const PointDecoder decoder(b, layout, UnitMm(b, params, &bends), &bends);
  rec.frames.resize(layout.frames);
  for (size_t f = 0; f < layout.frames; ++f) {
    std::vector<MarkerSample>& markers = rec.frames[f].markers;
    markers.resize(layout.used);
    for (size_t m = 0; m < layout.used; ++m) {
      const size_t at = layout.data_start + f * layout.stride + m * 4 * layout.word_bytes;
      markers[m] = decoder.Decode(at, layout.first + static_cast<int64_t>(f), rec.labels[m]);
    }
  }
  bends.Flush();
  return rec;
}

}  // namespace mocap::io
