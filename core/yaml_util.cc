#include "core/yaml_util.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace mocap {

YamlNode YamlNode::LoadFile(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file + ": cannot open file");
  std::stringstream ss;
  ss << in.rdbuf();
  return LoadString(ss.str(), file);
}

YamlNode YamlNode::LoadString(const std::string& text, const std::string& file) {
  try {
    YAML::Node root = YAML::Load(text);
    if (!root.IsDefined() || root.IsNull()) throw InputError(file + ": empty document");
    return YamlNode(root, file, "");
  } catch (const YAML::Exception& e) {
    throw InputError(file + ":" + std::to_string(e.mark.line + 1) +
                     ": YAML syntax error: " + e.msg);
  }
}

std::string YamlNode::Where() const {
  const YAML::Mark mark = node_.Mark();
  if (mark.is_null()) return file_;
  return file_ + ":" + std::to_string(mark.line + 1);
}

void YamlNode::Fail(const std::string& message) const {
  throw InputError(Where() + ": " + (path_.empty() ? std::string("(top level)") : path_) + ": " +
                   message);
}

bool YamlNode::Has(std::string_view key) const {
  return node_.IsMap() && node_[std::string(key)].IsDefined();
}

void YamlNode::RequireKeys(std::initializer_list<std::string_view> allowed) const {
  RequireKeys(std::span<const std::string_view>(allowed.begin(), allowed.size()));
}

void YamlNode::RequireKeys(std::span<const std::string_view> allowed) const {
  if (!node_.IsMap()) Fail("expected a map");
  for (const auto& kv : node_) {
    const std::string key = kv.first.as<std::string>();
    bool known = false;
    for (std::string_view a : allowed) known = known || a == key;
    if (!known) {
      std::string list;
      for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      const YAML::Mark mark = kv.first.Mark();
      throw InputError(file_ + ":" + std::to_string(mark.line + 1) + ": " +
                       (path_.empty() ? key : path_ + "." + key) + ": unknown key (known: " + list +
                       ")");
    }
  }
}

YamlNode YamlNode::operator[](std::string_view key) const {
  const std::string child_path = path_.empty() ? std::string(key) : path_ + "." + std::string(key);
  if (!node_.IsMap()) Fail("expected a map with key '" + std::string(key) + "'");
  YAML::Node child = node_[std::string(key)];
  if (!child.IsDefined()) Fail("missing required key '" + std::string(key) + "'");
  return YamlNode(child, file_, child_path);
}

std::vector<YamlNode> YamlNode::Elements() const {
  if (!node_.IsSequence()) Fail("expected a list");
  std::vector<YamlNode> out;
  for (size_t i = 0; i < node_.size(); ++i) {
    out.emplace_back(node_[i], file_, path_ + "[" + std::to_string(i) + "]");
  }
  return out;
}

std::vector<std::pair<std::string, YamlNode>> YamlNode::Entries() const {
  if (!node_.IsMap()) Fail("expected a map");
  std::vector<std::pair<std::string, YamlNode>> out;
  for (const auto& kv : node_) {
    const std::string key = kv.first.as<std::string>();
    out.emplace_back(key, YamlNode(kv.second, file_, path_.empty() ? key : path_ + "." + key));
  }
  return out;
}

double YamlNode::AsDouble() const {
  if (!node_.IsScalar()) Fail("expected a number");
  double v = 0;
  if (!YAML::convert<double>::decode(node_, v) || !std::isfinite(v)) {
    Fail("expected a finite number, got '" + node_.Scalar() + "'");
  }
  return v;
}

int64_t YamlNode::AsInt() const {
  if (!node_.IsScalar()) Fail("expected an integer");
  int64_t v = 0;
  if (!YAML::convert<int64_t>::decode(node_, v)) {
    Fail("expected an integer, got '" + node_.Scalar() + "'");
  }
  return v;
}

bool YamlNode::AsBool() const {
  bool v = false;
  if (!node_.IsScalar() || !YAML::convert<bool>::decode(node_, v)) {
    Fail("expected true or false");
  }
  return v;
}

std::string YamlNode::AsString() const {
  if (!node_.IsScalar()) Fail("expected a string");
  return node_.Scalar();
}

std::vector<double> YamlNode::AsDoubles() const {
  std::vector<double> out;
  for (const YamlNode& e : Elements()) out.push_back(e.AsDouble());
  return out;
}

Eigen::Vector3d YamlNode::AsVector3() const {
  const std::vector<double> v = AsDoubles();
  if (v.size() != 3) Fail("expected a list of 3 numbers, got " + std::to_string(v.size()));
  return {v[0], v[1], v[2]};
}

double YamlNode::Get(std::string_view key, double fallback) const {
  return Has(key) ? (*this)[key].AsDouble() : fallback;
}
int64_t YamlNode::Get(std::string_view key, int64_t fallback) const {
  return Has(key) ? (*this)[key].AsInt() : fallback;
}
int YamlNode::Get(std::string_view key, int fallback) const {
  if (!Has(key)) return fallback;
  const int64_t v = (*this)[key].AsInt();
  if (v < INT32_MIN || v > INT32_MAX) (*this)[key].Fail("integer out of range");
  return static_cast<int>(v);
}
bool YamlNode::Get(std::string_view key, bool fallback) const {
  return Has(key) ? (*this)[key].AsBool() : fallback;
}
std::string YamlNode::Get(std::string_view key, const char* fallback) const {
  return Has(key) ? (*this)[key].AsString() : std::string(fallback);
}

std::optional<Eigen::Vector2d> FloorPointOrNone(const YamlNode& node) {
  if (node.IsScalar() && node.AsString() == "none") return std::nullopt;
  const std::vector<double> xy = node.AsDoubles();
  if (xy.size() != 2 || !std::isfinite(xy[0]) || !std::isfinite(xy[1]))
    node.Fail("expected [x, y] in metres, or none");
  return Eigen::Vector2d(xy[0], xy[1]);
}

}  // namespace mocap
