#include "core/marker_set.h"

#include <set>

#include "core/yaml_util.h"

namespace mocap {

MarkerSet MarkerSet::Load(const std::string& path) {
  const YamlNode root = YamlNode::LoadFile(path);
  root.RequireKeys({"version", "set", "diameter_m", "markers"});
  if (root["version"].AsInt() != 1) root["version"].Fail("unsupported version (expected 1)");
  MarkerSet set;
  set.name = root["set"].AsString();
  set.diameter_m = root["diameter_m"].AsDouble();
  if (set.diameter_m < 0.003 || set.diameter_m > 0.05) {
    root["diameter_m"].Fail("marker diameter must be within 3 mm .. 50 mm");
  }
  std::set<std::string> seen;
  for (const YamlNode& m : root["markers"].Elements()) {
    m.RequireKeys({"name", "body", "offset"});
    MarkerSpec spec{m["name"].AsString(), m["body"].AsString(), m["offset"].AsVector3()};
    if (spec.name.empty()) m["name"].Fail("empty marker name");
    if (!seen.insert(spec.name).second) m["name"].Fail("duplicate marker name '" + spec.name + "'");
    if (spec.offset.norm() > 1.0) m["offset"].Fail("offset further than 1 m from its body");
    set.markers.push_back(std::move(spec));
  }
  if (set.markers.empty()) root["markers"].Fail("no markers");
  return set;
}

int MarkerSet::Find(const std::string& marker_name) const {
  for (int i = 0; i < size(); ++i) {
    if (markers[i].name == marker_name) return i;
  }
  return -1;
}

}  // namespace mocap
