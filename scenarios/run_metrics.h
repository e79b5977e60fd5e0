#pragma once
// metrics.json (the DESIGN.md contract) from a pipeline run, and the scenario's thresholds
// checked against it: what `mocap run` writes and exits 3 on, and what the scenario library's
// regression test asserts.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "scenarios/pipeline.h"
#include "scenarios/scenario.h"

namespace mocap::scenarios {

nlohmann::json RunMetrics(const Scenario& scenario, const PipelineResult& result);

// The blocks that could not be computed, one line each ("joints: the subject could not be
// measured: ..."): a run with any of them exits 3. (A block names its cause under "reason"; the
// gaps block's null fill errors when nothing was filled are a "note", not a failure.)
std::vector<std::string> UncomputedBlocks(const nlohmann::json& metrics);

// The thresholds the metrics miss, one line each ("labeling.accuracy_min: 0.9981 < 0.999").
// InputError naming the scenario file for a threshold whose metric does not exist.
std::vector<std::string> FailedThresholds(const Scenario& scenario, const nlohmann::json& metrics);

}  // namespace mocap::scenarios
