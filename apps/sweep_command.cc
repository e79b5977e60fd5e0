#include "apps/sweep_command.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "scenarios/pipeline.h"
#include "scenarios/run_metrics.h"
#include "scenarios/sweep.h"

namespace mocap::apps {

namespace {

// One case again, its whole metrics.json written: what a failing case's line points to.
int RunOne(const scenarios::Scenario& base, const SweepArgs& a) {
  int redrawn = 0;
  nlohmann::json drawn;
  const scenarios::Scenario s =
      scenarios::DrawCase(base, a.seed, a.only, a.only < a.rendered, &redrawn, &drawn);
  // The draw is written first: a case whose run throws is still there to look at.
  std::ofstream(a.out + "/case.json")
      << nlohmann::json{{"index", a.only}, {"drawn", drawn}, {"redrawn", redrawn}}.dump(2) << "\n";
  const nlohmann::json metrics = scenarios::RunMetrics(s, scenarios::RunPipeline(s));
  std::ofstream(a.out + "/metrics.json") << metrics.dump(2) << "\n";
  const scenarios::SweepCase c = scenarios::JudgeCase(metrics);
  std::printf("case %d: %s%s%s\n", a.only, c.pass ? "pass" : "FAIL ",
              c.pass ? "" : (c.stage + ": ").c_str(), c.reason.c_str());
  return c.pass ? 0 : 3;
}

}  // namespace

int Sweep(const SweepArgs& a, const std::atomic<bool>* stop) {
  const scenarios::Scenario base = scenarios::LoadScenario(a.base);
  scenarios::SweepOptions o;
  o.cases = a.cases;
  o.seed = a.seed;
  o.rendered = a.rendered;
  o.threads = a.threads;
  o.stop = stop;
  if (const std::string problem = o.Validate(); !problem.empty()) throw InputError(problem);
  if (a.only >= a.cases)
    throw InputError("--case: must be below --cases (" + std::to_string(a.cases) + ")");
  std::filesystem::create_directories(a.out);
  if (a.only >= 0) return RunOne(base, a);
  std::printf("sweep: %d cases (%d rendered), seed %llu\n", o.cases, o.rendered,
              static_cast<unsigned long long>(o.seed));
  std::fflush(stdout);
  const nlohmann::json sweep =
      scenarios::RunSweep(base, o, [&](const scenarios::SweepCase& c, int done) {
        const nlohmann::json& d = c.drawn;
        std::printf("[%3d/%3d] case %3d %-8s %2zu cameras %-7s %-13s %5.1f s  %s%s%s\n", done,
                    o.cases, c.index, c.rendered ? "rendered" : "analytic",
                    d.contains("cameras") ? d["cameras"].size() : 0, d.value("layout", "?").c_str(),
                    d.contains("subject") ? d["subject"]["motion"].get<std::string>().c_str() : "?",
                    c.wall_s, c.pass ? "pass" : "FAIL ", c.pass ? "" : (c.stage + ": ").c_str(),
                    c.pass ? "" : c.reason.c_str());
        std::fflush(stdout);
      });
  const std::string path = a.out + "/sweep.json";
  {
    std::ofstream f(path);
    f << sweep.dump(2) << "\n";
    if (!f) throw RuntimeFailure(path + ": cannot write");
  }
  const nlohmann::json& s = sweep["summary"];
  const int cases = s["cases"].get<int>(), passed = s["passed"].get<int>();
  std::printf("\n%-10s %d\n%-10s %d (%.1f%%)\n%-10s %d\n", "cases", cases, "passed", passed,
              cases > 0 ? 100.0 * passed / cases : 0.0, "redrawn", s["redrawn"].get<int>());
  if (s.contains("wall_s_median"))
    std::printf("%-10s %.1f s per case (median)\n", "wall", s["wall_s_median"].get<double>());
  std::printf("%-10s %s\n", "output", path.c_str());
  if (s["interrupted"].get<bool>()) {
    std::fprintf(stderr, "mocap: interrupted after %d of %d cases; sweep.json holds them\n", cases,
                 a.cases);
    return 1;
  }
  return passed == cases ? 0 : 3;
}

}  // namespace mocap::apps
