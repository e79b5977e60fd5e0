#include "io/rigid_body_file.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <fstream>
#include <set>

#include "core/error.h"

namespace mocap::io {
namespace {

std::vector<double> Numbers(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

void WriteRigidBodies(const std::vector<recon::RigidBodyDefinition>& bodies,
                      const std::string& path) {
  YAML::Emitter out;
  out.SetDoublePrecision(9);  // nanometres
  out << YAML::BeginMap << YAML::Key << "format" << YAML::Value << "mocap-rigid-bodies";
  out << YAML::Key << "version" << YAML::Value << 1;
  out << YAML::Key << "bodies" << YAML::Value << YAML::BeginSeq;
  for (const recon::RigidBodyDefinition& body : bodies) {
    out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << body.name;
    out << YAML::Key << "diameter_m" << YAML::Value << body.diameter_m;
    out << YAML::Key << "pivot_m" << YAML::Value << YAML::Flow << Numbers(body.pivot);
    out << YAML::Key << "markers" << YAML::Value << YAML::BeginSeq;
    for (const Eigen::Vector3d& m : body.markers) out << YAML::Flow << Numbers(m);
    out << YAML::EndSeq;
    if (body.start_position)
      out << YAML::Key << "start_position_m" << YAML::Value << YAML::Flow
          << Numbers(*body.start_position);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  std::ofstream file(path);
  file << "# mocap rigid bodies: see io/rigid_body_file.h for the format\n" << out.c_str() << "\n";
  if (!file) throw RuntimeFailure(path + ": cannot write the rigid body file");
}

const std::vector<std::string_view>& RigidBodyKeys() {
  static const std::vector<std::string_view> kKeys = {"name", "diameter_m", "pivot_m", "markers",
                                                      "start_position_m"};
  return kKeys;
}

recon::RigidBodyDefinition ParseRigidBody(const YamlNode& entry,
                                          const std::vector<std::string>& more_keys) {
  if (!entry.IsMap()) entry.Fail("expected a body: {name, markers, ...}");
  const std::vector<std::string_view>& keys = RigidBodyKeys();
  for (const auto& [key, value] : entry.Entries()) {
    if (std::find(keys.begin(), keys.end(), key) == keys.end() &&
        std::find(more_keys.begin(), more_keys.end(), key) == more_keys.end())
      value.Fail("unknown key '" + key +
                 "' of a rigid body (name, diameter_m, pivot_m, markers, start_position_m)");
  }
  recon::RigidBodyDefinition body;
  body.name = entry["name"].AsString();
  body.diameter_m = entry.Get("diameter_m", body.diameter_m);
  if (entry.Has("pivot_m")) body.pivot = entry["pivot_m"].AsVector3();
  for (const YamlNode& m : entry["markers"].Elements()) body.markers.push_back(m.AsVector3());
  if (entry.Has("start_position_m")) body.start_position = entry["start_position_m"].AsVector3();
  try {
    recon::ValidateRigidBody(body, {});
  } catch (const InputError& e) {
    entry.Fail(e.what());
  }
  return body;
}

std::vector<recon::RigidBodyDefinition> ReadRigidBodies(const std::string& path) {
  const YamlNode root = YamlNode::LoadFile(path);
  root.RequireKeys({"format", "version", "bodies"});
  if (root["format"].AsString() != "mocap-rigid-bodies")
    root["format"].Fail("expected 'mocap-rigid-bodies'");
  if (root["version"].AsInt() != 1)
    root["version"].Fail("unsupported version (this build reads 1)");
  std::vector<recon::RigidBodyDefinition> bodies;
  std::set<std::string> names;
  for (const YamlNode& entry : root["bodies"].Elements()) {
    bodies.push_back(ParseRigidBody(entry));
    if (!names.insert(bodies.back().name).second)
      entry["name"].Fail("a second body named '" + bodies.back().name + "'");
  }
  if (bodies.empty()) root["bodies"].Fail("no bodies");
  return bodies;
}

}  // namespace mocap::io
