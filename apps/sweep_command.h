#pragma once
// `mocap sweep --cases N --seed S --out DIR [--rendered K] [--threads T] [--base SCENARIO]`:
// the robustness sweep (scenarios/sweep.h). Writes DIR/sweep.json (every case: what was drawn,
// pass, and for a failure its stage and reason; the summary: cases, passed, redrawn), prints a
// line per case as it finishes and the failures' table. Exit 0 when every case passes, 3 when
// one does not.

#include <atomic>
#include <cstdint>
#include <string>

namespace mocap::apps {

struct SweepArgs {
  int cases = 20;
  uint64_t seed = 1;
  int rendered = 0;
  int threads = 1;
  int only = -1;  // run this case alone (the same draw as in the sweep) and write its metrics.json
  std::string out;
  std::string base = "scenarios/default.yaml";  // models, marker set and defaults of every case
};

// `stop` (Ctrl-C) ends the sweep after the cases finished: sweep.json holds them, exit 1.
int Sweep(const SweepArgs& args, const std::atomic<bool>* stop);

}  // namespace mocap::apps
