#include "io/subjects_file.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>

#include "core/error.h"
#include "core/yaml_util.h"

namespace mocap::io {

bool IsPlainName(const std::string& name) {
  return !name.empty() && name.find_first_not_of(
                              "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") ==
                              std::string::npos;
}

std::vector<std::string> SubjectMarkerLabels(const MarkerSet& markers,
                                             const std::vector<std::string>& subjects) {
  std::vector<std::string> labels;
  for (size_t k = 0; k < std::max<size_t>(1, subjects.size()); ++k)
    for (const MarkerSpec& m : markers.markers)
      labels.push_back(subjects.size() > 1 ? subjects[k] + ":" + m.name : m.name);
  return labels;
}

std::string SubjectDir(const std::string& out, const std::string& name) {
  return name.empty() ? out : out + "/subjects/" + name;
}

void WriteSubjects(const std::vector<SubjectMark>& subjects, const std::string& path) {
  std::ofstream out(path);
  out.precision(10);
  out << "format: mocap-subjects\nversion: 1\nsubjects:\n";
  for (const SubjectMark& s : subjects) {
    out << "  - {name: " << s.name << ", start_xy_m: ";
    if (s.start_xy_m) {
      out << "[" << s.start_xy_m->x() << ", " << s.start_xy_m->y() << "]}\n";
    } else {
      out << "none}\n";
    }
  }
  out.flush();
  if (!out) throw RuntimeFailure(path + ": cannot write the subjects file");
}

std::vector<SubjectMark> ReadSubjects(const std::string& path) {
  const YamlNode root = YamlNode::LoadFile(path);
  root.RequireKeys({"format", "version", "subjects"});
  if (root["format"].AsString() != "mocap-subjects")
    root["format"].Fail("expected 'mocap-subjects'");
  if (root["version"].AsInt() != 1)
    root["version"].Fail("unsupported version (this build reads 1)");
  std::vector<SubjectMark> subjects;
  std::set<std::string> names;
  for (const YamlNode& entry : root["subjects"].Elements()) {
    entry.RequireKeys({"name", "start_xy_m"});
    SubjectMark s;
    s.name = entry["name"].AsString();
    if (!IsPlainName(s.name))
      entry["name"].Fail("a subject's name is letters, digits, '_' and '-'");
    if (!names.insert(s.name).second) entry["name"].Fail("a second subject named '" + s.name + "'");
    s.start_xy_m = FloorPointOrNone(entry["start_xy_m"]);
    subjects.push_back(s);
  }
  if (subjects.empty()) root["subjects"].Fail("no subjects");
  return subjects;
}

}  // namespace mocap::io
