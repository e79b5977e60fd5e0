// The `mocap` command line: thin. Parses, wires the stages, prints; the work is in the libraries.
//
//   mocap info [--scenario S]            the model's links, DOF, markers and the rig's cameras
//   mocap simulate SCENARIO --out DIR    frames (frames.bin) + ground truth + true calibration
//   mocap run SCENARIO --out DIR         the main job (grows one stage per issue): for now
//                                        simulate, render and score render speed
//
// Exit status: 0 ok; 3 a scenario threshold failed; 2 bad input or usage; 1 runtime failure.

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <unistd.h>

#include "capture/frame_file.h"
#include "capture/sim_source.h"
#include "core/error.h"
#include "io/calibration_file.h"
#include "scenarios/scenario.h"

namespace mocap {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

struct Loaded {
  scenarios::Scenario scenario;
  std::unique_ptr<sim::HumanoidModel> model;
  recon::Rig rig;
};

Loaded Load(const std::string& scenario_path) {
  Loaded l;
  l.scenario = scenarios::LoadScenario(scenario_path);
  sim::ModelOptions mo;
  mo.models_dir = l.scenario.models_dir;
  mo.height_m = l.scenario.subject_height_m;
  mo.markers = MarkerSet::Load(l.scenario.marker_set);
  mo.props = l.scenario.props;
  l.model = sim::HumanoidModel::Build(mo);
  l.rig = sim::MakeRingRig(l.scenario.rig);
  return l;
}

int Info(const std::string& scenario_path) {
  Loaded l = Load(scenario_path);
  const mjModel* m = l.model->model();
  std::printf("model: %zu links, nv = %d DOF, nq = %d, %d markers (%s, %.0f mm)\n",
              l.model->link_bodies().size(), m->nv, m->nq, l.model->markers().size(),
              l.model->markers().name.c_str(), l.model->markers().diameter_m * 1000);
  std::printf("\nlinks (body: joints)\n");
  for (int b : l.model->link_bodies()) {
    std::string joints;
    for (int j = 0; j < m->njnt; ++j) {
      if (m->jnt_bodyid[j] != b) continue;
      static const char* kType[] = {"free", "ball", "slide", "hinge"};
      joints += std::string(joints.empty() ? "" : ", ") + mj_id2name(m, mjOBJ_JOINT, j) + " (" + kType[m->jnt_type[j]] + ")";
    }
    std::printf("  %-12s %s\n", mj_id2name(m, mjOBJ_BODY, b), joints.c_str());
  }
  std::printf("\nmarkers (name: body, offset m)\n");
  for (const MarkerSpec& s : l.model->markers().markers) {
    std::printf("  %-5s %-11s %+.3f %+.3f %+.3f\n", s.name.c_str(), s.body.c_str(), s.offset.x(), s.offset.y(), s.offset.z());
  }
  std::printf("\ncameras (%.0f fps)\n", l.rig.fps);
  for (const recon::RigCamera& c : l.rig.cameras) {
    const Eigen::Vector3d p = c.CenterInWorld();
    std::printf("  %-5s %s %dx%d f=%.1f px at (%+.2f, %+.2f, %+.2f) m\n", c.name.c_str(),
                recon::CameraModelName(c.intrinsics.model_id).c_str(), c.intrinsics.width,
                c.intrinsics.height, c.intrinsics.fx(), p.x(), p.y(), p.z());
  }
  return 0;
}

// Simulates and renders the scenario, writing frames and truth into `out`. Returns metrics.
nlohmann::json Simulate(Loaded& l, const std::string& out, const std::string& gl,
                        int64_t max_frames, bool write_frames) {
  scenarios::Scenario& s = l.scenario;
  if (!gl.empty()) {
    const auto b = sim::GlBackendFromName(gl);
    if (!b) throw InputError("--gl: expected auto, egl or osmesa, got '" + gl + "'");
    s.source.gl = *b;
  }
  std::filesystem::create_directories(out);
  io::WriteCalibration(l.rig, out + "/calibration_true.yaml");
  capture::SimSource source(*l.model, sim::MakeMotionSequence(l.model->model(), s.motion, s.start),
                            l.rig, s.source);
  std::vector<std::pair<int, int>> sizes;
  for (const auto& c : l.rig.cameras) sizes.emplace_back(c.intrinsics.width, c.intrinsics.height);
  std::unique_ptr<capture::FrameFileWriter> frames;
  if (write_frames) frames = std::make_unique<capture::FrameFileWriter>(out + "/frames.bin", sizes);
  std::ofstream qpos(out + "/truth_qpos.csv"), markers(out + "/truth_markers.csv"), views(out + "/truth_views.csv");
  const mjModel* m = l.model->model();
  for (std::ofstream* f : {&qpos, &markers, &views}) f->precision(10);
  qpos << "frame,time_s";
  for (int i = 0; i < m->nq; ++i) qpos << ",q" << i;
  qpos << "\n";
  markers << "frame,marker,x_m,y_m,z_m\n";
  views << "frame,camera,marker,in_view,visible,visible_fraction,merged,u_px,v_px\n";

  const int64_t total = max_frames > 0 ? std::min(max_frames, source.num_frames()) : source.num_frames();
  const bool tty = isatty(STDERR_FILENO);
  const auto t0 = std::chrono::steady_clock::now();
  int64_t done = 0;
  double render_s = 0;
  while (done < total && !g_stop) {
    const auto r0 = std::chrono::steady_clock::now();
    std::optional<capture::FrameSet> set = source.Next();
    render_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count();
    if (!set) break;
    const sim::GroundTruthFrame& t = source.truth();
    if (frames) frames->Write(*set);
    qpos << t.frame_id << "," << t.time_s;
    for (double q : t.qpos) qpos << "," << q;
    qpos << "\n";
    for (int k = 0; k < l.model->markers().size(); ++k) {
      markers << t.frame_id << "," << l.model->markers().markers[k].name << "," << t.marker_world[k].x()
              << "," << t.marker_world[k].y() << "," << t.marker_world[k].z() << "\n";
    }
    for (size_t c = 0; c < t.views.size(); ++c) {
      for (int k = 0; k < l.model->markers().size(); ++k) {
        const sim::MarkerView& v = t.views[c][k];
        views << t.frame_id << "," << l.rig.cameras[c].name << "," << l.model->markers().markers[k].name << ","
              << v.in_view << "," << v.visible << "," << v.visible_fraction << "," << v.merged << ","
              << v.pixel.x() << "," << v.pixel.y() << "\n";
      }
    }
    ++done;
    if (tty && (done % 26 == 0 || done == total)) {
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double eta = el / done * (total - done);
      std::fprintf(stderr, "\r[%-30s] %lld/%lld frames, ETA %.0f s ",
                   std::string(static_cast<size_t>(30.0 * done / total), '#').c_str(),
                   static_cast<long long>(done), static_cast<long long>(total), eta);
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  nlohmann::json metrics;
  metrics["scenario"] = s.name;
  metrics["frames"] = done;
  metrics["cameras"] = l.rig.cameras.size();
  metrics["markers"] = l.model->markers().size();
  metrics["interrupted"] = g_stop.load();
  metrics["timing"]["render_fps"] = render_s > 0 ? done * l.rig.cameras.size() / render_s : 0.0;
  metrics["render"]["gl"] = source.gl_description();
  metrics["render"]["camera_frames"] = done * l.rig.cameras.size();
  return metrics;
}

void WriteMetrics(const nlohmann::json& metrics, const std::string& out) {
  const std::string tmp = out + "/metrics.json.tmp";
  {
    std::ofstream f(tmp);
    f << metrics.dump(2) << "\n";
    if (!f) throw RuntimeFailure(out + "/metrics.json: cannot write");
  }
  std::filesystem::rename(tmp, out + "/metrics.json");  // never a half-written metrics file
}

// Threshold keys are "block.field_min" / "block.field_max" (e.g. "timing.render_fps_min").
int CheckThresholds(const scenarios::Scenario& s, const nlohmann::json& metrics) {
  int failed = 0;
  for (const auto& [key, limit] : s.thresholds) {
    const bool is_min = key.size() > 4 && key.substr(key.size() - 4) == "_min";
    const bool is_max = key.size() > 4 && key.substr(key.size() - 4) == "_max";
    const std::string path = "/" + key.substr(0, key.size() - (is_min || is_max ? 4 : 0));
    nlohmann::json::json_pointer ptr(std::string(path).replace(path.find('.'), 1, "/"));
    if (!(is_min || is_max) || !metrics.contains(ptr)) {
      throw InputError(s.file + ": thresholds." + key + ": no such metric (use block.field_min or _max)");
    }
    const double v = metrics[ptr].get<double>();
    if ((is_min && v < limit) || (is_max && v > limit)) {
      std::fprintf(stderr, "mocap: threshold failed: %s = %g, limit %g\n", key.c_str(), v, limit);
      ++failed;
    }
  }
  return failed;
}

}  // namespace
}  // namespace mocap

int main(int argc, char** argv) {
  using namespace mocap;
  CLI::App app{"mocap: real-time optical motion capture and its digital twin"};
  app.require_subcommand(1);
  std::string scenario, out, gl;
  int64_t max_frames = 0;
  auto* info = app.add_subcommand("info", "print the model's links, DOF, markers and the rig's cameras");
  info->add_option("--scenario", scenario, "scenario file")->default_val("scenarios/default.yaml");
  auto* simulate = app.add_subcommand("simulate", "simulate and render; write frames, truth and calibration");
  simulate->add_option("scenario", scenario, "scenario file")->required();
  simulate->add_option("--out", out, "output folder")->required();
  simulate->add_option("--gl", gl, "GL backend: auto, egl, osmesa (overrides the scenario)");
  simulate->add_option("--frames", max_frames, "stop after this many frame sets");
  auto* run = app.add_subcommand("run", "the main job on a scenario; writes metrics.json");
  run->add_option("scenario", scenario, "scenario file")->required();
  run->add_option("--out", out, "output folder")->required();
  run->add_option("--gl", gl, "GL backend: auto, egl, osmesa (overrides the scenario)");
  run->add_option("--frames", max_frames, "stop after this many frame sets");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  try {
    if (info->parsed()) return Info(scenario);
    const bool is_run = run->parsed();
    Loaded loaded = Load(scenario);
    nlohmann::json metrics = Simulate(loaded, out, gl, max_frames, /*write_frames=*/!is_run);
    WriteMetrics(metrics, out);
    std::printf("%-28s %s\n", "scenario", metrics["scenario"].get<std::string>().c_str());
    std::printf("%-28s %lld x %zu cameras\n", "frames", static_cast<long long>(metrics["frames"].get<int64_t>()),
                metrics["cameras"].get<size_t>());
    std::printf("%-28s %.1f camera frames/s (%s)\n", "timing.render_fps", metrics["timing"]["render_fps"].get<double>(),
                metrics["render"]["gl"].get<std::string>().c_str());
    std::printf("%-28s %s\n", "output", out.c_str());
    if (g_stop) {
      std::fprintf(stderr, "mocap: interrupted; wrote what was done\n");
      return 1;
    }
    if (is_run && CheckThresholds(loaded.scenario, metrics) > 0) return 3;
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "mocap: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mocap: error: %s\n", e.what());
    return 1;
  }
}
