#pragma once
// `mocap solve INPUT --out DIR [--marker-set SET.yaml] [--static FILE | --subject S.yaml]
// [--rate HZ] [--refine]`:
// another system's labeled markers (a C3D, a TRC or a markers.csv) through our back end: gaps
// filled over the whole take (solve/gap_fill.h), the subject measured from a still stretch of
// the static trial or of the take itself (solve/take.h), the closed-form figure (optionally
// refined), and the usual outputs: joints.csv, joint_centres.csv, figure.bvh, figure.glb, a
// filled markers.c3d (every label of the file; those the marker set does not name carried
// through untouched), subject.yaml, solve.json, and the pictures ik_residual.png (the figure's
// miss of each marker over time) and marker_states.png (each marker measured, filled in the
// file, filled here, or missing).
//
// Everything is read, checked and solved before DIR is touched: bad input (a file cut short, a
// file with no points, a marker set naming labels the file lacks or one that cannot determine a
// joint) is one line naming it, exit 2, and nothing written.

#include <string>

namespace mocap::apps {

struct SolveArgs {
  std::string input;
  std::string out;
  std::string marker_set = "models/markers.yaml";
  std::string static_file;   // the static trial; empty: the first still stretch of the input
  std::string subject_file;  // a subject measured before (subject.yaml): no measurement
  double rate_hz = 0;        // a markers.csv's frame rate (the others hold theirs)
  double still_s = 0.75;     // the still stretch the subject is measured from (as the twin's)
  bool refine = false;       // the least-squares refinement after the closed form
  bool strict = false;       // refuse a C3D that bends the guide instead of reading it
};

// Returns the exit status; InputError on bad input.
int Solve(const SolveArgs& args);

}  // namespace mocap::apps
