#pragma once
// Strict reading of YAML config files: every error names file, line and key, and unknown keys
// are errors (a typo in a scenario must never be silently ignored).

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <initializer_list>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace mocap {

// A YAML node plus where it came from, so every error can say "file:line: key: what".
class YamlNode {
 public:
  YamlNode(YAML::Node node, std::string file, std::string path)
      : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {}

  // Parses a file; a missing file or a syntax error is an InputError naming file and line.
  static YamlNode LoadFile(const std::string& file);
  // Parses text; `file` is only used in messages.
  static YamlNode LoadString(const std::string& text, const std::string& file);

  bool IsMap() const { return node_.IsMap(); }
  bool IsScalar() const { return node_.IsScalar(); }
  bool Has(std::string_view key) const;
  // Throws unless this is a map whose keys are all in `allowed`.
  void RequireKeys(std::initializer_list<std::string_view> allowed) const;
  void RequireKeys(std::span<const std::string_view> allowed) const;
  // Child by key; throws when missing.
  YamlNode operator[](std::string_view key) const;
  // Sequence elements; throws when this is not a sequence.
  std::vector<YamlNode> Elements() const;
  // Map entries (key, value) in file order.
  std::vector<std::pair<std::string, YamlNode>> Entries() const;

  double AsDouble() const;
  int64_t AsInt() const;
  bool AsBool() const;
  std::string AsString() const;
  Eigen::Vector3d AsVector3() const;
  std::vector<double> AsDoubles() const;

  // Typed getters with defaults for optional keys.
  double Get(std::string_view key, double fallback) const;
  int64_t Get(std::string_view key, int64_t fallback) const;
  int Get(std::string_view key, int fallback) const;
  bool Get(std::string_view key, bool fallback) const;
  std::string Get(std::string_view key, const char* fallback) const;

  // Throws an InputError "file:line: path: message".
  [[noreturn]] void Fail(const std::string& message) const;
  // "file:line" of this node.
  std::string Where() const;
  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }

 private:
  YAML::Node node_;
  std::string file_;
  std::string path_;
};

// A point on the floor, `[x, y]` of finite numbers (m), or the word `none` (nullopt); an
// InputError naming the node otherwise.
std::optional<Eigen::Vector2d> FloorPointOrNone(const YamlNode& node);

}  // namespace mocap
