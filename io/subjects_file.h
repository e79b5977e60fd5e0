#pragma once
// Subjects files (YAML): who shares the volume and where each stands to be labeled from the
// start pose, for the live rig (`mocap live --subjects`). `mocap run` writes one for a scenario
// of several subjects, so that a replay of its blobs labels them as the run did.
//
//   format: mocap-subjects
//   version: 1
//   subjects:
//     - {name: S1, start_xy_m: [-1.4, -1.4]}   # labels S1:MARKER; its start mark on the floor
//     - {name: S2, start_xy_m: [1.4, -1.4]}
//     - {name: S3, start_xy_m: none}           # no mark: labeled wherever it stands in the start
//                                              # pose, among the markers no other subject holds

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "core/marker_set.h"

namespace mocap::io {

struct SubjectMark {
  std::string name;                           // letters, digits, '_', '-'
  std::optional<Eigen::Vector2d> start_xy_m;  // world x, y (m); none: wherever it stands
};

// A name fit for labels and folders (a subject's, a rigid body's): letters, digits, '_', '-'.
bool IsPlainName(const std::string& name);
// Every subject's labels in turn: the marker set's for one subject (`subjects` of one, or
// none), NAME:MARKER for several.
std::vector<std::string> SubjectMarkerLabels(const MarkerSet& markers,
                                             const std::vector<std::string>& subjects);
// Where a subject's figure files go in an output folder: the folder itself for one subject
// (an empty name), subjects/NAME/ of it for several.
std::string SubjectDir(const std::string& out, const std::string& name);

// RuntimeFailure naming the path when it cannot be written.
void WriteSubjects(const std::vector<SubjectMark>& subjects, const std::string& path);
// InputError naming the file, line and key: an unknown key, a name twice or not plain, a mark
// that is not [x, y] of finite numbers or none, no subject.
std::vector<SubjectMark> ReadSubjects(const std::string& path);

}  // namespace mocap::io
