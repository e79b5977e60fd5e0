#pragma once
// `mocap body define INPUT --name NAME --out BODY.yaml [--markers A,B,C] [--pivot-m X,Y,Z]
// [--diameter-mm D] [--max-spread-mm S] [--rate HZ]`: a rigid body's definition from a capture
// of it (solve/define_body.h), written as a rigid body file (io/rigid_body_file.h): its
// markers' layout, the pivot at their centroid or where given, and a line of what was
// measured. Bad input (a label the file lacks, a layout that cannot be told from its mirror,
// markers that did not hold rigid) is one line naming it, exit 2, and nothing written.

#include <string>
#include <vector>

namespace mocap::apps {

struct BodyArgs {
  std::string input;
  std::string name;
  std::string out;
  std::vector<std::string> markers;  // the body's labels in the file; empty: all
  std::vector<double> pivot_m;       // where the pivot was in the first whole frame (world)
  double diameter_mm = 14;
  double max_spread_mm = 1.0;
  double rate_hz = 0;  // a markers.csv's frame rate
};

// Returns the exit status; InputError on bad input.
int DefineBody(const BodyArgs& args);

}  // namespace mocap::apps
