#pragma once
// `mocap export INPUT --format c3d|trc|csv|bvh|glb --out FILE`: a run's output (or a marker
// file) in the formats other tools open.
//
// INPUT is a folder `mocap run` wrote (markers.csv and metrics.json for the markers; joints.csv
// and subject.yaml for the figure) or a marker file: .c3d, .trc, or a markers.csv (with
// --rate). c3d, trc and csv write the marker trajectories; bvh and glb the figure (and, in the
// .glb, the markers beside it), which needs a run folder.

#include <string>

#include "figure_io/gltf_writer.h"
#include "io/marker_recording.h"

namespace mocap::apps {

// A recording's markers as the .glb shows them beside the figure.
figure_io::MarkerTracks MarkerTracksOf(const io::MarkerRecording& recording);

struct ExportArgs {
  std::string input;
  std::string format;
  std::string out;
  double rate_hz = 0;      // a bare markers.csv's frame rate (the file does not hold it)
  std::string marker_set;  // the marker set the subject file is for
  bool strict = false;     // refuse a C3D's bends of the guide instead of reading them
};

// Returns the exit status; InputError on bad input (naming the file and what is wrong).
int Export(const ExportArgs& args);

}  // namespace mocap::apps
