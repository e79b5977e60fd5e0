#include "sim/bvh.h"

#include <cerrno>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <unordered_set>
#include <utility>
#include <vector>

#include "core/error.h"

namespace mocap::sim {
namespace {

// Deep enough for any real skeleton, shallow enough that the recursive
// descent parser cannot exhaust the stack on hostile input.
constexpr int kMaxDepth = 256;
// Three positions plus three rotations is the most a joint can meaningfully
// have; more means the file is corrupt.
constexpr long long kMaxChannelsPerJoint = 6;
// Frame indices are ints throughout the API.
constexpr long long kMaxFrames = INT_MAX;
// Long garbage tokens are cut so error messages stay readable.
constexpr size_t kMaxQuotedChars = 32;

constexpr double kPi = 3.14159265358979323846;

// Makes untrusted bytes safe to embed in a one-line message. High bytes are
// escaped only for tokens: a source path may legitimately be UTF-8.
std::string Printable(std::string_view s, size_t max_chars, bool escape_high) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  const size_t n = s.size() < max_chars ? s.size() : max_chars;
  for (size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c == 0x7f || (escape_high && c >= 0x80)) {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 0xf];
    } else {
      out += static_cast<char>(c);
    }
  }
  if (n < s.size()) out += "...";
  return out;
}

std::string Quote(std::string_view token) {
  return "'" + Printable(token, kMaxQuotedChars, /*escape_high=*/true) + "'";
}

bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

bool EqualsIgnoreCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    char x = a[i];
    char y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

// from_chars rejects a leading '+', which some exporters write; strip exactly
// one so "+-1" still fails.
std::string_view StripPlus(std::string_view s) {
  if (s.size() > 1 && s[0] == '+' && s[1] != '-' && s[1] != '+') {
    s.remove_prefix(1);
  }
  return s;
}

// False unless the whole token is a finite number (NaN/inf text and
// overflowing literals would poison forward kinematics silently).
bool ParseFiniteDouble(std::string_view s, double* out) {
  s = StripPlus(s);
  double v = 0.0;
  const char* end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(s.data(), end, v, std::chars_format::general);
  if (ec != std::errc() || ptr != end || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

// Errc distinguishes "not an integer" from "too big" for clearer messages.
std::errc ParseInteger(std::string_view s, long long* out) {
  s = StripPlus(s);
  long long v = 0;
  const char* end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(s.data(), end, v);
  if (ec != std::errc()) return ec;
  if (ptr != end) return std::errc::invalid_argument;
  *out = v;
  return std::errc();
}

const char* ChannelName(BvhChannel c) {
  switch (c) {
    case BvhChannel::kXposition:
      return "Xposition";
    case BvhChannel::kYposition:
      return "Yposition";
    case BvhChannel::kZposition:
      return "Zposition";
    case BvhChannel::kXrotation:
      return "Xrotation";
    case BvhChannel::kYrotation:
      return "Yrotation";
    case BvhChannel::kZrotation:
      return "Zrotation";
  }
  return "?";
}

bool ParseChannelName(std::string_view s, BvhChannel* out) {
  static constexpr BvhChannel kAll[] = {BvhChannel::kXposition, BvhChannel::kYposition,
                                        BvhChannel::kZposition, BvhChannel::kXrotation,
                                        BvhChannel::kYrotation, BvhChannel::kZrotation};
  for (const BvhChannel c : kAll) {
    // Case-insensitive because some exporters lower-case channel names.
    if (EqualsIgnoreCase(s, ChannelName(c))) {
      *out = c;
      return true;
    }
  }
  return false;
}

struct Token {
  std::string_view text;  // Empty only at end of input.
  int64_t line = 0;
  bool eof() const { return text.empty(); }
  bool Is(std::string_view s) const { return text == s; }
};

// Whitespace-separated tokens with braces split out, because exporters
// disagree on whether "{" gets its own line. Streams over the input so memory
// stays proportional to the data actually present.
class Lexer {
 public:
  explicit Lexer(std::string_view text) : text_(text) {
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = 3;  // UTF-8 BOM.
    Advance();
  }

  const Token& Peek() const { return next_; }

  Token Next() {
    Token t = next_;
    if (!t.eof()) Advance();
    return t;
  }

 private:
  void Advance() {
    while (pos_ < text_.size() && IsSpace(text_[pos_])) {
      const char c = text_[pos_++];
      // Counts "\n", "\r\n" and lone "\r" (classic Mac) as one line break.
      if (c == '\n' || (c == '\r' && (pos_ >= text_.size() || text_[pos_] != '\n'))) {
        ++line_;
      }
    }
    const size_t start = pos_;
    if (pos_ < text_.size()) {
      if (text_[pos_] == '{' || text_[pos_] == '}') {
        ++pos_;
      } else {
        while (pos_ < text_.size() && !IsSpace(text_[pos_]) && text_[pos_] != '{' &&
               text_[pos_] != '}') {
          ++pos_;
        }
      }
    }
    next_ = Token{text_.substr(start, pos_ - start), line_};
  }

  std::string_view text_;
  size_t pos_ = 0;
  int64_t line_ = 1;
  Token next_;
};

class Parser {
 public:
  Parser(std::string_view text, const std::string& source_name)
      : lexer_(text),
        source_(Printable(source_name, source_name.size(),
                          /*escape_high=*/false)) {}

  BvhClip Parse() {
    Expect("HIERARCHY", "at start of file");
    const Token root = Expect("ROOT", "after HIERARCHY");
    ParseJoint(/*parent=*/-1, /*depth=*/1, root.line, "ROOT");
    const Token motion = Expect("MOTION", "after the closing '}' of the ROOT joint");
    if (clip_.num_channels == 0) {
      // Zero-width rows would let a huge Frames count allocate without any
      // data backing it, and such a clip has no motion anyway.
      Fail(motion.line, "hierarchy declares no channels");
    }
    ParseMotion();
    return std::move(clip_);
  }

 private:
  [[noreturn]] void Fail(int64_t line, const std::string& what) const {
    throw InputError(source_ + ":" + std::to_string(line) + ": " + what);
  }

  [[noreturn]] void FailEof(const std::string& what) const {
    throw InputError(source_ + ": unexpected end of file, " + what);
  }

  Token Expect(std::string_view keyword, const std::string& context) {
    const Token t = lexer_.Next();
    const std::string expected = "expected '" + std::string(keyword) + "' " + context;
    if (t.eof()) FailEof(expected);
    if (t.text != keyword) Fail(t.line, expected + ", got " + Quote(t.text));
    return t;
  }

  double ReadNumber(const std::string& context) {
    const Token t = lexer_.Next();
    if (t.eof()) FailEof("expected a number " + context);
    double v = 0.0;
    if (!ParseFiniteDouble(t.text, &v)) {
      Fail(t.line, "expected a finite number " + context + ", got " + Quote(t.text));
    }
    return v;
  }

  Eigen::Vector3d ReadVector(const std::string& context) {
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) v[i] = ReadNumber(context);
    return v;
  }

  // `kind` is "ROOT" or "JOINT", echoed so messages match the file's words.
  void ParseJoint(int parent, int depth, int64_t keyword_line, const char* kind) {
    if (depth > kMaxDepth) {
      Fail(keyword_line, "joints nested deeper than " + std::to_string(kMaxDepth) + " levels");
    }
    const std::string k = kind;
    const Token name = lexer_.Next();
    if (name.eof()) FailEof("expected " + k + " name");
    if (name.Is("{") || name.Is("}")) {
      Fail(name.line, "expected " + k + " name, got " + Quote(name.text));
    }
    const std::string joint_name(name.text);
    if (!names_.insert(joint_name).second) {
      Fail(name.line, "duplicate joint name " + Quote(joint_name));
    }
    if (clip_.joints.size() >= static_cast<size_t>(INT_MAX)) {
      Fail(name.line, "too many joints");
    }
    Expect("{", "after " + k + " name");

    const int index = static_cast<int>(clip_.joints.size());
    clip_.joints.emplace_back();
    clip_.joints[index].name = joint_name;
    clip_.joints[index].parent = parent;
    const std::string where = "in " + k + " " + Quote(joint_name);

    bool has_offset = false;
    bool has_channels = false;
    bool has_children = false;
    while (true) {
      const Token t = lexer_.Next();
      if (t.eof()) FailEof("missing '}' " + where);
      if (t.Is("OFFSET")) {
        if (has_offset) Fail(t.line, "duplicate OFFSET " + where);
        if (has_children) {
          Fail(t.line, "OFFSET must come before child joints " + where);
        }
        has_offset = true;
        clip_.joints[index].offset = ReadVector("in OFFSET " + where);
      } else if (t.Is("CHANNELS")) {
        if (has_channels) Fail(t.line, "duplicate CHANNELS " + where);
        if (has_children) {
          // Column layout is defined by declaration order; a late CHANNELS
          // would make channel_offset ambiguous.
          Fail(t.line, "CHANNELS must come before child joints " + where);
        }
        has_channels = true;
        ParseChannels(index, where);
      } else if (t.Is("JOINT")) {
        if (!has_offset) Fail(t.line, "missing OFFSET before child " + where);
        has_children = true;
        ParseJoint(index, depth + 1, t.line, "JOINT");
      } else if (t.Is("End")) {
        if (!has_offset) Fail(t.line, "missing OFFSET before End Site " + where);
        if (clip_.joints[index].has_end_site) {
          Fail(t.line, "duplicate End Site " + where);
        }
        has_children = true;
        const std::string site = "in End Site " + where;
        Expect("Site", "after 'End' " + where);
        Expect("{", "after End Site " + where);
        Expect("OFFSET", site);
        clip_.joints[index].end_site_offset = ReadVector("in OFFSET " + site);
        Expect("}", "to close End Site " + where);
        clip_.joints[index].has_end_site = true;
      } else if (t.Is("}")) {
        if (!has_offset) Fail(t.line, "missing OFFSET " + where);
        return;
      } else {
        Fail(t.line, "expected OFFSET, CHANNELS, JOINT, End Site or '}' " + where + ", got " +
                         Quote(t.text));
      }
    }
  }

  void ParseChannels(int index, const std::string& where) {
    const Token count_token = lexer_.Next();
    if (count_token.eof()) FailEof("expected channel count " + where);
    long long count = 0;
    if (ParseInteger(count_token.text, &count) != std::errc() || count < 0 ||
        count > kMaxChannelsPerJoint) {
      Fail(count_token.line, "expected a channel count from 0 to " +
                                 std::to_string(kMaxChannelsPerJoint) + " " + where + ", got " +
                                 Quote(count_token.text));
    }
    std::vector<BvhChannel> channels;
    for (long long i = 0; i < count; ++i) {
      const Token t = lexer_.Next();
      if (t.eof()) {
        FailEof("expected " + std::to_string(count) + " channel names " + where);
      }
      BvhChannel c{};
      if (!ParseChannelName(t.text, &c)) {
        Fail(t.line, "unknown channel " + Quote(t.text) + " " + where);
      }
      for (const BvhChannel seen : channels) {
        if (seen == c) {
          Fail(t.line, "duplicate channel " + Quote(t.text) + " " + where);
        }
      }
      channels.push_back(c);
    }
    if (clip_.num_channels > INT_MAX - kMaxChannelsPerJoint) {
      Fail(count_token.line, "too many channels in hierarchy");
    }
    clip_.joints[index].channel_offset = clip_.num_channels;
    clip_.num_channels += static_cast<int>(channels.size());
    clip_.joints[index].channels = std::move(channels);
  }

  void ParseMotion() {
    Expect("Frames:", "after MOTION");
    const Token count_token = lexer_.Next();
    if (count_token.eof()) FailEof("expected frame count after 'Frames:'");
    long long declared = 0;
    const std::errc ec = ParseInteger(count_token.text, &declared);
    if (ec == std::errc::result_out_of_range || (ec == std::errc() && declared > kMaxFrames)) {
      Fail(count_token.line, "frame count " + Quote(count_token.text) + " is too large (limit " +
                                 std::to_string(kMaxFrames) + ")");
    }
    if (ec != std::errc()) {
      Fail(count_token.line, "expected an integer frame count, got " + Quote(count_token.text));
    }
    if (declared <= 0) {
      Fail(count_token.line, "frame count must be positive, got " + std::to_string(declared));
    }
    Expect("Frame", "after frame count");
    Expect("Time:", "after 'Frame'");
    const Token time_token = lexer_.Next();
    if (time_token.eof()) FailEof("expected a number after 'Frame Time:'");
    double frame_time = 0.0;
    if (!ParseFiniteDouble(time_token.text, &frame_time) || frame_time <= 0.0) {
      Fail(time_token.line, "frame time must be a positive number, got " + Quote(time_token.text));
    }
    clip_.frame_time_s = frame_time;

    // No reserve(declared): the count is untrusted, so memory only grows as
    // rows actually arrive.
    const int width = clip_.num_channels;
    for (long long f = 1; f <= declared; ++f) {
      if (lexer_.Peek().eof()) {
        throw InputError(source_ + ": unexpected end of file in MOTION section (frame " +
                         std::to_string(f) + " of " + std::to_string(declared) + ")");
      }
      // One frame per line, so a short row is reported where it occurs
      // instead of silently shifting every later frame.
      const int64_t line = lexer_.Peek().line;
      std::vector<double> row(static_cast<size_t>(width));
      long long n = 0;
      while (!lexer_.Peek().eof() && lexer_.Peek().line == line) {
        const Token t = lexer_.Next();
        if (n < width) {
          if (!ParseFiniteDouble(t.text, &row[static_cast<size_t>(n)])) {
            Fail(line, "frame " + std::to_string(f) + " value " + std::to_string(n + 1) +
                           ": expected a finite number, got " + Quote(t.text));
          }
        }
        ++n;
      }
      if (n != width) {
        Fail(line, "frame " + std::to_string(f) + " has " + std::to_string(n) +
                       " values, expected " + std::to_string(width));
      }
      clip_.frames.push_back(std::move(row));
    }
    if (!lexer_.Peek().eof()) {
      Fail(lexer_.Peek().line, "unexpected data after the last frame (" + std::to_string(declared) +
                                   " frames declared), got " + Quote(lexer_.Peek().text));
    }
  }

  Lexer lexer_;
  std::string source_;
  BvhClip clip_;
  std::unordered_set<std::string> names_;
};

// Shortest text that parses back to exactly `v`, so round trips are lossless.
std::string FormatNumber(double v) {
  // The parser rejects NaN/inf, so writing them would break the round trip.
  if (!std::isfinite(v)) {
    throw std::invalid_argument("FormatBvh: non-finite number");
  }
  char buf[64];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), v);
  if (ec != std::errc()) throw std::invalid_argument("unformattable number");
  return std::string(buf, ptr);
}

std::string FormatVector(const Eigen::Vector3d& v) {
  return FormatNumber(v.x()) + " " + FormatNumber(v.y()) + " " + FormatNumber(v.z());
}

}  // namespace

int BvhClip::FindJoint(const std::string& name) const {
  for (size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

namespace {

// Shared bounds check: clips may be built or edited by hand, so the channel
// layout is not trusted to fit the row.
const double* JointValues(const BvhClip& clip, int frame, int joint) {
  if (frame < 0 || static_cast<size_t>(frame) >= clip.frames.size()) {
    throw std::out_of_range("BVH frame index " + std::to_string(frame) + " out of range");
  }
  if (joint < 0 || static_cast<size_t>(joint) >= clip.joints.size()) {
    throw std::out_of_range("BVH joint index " + std::to_string(joint) + " out of range");
  }
  const BvhJoint& j = clip.joints[static_cast<size_t>(joint)];
  const std::vector<double>& row = clip.frames[static_cast<size_t>(frame)];
  if (j.channel_offset < 0 ||
      static_cast<size_t>(j.channel_offset) + j.channels.size() > row.size()) {
    throw std::out_of_range("BVH joint " + j.name + " channels exceed frame row");
  }
  return row.data() + j.channel_offset;
}

}  // namespace

Eigen::Quaterniond BvhClip::LocalRotation(int frame, int joint) const {
  const double* values = JointValues(*this, frame, joint);
  const BvhJoint& j = joints[static_cast<size_t>(joint)];
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  for (size_t k = 0; k < j.channels.size(); ++k) {
    const double rad = values[k] * kPi / 180.0;
    switch (j.channels[k]) {
      case BvhChannel::kXrotation:
        q = q * Eigen::AngleAxisd(rad, Eigen::Vector3d::UnitX());
        break;
      case BvhChannel::kYrotation:
        q = q * Eigen::AngleAxisd(rad, Eigen::Vector3d::UnitY());
        break;
      case BvhChannel::kZrotation:
        q = q * Eigen::AngleAxisd(rad, Eigen::Vector3d::UnitZ());
        break;
      default:
        break;
    }
  }
  return q.normalized();
}

Eigen::Vector3d BvhClip::LocalTranslation(int frame, int joint) const {
  const double* values = JointValues(*this, frame, joint);
  const BvhJoint& j = joints[static_cast<size_t>(joint)];
  Eigen::Vector3d t = j.offset;
  for (size_t k = 0; k < j.channels.size(); ++k) {
    switch (j.channels[k]) {
      case BvhChannel::kXposition:
        t.x() += values[k];
        break;
      case BvhChannel::kYposition:
        t.y() += values[k];
        break;
      case BvhChannel::kZposition:
        t.z() += values[k];
        break;
      default:
        break;
    }
  }
  return t;
}

std::vector<Eigen::Vector3d> BvhClip::JointPositions(int frame) const {
  if (frame < 0 || static_cast<size_t>(frame) >= frames.size()) {
    throw std::out_of_range("BVH frame index " + std::to_string(frame) + " out of range");
  }
  const size_t n = joints.size();
  std::vector<Eigen::Vector3d> positions(n);
  std::vector<Eigen::Quaterniond> rotations(n);
  for (size_t j = 0; j < n; ++j) {
    const int p = joints[j].parent;
    // One forward pass is only valid if parents come first.
    if (p < -1 || p >= static_cast<int>(j)) {
      throw std::out_of_range("BVH joint " + joints[j].name +
                              " has a parent that does not precede it");
    }
    const int ji = static_cast<int>(j);
    const Eigen::Vector3d t = LocalTranslation(frame, ji);
    const Eigen::Quaterniond r = LocalRotation(frame, ji);
    if (p < 0) {
      positions[j] = t;
      rotations[j] = r;
    } else {
      const auto ps = static_cast<size_t>(p);
      positions[j] = positions[ps] + rotations[ps] * t;
      rotations[j] = rotations[ps] * r;
    }
  }
  return positions;
}

BvhClip ParseBvh(std::string_view text, const std::string& source_name) {
  return Parser(text, source_name).Parse();
}

BvhClip LoadBvh(const std::string& path) {
  const std::string shown = Printable(path, path.size(), /*escape_high=*/false);
  std::error_code fs_error;
  // Opening a directory "succeeds" on Linux and then fails obscurely on read.
  if (std::filesystem::is_directory(path, fs_error)) {
    throw InputError(shown + ": is a directory, not a BVH file");
  }
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int err = errno;
    throw InputError(shown + ": cannot open BVH file" +
                     (err != 0 ? std::string(": ") + std::strerror(err) : ""));
  }
  std::string data;
  char buf[1 << 16];
  while (in.read(buf, sizeof(buf)) || in.gcount() > 0) {
    data.append(buf, static_cast<size_t>(in.gcount()));
  }
  if (in.bad()) throw InputError(shown + ": error reading BVH file");
  return ParseBvh(data, path);
}

std::string FormatBvh(const BvhClip& clip) {
  const size_t n = clip.joints.size();
  std::vector<std::vector<int>> children(n);
  int roots = 0;
  for (size_t j = 0; j < n; ++j) {
    const BvhJoint& joint = clip.joints[j];
    if (joint.parent < -1 || joint.parent >= static_cast<int>(j)) {
      throw std::invalid_argument("FormatBvh: joint " + joint.name +
                                  " has a parent that does not precede it");
    }
    if (joint.parent < 0) {
      ++roots;
    } else {
      children[static_cast<size_t>(joint.parent)].push_back(static_cast<int>(j));
    }
    bool bad_name = joint.name.empty();
    for (const char c : joint.name) {
      bad_name = bad_name || IsSpace(c) || c == '{' || c == '}';
    }
    if (bad_name) {
      throw std::invalid_argument("FormatBvh: joint name '" + joint.name +
                                  "' is empty or has whitespace or braces");
    }
  }
  // ParseBvh accepts exactly one ROOT, so anything else would not round-trip.
  if (roots != 1 || clip.joints[0].parent != -1) {
    throw std::invalid_argument("FormatBvh: clip must have exactly one root");
  }

  std::string out = "HIERARCHY\n";
  std::vector<int> order;  // Depth-first order in which columns are written.
  order.reserve(n);
  // Explicit stack of (joint, next child) so hand-built deep chains cannot
  // overflow the call stack.
  std::vector<std::pair<int, size_t>> stack = {{0, 0}};
  while (!stack.empty()) {
    auto& [j, next_child] = stack.back();
    const BvhJoint& joint = clip.joints[static_cast<size_t>(j)];
    const std::string indent(stack.size() - 1, '\t');
    if (next_child == 0) {
      order.push_back(j);
      out += indent + (joint.parent < 0 ? "ROOT " : "JOINT ") + joint.name + "\n" + indent + "{\n";
      out += indent + "\tOFFSET " + FormatVector(joint.offset) + "\n";
      if (!joint.channels.empty()) {
        out += indent + "\tCHANNELS " + std::to_string(joint.channels.size());
        for (const BvhChannel c : joint.channels) {
          out += " ";
          out += ChannelName(c);
        }
        out += "\n";
      }
    }
    const std::vector<int>& kids = children[static_cast<size_t>(j)];
    if (next_child < kids.size()) {
      const int child = kids[next_child++];
      stack.emplace_back(child, 0);  // Invalidates j/next_child; loop re-binds.
      continue;
    }
    if (joint.has_end_site) {
      out += indent + "\tEnd Site\n" + indent + "\t{\n" + indent + "\t\tOFFSET " +
             FormatVector(joint.end_site_offset) + "\n" + indent + "\t}\n";
    }
    out += indent + "}\n";
    stack.pop_back();
  }

  out += "MOTION\nFrames: " + std::to_string(clip.frames.size()) + "\n";
  out += "Frame Time: " + FormatNumber(clip.frame_time_s) + "\n";
  for (const std::vector<double>& row : clip.frames) {
    bool first = true;
    // Columns follow each joint's channel_offset so a hand-built clip whose
    // joints are not in depth-first order still writes a consistent file.
    for (const int j : order) {
      const BvhJoint& joint = clip.joints[static_cast<size_t>(j)];
      if (joint.channel_offset < 0 ||
          static_cast<size_t>(joint.channel_offset) + joint.channels.size() > row.size()) {
        throw std::invalid_argument("FormatBvh: joint " + joint.name +
                                    " channels exceed frame row");
      }
      for (size_t k = 0; k < joint.channels.size(); ++k) {
        if (!first) out += " ";
        first = false;
        out += FormatNumber(row[static_cast<size_t>(joint.channel_offset) + k]);
      }
    }
    out += "\n";
  }
  return out;
}

}  // namespace mocap::sim
