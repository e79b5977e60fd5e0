// The `mocap` command line: thin. Parses, wires the stages, prints; the work is in the libraries.
//
//   mocap info [--scenario S]            the model's links, DOF, markers and the rig's cameras
//   mocap simulate SCENARIO --out DIR    frames (frames.bin) + ground truth + true calibration
//   mocap run SCENARIO --out DIR         the main job (grows one stage per issue): for now
//                                        film, detect, reconstruct, label and score (with
//                                        the true calibration)
//   mocap sweep --cases N --out DIR      random studios, sensors and subjects, each run end to end
//   mocap plan ROOM --cameras N --out DIR  where to put a studio's cameras, beside the ring
//   mocap calibrate INPUT --out DIR      wand + L-frame calibration of a scenario (filmed by the
//                                        twin), a frame recording or a detections CSV; writes
//                                        calibration.yaml and calibration_report.json
//
// Exit status: 0 ok; 3 a scenario threshold failed or (run) a metrics block could not be
// computed (its figures null, with the reason), or (calibrate) a camera could not be calibrated
// (the others are written); 2 bad input or usage; 1 runtime failure.

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "apps/body_command.h"
#include "apps/export_command.h"
#include "apps/live_command.h"
#include "apps/live_commands.h"
#include "apps/plan_command.h"
#include "apps/run_files.h"
#include "apps/run_pictures.h"
#include "apps/solve_command.h"
#include "apps/sweep_command.h"
#include "apps/view_command.h"
#include "capture/frame_file.h"
#include "capture/frame_set_detector.h"
#include "capture/sim_source.h"
#include "core/error.h"
#include "figure_io/bvh_writer.h"
#include "figure_io/gltf_writer.h"
#include "figure_io/joints_csv.h"
#include "io/blob_file.h"
#include "io/c3d.h"
#include "io/calibration_file.h"
#include "io/detections_file.h"
#include "io/markers_csv.h"
#include "io/trc.h"
#include "live/live_pipeline.h"
#include "recon/calibration.h"
#include "recon/calibration_report.h"
#include "scenarios/calibration_session.h"
#include "scenarios/pipeline.h"
#include "scenarios/run_metrics.h"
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
  l.model = scenarios::BuildModel(l.scenario);
  l.rig = scenarios::MakeTrueRig(l.scenario);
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
      joints += std::string(joints.empty() ? "" : ", ") + mj_id2name(m, mjOBJ_JOINT, j) + " (" +
                kType[m->jnt_type[j]] + ")";
    }
    std::printf("  %-12s %s\n", mj_id2name(m, mjOBJ_BODY, b), joints.c_str());
  }
  std::printf("\nmarkers (name: body, offset m)\n");
  for (const MarkerSpec& s : l.model->markers().markers) {
    std::printf("  %-5s %-11s %+.3f %+.3f %+.3f\n", s.name.c_str(), s.body.c_str(), s.offset.x(),
                s.offset.y(), s.offset.z());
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
  scenarios::OverrideGlBackend(gl, &s);
  std::filesystem::create_directories(out);
  io::WriteCalibration(l.rig, out + "/calibration_true.yaml");
  capture::SimSource source(*l.model, scenarios::MakeMotion(s, *l.model), l.rig, s.source);
  std::vector<std::pair<int, int>> sizes;
  for (const auto& c : l.rig.cameras) sizes.emplace_back(c.intrinsics.width, c.intrinsics.height);
  std::unique_ptr<capture::FrameFileWriter> frames;
  if (write_frames) frames = std::make_unique<capture::FrameFileWriter>(out + "/frames.bin", sizes);
  std::ofstream qpos(out + "/truth_qpos.csv"), views(out + "/truth_views.csv");
  io::MarkersCsvWriter markers(
      out + "/truth_markers.csv",
      apps::TwinMarkerLabels(*l.model, scenarios::SubjectNames(l.scenario)), false);
  const mjModel* m = l.model->model();
  for (std::ofstream* f : {&qpos, &views}) f->precision(10);
  apps::WriteQposHeader(m->nq, &qpos);
  views << "frame,camera,marker,in_view,visible,visible_fraction,merged,u_px,v_px\n";

  const int64_t total =
      max_frames > 0 ? std::min(max_frames, source.num_frames()) : source.num_frames();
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
    apps::WriteQposRow(t, &qpos);
    markers.Append(t.frame_id, apps::TruthFrame(t));
    for (size_t c = 0; c < t.views.size(); ++c) {
      for (int k = 0; k < l.model->markers().size(); ++k) {
        const sim::MarkerView& v = t.views[c][k];
        views << t.frame_id << "," << l.rig.cameras[c].name << ","
              << l.model->markers().markers[k].name << "," << v.in_view << "," << v.visible << ","
              << v.visible_fraction << "," << v.merged << "," << v.pixel.x() << "," << v.pixel.y()
              << "\n";
      }
    }
    ++done;
    if (tty && (done % 26 == 0 || done == total)) {
      const double el =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double eta = el / done * (total - done);
      std::fprintf(stderr, "\r[%-30s] %lld/%lld frames, ETA %.0f s ",
                   std::string(static_cast<size_t>(30.0 * done / total), '#').c_str(),
                   static_cast<long long>(done), static_cast<long long>(total), eta);
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  markers.Close();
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

// --calibration: wand, truth or a calibration file, over the scenario's own choice.
void ApplyCalibrationOption(const std::string& calibration, scenarios::Scenario* s) {
  using Source = scenarios::CalibrationSettings::Source;
  if (calibration.empty()) return;
  if (calibration == "wand") {
    s->calibration.source = Source::kWand;
  } else if (calibration == "truth") {
    s->calibration.source = Source::kTruth;
  } else {
    if (!std::filesystem::exists(calibration)) {
      throw InputError("--calibration: expected wand, truth or a calibration file, got '" +
                       calibration + "' (no such file)");
    }
    s->calibration.source = Source::kFile;
    s->calibration.file = calibration;
  }
}

// The main job: film, detect, reconstruct, label, score; metrics.json per DESIGN.md, plus
// the tracker's markers (markers.csv, markers.c3d, markers.trc) and truth_qpos.csv.
nlohmann::json Run(Loaded& l, const std::string& out, const std::string& gl, int64_t max_frames,
                   const std::string& calibration, const std::string& cameras,
                   const std::string& observation) {
  scenarios::Scenario& s = l.scenario;
  scenarios::OverrideGlBackend(gl, &s);
  scenarios::OverrideObservationPath(observation, &s);
  ApplyCalibrationOption(calibration, &s);
  std::filesystem::create_directories(out);
  io::WriteCalibration(l.rig, out + "/calibration_true.yaml");
  std::vector<std::optional<Eigen::Vector2d>> marks;
  for (const scenarios::ScenarioSubject& subject : s.subjects) marks.push_back(subject.mark);
  apps::RunFiles files(out, *l.model, scenarios::SubjectNames(s), marks, l.rig);
  // The camera frame drawn: the middle of the capture (or of the frames asked for).
  const int64_t whole =
      static_cast<int64_t>(l.rig.fps * scenarios::MakeMotion(s, *l.model)->duration_s());
  const int64_t planned = max_frames > 0 ? std::min(max_frames, whole) : whole;
  apps::RunPictures pictures(*l.model, l.rig, l.rig.fps, planned / 2);
  scenarios::PipelineOptions po;
  po.max_frames = max_frames;
  po.stop = &g_stop;
  // Real cameras filming the scenario (the twin's fake cameras): images from them, truth from the
  // twin.
  std::unique_ptr<capture::AravisSource> live;
  if (!cameras.empty()) {
    live = apps::OpenCameras(cameras, l.rig, max_frames, &g_stop);
    po.frames = live.get();
  }
  const bool tty = isatty(STDERR_FILENO);
  const auto t0 = std::chrono::steady_clock::now();
  po.calibration_progress = [&](int64_t done, int64_t total) {
    if (tty && (done % 26 == 0 || done == total)) {
      std::fprintf(stderr, "\rcalibrating from the wand session: %lld/%lld frames%s",
                   static_cast<long long>(done), static_cast<long long>(total),
                   done == total ? "\n" : " ");
    }
  };
  po.progress = [&](int64_t done, int64_t total) {
    if (!tty || (done % 26 != 0 && done != total)) return;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "\r[%-30s] %lld/%lld frames, ETA %.0f s ",
                 std::string(static_cast<size_t>(30.0 * done / total), '#').c_str(),
                 static_cast<long long>(done), static_cast<long long>(total),
                 el / done * (total - done));
  };
  po.on_frame = [&](const sim::GroundTruthFrame& t, const recon::TrackedFrame& tracked) {
    pictures.AddFrame(t, tracked);
    files.AddFrame(t, tracked);
  };
  po.on_blobs = [&](const recon::ObservationFrame& obs, double timestamp_s) {
    files.AddBlobs(obs, timestamp_s);
  };
  po.on_bodies = [&](const sim::GroundTruthFrame& t, const std::vector<recon::BodyPose>& poses) {
    files.AddBodies(t, poses);
  };
  po.on_images = [&](const capture::FrameSet& frames, const recon::ObservationFrame& obs) {
    pictures.AddImages(frames, obs);
  };
  po.on_pose = [&](int subject, int64_t frame_id, const ik::IkResult& result) {
    if (subject == 0) pictures.AddPose(frame_id, result, files.figure());
    files.AddPose(subject, frame_id, result);
  };
  const scenarios::PipelineResult r = scenarios::RunPipeline(s, po);
  if (tty) std::fprintf(stderr, "\n");
  if (live) live->Stop();
  std::vector<std::optional<ik::SubjectCalibration>> measured;
  for (const scenarios::SubjectOutcome& o : r.subjects) measured.push_back(o.subject);
  files.Finish(measured);
  pictures.Write(out);
  // The calibration the tracker used, whatever its source (wand, truth or a file): what the
  // markers were reconstructed with, and what `mocap view` draws the cameras from.
  if (!r.tracker_rig.cameras.empty())
    io::WriteCalibration(r.tracker_rig, out + "/calibration.yaml");
  if (!r.subject_error.empty())
    std::fprintf(stderr, "mocap: no joint angles: %s\n", r.subject_error.c_str());
  nlohmann::json metrics = scenarios::RunMetrics(s, r);
  if (live) {
    metrics["capture"] = capture::CaptureMetrics(live->stats());
    metrics["capture"]["skipped_frames"] = r.skipped_frames;
  }
  return metrics;
}

struct CalibrateArgs {
  std::string input, out, initial, truth, tools = "models/calibration_tools.yaml", gl;
  bool use_initial_poses = false;
  int64_t max_frames = 0;
  int min_wand_frames = recon::CalibrationOptions{}.min_wand_frames;
};

// What a calibration is made from: a calibration scenario filmed and detected, a frame
// recording detected, or a detections CSV; the nominal rig (`input->initial`), the truth when
// known, each camera's detection thresholds.
struct CalibrationSource {
  std::vector<recon::ObservationFrame> frames;
  std::optional<recon::Rig> truth;
  double detector_rms_px = -1;  // the scenario's detector against its truth (-1: unknown)
  nlohmann::json detection;     // each camera's chosen thresholds
  std::string tools_path;
};

CalibrationSource GatherCalibrationFrames(const CalibrateArgs& a,
                                          recon::CalibrationInput* input_out) {
  recon::CalibrationInput& input = *input_out;
  CalibrationSource src;
  std::vector<recon::ObservationFrame>& frames = src.frames;
  std::optional<recon::Rig>& truth = src.truth;
  double& detector_rms_px = src.detector_rms_px;
  nlohmann::json& detection = src.detection;
  if (!a.initial.empty()) input.initial = io::ReadCalibration(a.initial);
  if (!a.truth.empty()) truth = io::ReadCalibration(a.truth);
  std::string& tools_path = src.tools_path;
  tools_path = a.tools;
  if (a.input.ends_with(".yaml") || a.input.ends_with(".yml")) {
    Loaded l = Load(a.input);
    if (l.scenario.subject != sim::Subject::kCalibrationTools) {
      throw InputError(
          a.input +
          ": this scenario films the humanoid; calibration needs subject.kind: calibration_tools");
    }
    tools_path = l.scenario.marker_set;
    if (a.initial.empty()) input.initial = scenarios::MakeNominalRig(l.scenario);
    if (!truth) truth = l.rig;
    std::filesystem::create_directories(a.out);
    io::WriteCalibration(l.rig, a.out + "/calibration_true.yaml");
    scenarios::OverrideGlBackend(a.gl, &l.scenario);
    const bool tty = isatty(STDERR_FILENO);
    scenarios::FilmedSession filmed = scenarios::FilmAndDetect(
        l.scenario, *l.model, l.rig, a.max_frames, &g_stop, [&](int64_t done, int64_t total) {
          if (tty && (done % 26 == 0 || done == total)) {
            std::fprintf(stderr, "\rfilming the calibration session: %lld/%lld frames ",
                         static_cast<long long>(done), static_cast<long long>(total));
          }
        });
    if (tty) std::fprintf(stderr, "\n");
    frames = std::move(filmed.frames);
    detector_rms_px = filmed.detector_rms_px;
    detection = capture::DetectionJson(filmed.detection, l.rig);
  } else {
    if (a.initial.empty()) {
      throw InputError(
          "--initial FILE is needed to calibrate a recording: a calibration file naming the "
          "cameras "
          "with their model, image size and nominal intrinsics");
    }
    if (a.input.ends_with(".csv")) {
      frames = io::ReadDetections(a.input, input.initial);
    } else {
      capture::FileSource source(a.input);
      if (source.num_cameras() != static_cast<int>(input.initial.cameras.size())) {
        throw InputError(a.input + ": " + std::to_string(source.num_cameras()) + " cameras, but " +
                         a.initial + " has " + std::to_string(input.initial.cameras.size()));
      }
      capture::FrameSetDetector detector(source.num_cameras());
      while (!g_stop) {
        std::optional<capture::FrameSet> set = source.Next();
        if (!set) break;
        frames.push_back(detector.Detect(*set));
      }
      detection = capture::DetectionJson(detector.cameras(), input.initial);
      if (!source.error().empty())
        std::fprintf(stderr, "mocap: %s (calibrating from the frames before it)\n",
                     source.error().c_str());
    }
    std::filesystem::create_directories(a.out);
  }
  return src;
}

// The terminal table: the wand, the L-frame, a row per camera.
void PrintCalibrationTable(const CalibrateArgs& a, const recon::CalibrationInput& input,
                           const CalibrationSource& src, const recon::CalibrationResult& r,
                           const std::vector<recon::CameraError>& errors) {
  const double detector_rms_px = src.detector_rms_px;
  const bool fitted = r.world_frame == "lframe";
  const std::optional<recon::Rig>& truth = src.truth;
  std::printf("calibration of %s (%s; world: %s)\n", a.input.c_str(), r.initialization.c_str(),
              r.world_frame.c_str());
  std::printf("  wand frames %d found, %d used; reprojection RMS %.4f px", r.wand_frames_found,
              r.wand_frames_used, r.reprojection_rms_px);
  if (detector_rms_px >= 0) std::printf(" (detector alone %.4f px)", detector_rms_px);
  std::printf("\n  wand length %.3f mm +- %.3f mm (nominal %.1f mm, %d frames); ",
              r.wand_length_mean_mm, r.wand_length_std_mm, 1000 * input.tools.wand_length_m(),
              r.wand_length_frames);
  if (fitted) {
    std::printf("L-frame residual %.3f mm\n", r.lframe_residual_mm);
  } else {
    std::printf("no L-frame fitted (seen by fewer than two cameras)\n");
  }
  std::printf("\n  %-6s %6s %9s %9s", "camera", "frames", "rms_px", "world_mm");
  if (truth) std::printf(" %9s %9s %9s %9s", "centre_mm", "rot_deg", "focal_%", "k_%");
  std::printf("\n");
  for (const recon::CameraCalibrationReport& c : r.cameras) {
    if (!c.calibrated) {
      std::printf("  %-6s %6d  not calibrated: %s\n", c.name.c_str(), c.wand_frames,
                  c.problem.c_str());
      continue;
    }
    std::printf("  %-6s %6d %9.4f %9.4f", c.name.c_str(), c.wand_frames, c.reprojection_rms_px,
                c.world_residual_mm);
    for (const recon::CameraError& e : errors) {
      if (e.name == c.name) {
        std::printf(" %9.3f %9.4f %9.4f %9.3f", e.center_error_mm, e.rotation_error_deg,
                    e.focal_error_pct, e.distortion_error_pct);
      }
    }
    std::printf("\n");
  }
  if (!r.lframe_relabeled.empty()) {
    std::printf("\n  L-frame seen with its long arm's ends the other way round (mended) by:");
    for (const std::string& name : r.lframe_relabeled) std::printf(" %s", name.c_str());
    std::printf("\n");
  }
  if (!r.lframe_left_out.empty()) {
    std::printf("\n  L-frame fit without (they disagree with it):");
    for (const std::string& name : r.lframe_left_out) std::printf(" %s", name.c_str());
    std::printf("\n");
  }
  std::printf("\n  output %s\n", a.out.c_str());
  std::fflush(stdout);  // the table before the verdict on stderr
}

int Calibrate(const CalibrateArgs& a) {
  recon::CalibrationInput input;
  CalibrationSource src = GatherCalibrationFrames(a, &input);
  if (g_stop) {
    std::fprintf(stderr, "mocap: interrupted before calibration; nothing written\n");
    return 1;
  }
  io::WriteDetections(src.frames, input.initial, a.out + "/detections.csv");
  input.tools =
      recon::CalibrationTools::FromMarkerSet(MarkerSet::Load(src.tools_path), src.tools_path);
  input.use_initial_poses = a.use_initial_poses;
  input.frames = std::move(src.frames);
  recon::CalibrationOptions options;
  options.min_wand_frames = a.min_wand_frames;
  const recon::CalibrationResult r = recon::CalibrateRig(input, options);
  const std::vector<recon::CameraError> errors =
      src.truth ? recon::CompareWithTruth(r.rig, *src.truth) : std::vector<recon::CameraError>{};
  const nlohmann::json j = recon::CalibrationReportJson(
      {a.input, src.detector_rms_px, src.detection, src.truth.has_value()}, input, r, errors);
  if (!r.rig.cameras.empty()) io::WriteCalibration(r.rig, a.out + "/calibration.yaml");
  {
    std::ofstream f(a.out + "/calibration_report.json");
    f << j.dump(2) << "\n";
    if (!f) throw RuntimeFailure(a.out + "/calibration_report.json: cannot write");
  }
  PrintCalibrationTable(a, input, src, r, errors);
  if (!r.world_problem.empty()) {
    std::fprintf(stderr,
                 "mocap: the calibration's world cannot be trusted: %s (calibration.yaml is "
                 "written in it)\n",
                 r.world_problem.c_str());
    return 3;
  }
  // Without the L-frame (and without the initial poses' world) the world is a camera's frame.
  if (r.world_frame != "lframe" && !a.use_initial_poses) {
    std::fprintf(stderr,
                 "mocap: no L-frame was fitted (seen by fewer than two cameras): calibration.yaml "
                 "is in %s's frame, "
                 "not the floor's\n",
                 r.world_frame.c_str());
    return 3;
  }
  const int failed = static_cast<int>(
      std::count_if(r.cameras.begin(), r.cameras.end(),
                    [](const recon::CameraCalibrationReport& c) { return !c.calibrated; }));
  if (failed > 0) {
    std::fprintf(stderr,
                 "mocap: %d camera(s) could not be calibrated (see above); calibration.yaml holds "
                 "the other %zu\n",
                 failed, r.rig.cameras.size());
    return 3;
  }
  return 0;
}

}  // namespace
}  // namespace mocap

namespace mocap {
namespace {

// The summary table of `mocap run` (or `simulate`) and its exit status: 1 interrupted, 3 a
// threshold failed or a block could not be computed.
int PrintTwinJob(const nlohmann::json& metrics, const std::string& out, bool is_run,
                 const Loaded& loaded) {
  std::printf("%-28s %s\n", "scenario", metrics["scenario"].get<std::string>().c_str());
  std::printf("%-28s %lld x %zu cameras\n", "frames",
              static_cast<long long>(metrics["frames"].get<int64_t>()),
              metrics["cameras"].get<size_t>());
  if (is_run) {
    for (const char* block : {"centroid", "marker3d", "labeling", "gaps", "joints"}) {
      for (const auto& [key, value] : metrics[block].items()) {
        if (value.is_object()) continue;  // per-joint tables: in metrics.json
        std::printf("%-28s %s\n", (std::string(block) + "." + key).c_str(), value.dump().c_str());
      }
    }
    const nlohmann::json& t = metrics["timing"];
    auto ms = [](const nlohmann::json& v) {
      return v.is_null() ? std::string("null") : std::to_string(v.get<double>()) + " ms";
    };
    std::printf("%-28s %s per frame set\n", "timing.detect_ms_median",
                ms(t["detect_ms_median"]).c_str());
    std::printf("%-28s %s per frame set\n", "timing.recon_ms_median",
                ms(t["recon_ms_median"]).c_str());
    std::printf("%-28s %s per frame (the figure)\n", "timing.ik_ms_median",
                ms(t["ik_ms_median"]).c_str());
    std::printf("%-28s %s per frame set (p99 %s)\n", "timing.pipeline_ms_median",
                ms(t["pipeline_ms_median"]).c_str(), ms(t["pipeline_ms_p99"]).c_str());
  }
  std::printf("%-28s %.1f camera frames/s (%s)\n", "timing.render_fps",
              metrics["timing"]["render_fps"].get<double>(),
              metrics["render"]["gl"].get<std::string>().c_str());
  std::printf("%-28s %s\n", "output", out.c_str());
  if (g_stop) {
    std::fprintf(stderr, "mocap: interrupted; wrote what was done\n");
    return 1;
  }
  if (is_run) {
    const std::vector<std::string> uncomputed = scenarios::UncomputedBlocks(metrics);
    for (const std::string& u : uncomputed)
      std::fprintf(stderr, "mocap: not computed: %s\n", u.c_str());
    const std::vector<std::string> failed = scenarios::FailedThresholds(loaded.scenario, metrics);
    for (const std::string& f : failed)
      std::fprintf(stderr, "mocap: threshold failed: %s\n", f.c_str());
    if (!failed.empty() || !uncomputed.empty()) return 3;
  }
  return 0;
}

// `mocap sweep`: random studios, sensors and subjects.
CLI::App* AddSweepCommand(CLI::App* app, apps::SweepArgs* args) {
  CLI::App* sweep_cmd = app->add_subcommand(
      "sweep", "random studios, sensors and subjects, each run end to end; writes sweep.json");
  sweep_cmd->add_option("--cases", args->cases, "cases to draw")->capture_default_str();
  sweep_cmd->add_option("--seed", args->seed, "seed of the draws")->capture_default_str();
  sweep_cmd
      ->add_option("--rendered", args->rendered,
                   "render (and detect) the first K cases; the rest are observed analytically")
      ->capture_default_str();
  sweep_cmd->add_option("--threads", args->threads, "analytic cases run side by side")
      ->capture_default_str();
  sweep_cmd
      ->add_option("--base", args->base,
                   "scenario whose models, marker set and defaults every case takes")
      ->capture_default_str();
  sweep_cmd->add_option("--case", args->only,
                        "run only this case (as drawn in the sweep) and write its metrics.json");
  sweep_cmd->add_option("--out", args->out, "output folder")->required();
  return sweep_cmd;
}

// `mocap plan`: where to put a studio's cameras.
CLI::App* AddPlanCommand(CLI::App* app, apps::PlanArgs* args) {
  CLI::App* plan = app->add_subcommand(
      "plan",
      "place N cameras in a room for coverage and predicted 3D accuracy, beside "
      "the ring; writes rig.yaml, plan.json, scenarios and maps");
  plan->add_option("room", args->room, "room file (plan/README.md)")->required();
  plan->add_option("--cameras", args->cameras, "cameras to place")->capture_default_str();
  plan->add_option("--out", args->out, "output folder")->required();
  plan->add_option("--lenses", args->lenses,
                   "lens file: the camera bodies and lenses on offer (else the room's)");
  plan->add_option("--seed", args->seed, "seed of the search")->capture_default_str();
  plan->add_option("--starts", args->starts, "starts of the search")->capture_default_str();
  plan->add_option("--models", args->models, "models folder the written scenarios film with")
      ->capture_default_str();
  return plan;
}

// `mocap fake-cameras`: the twin as GigE Vision cameras.
CLI::App* AddFakeCamerasCommand(CLI::App* app, apps::FakeCamerasArgs* args) {
  CLI::App* fake_cmd = app->add_subcommand(
      "fake-cameras", "serve a scenario's frames through fake GigE Vision cameras");
  fake_cmd->add_option("scenario", args->scenario, "scenario file")->required();
  fake_cmd->add_option("--rig-out", args->rig_out, "write the rig file of the fake cameras here")
      ->required();
  fake_cmd
      ->add_option("--first-address", args->first_address,
                   "camera k listens at this IPv4 address + k")
      ->capture_default_str();
  fake_cmd
      ->add_option("--serve-fps", args->serve_fps,
                   "frames per second each camera streams (the rig file's acquisition_fps)")
      ->capture_default_str();
  fake_cmd->add_option("--frames", args->max_frames, "serve this many frame sets, then stop");
  fake_cmd->add_option(
      "--recording", args->recording,
      "serve a frame recording (mocap simulate's frames.bin) instead of rendering");
  fake_cmd
      ->add_option("--queue-frames", args->queue_frames,
                   "frames each camera holds ready: how far ahead of the slowest it may run")
      ->capture_default_str();
  fake_cmd->add_flag("--loop", args->loop, "play the recording again and again (frame ids go on)");
  fake_cmd->add_option(
      "--outage", args->outages,
      "CAMERA:START_S:DURATION_S: camera vanishes from the network (capture time)");
  fake_cmd->add_option("--gl", args->gl, "GL backend: auto, egl, osmesa (overrides the scenario)");
  return fake_cmd;
}

// `mocap live`: the real-time pipeline.
CLI::App* AddLiveCommand(CLI::App* app, apps::LiveArgs* args) {
  CLI::App* live_cmd = app->add_subcommand(
      "live", "the real-time pipeline: cameras (or a replay) to the OSC stream");
  live_cmd->add_option("--rig", args->rig, "rig file of the cameras (capture/live_rig.h)");
  live_cmd->add_option("--replay", args->replay,
                       "a recording instead: frames.bin (images) or a blob file (--record-blobs)");
  live_cmd->add_option("--calib", args->calib, "the rig's calibration file")->required();
  live_cmd
      ->add_option("--out", args->out,
                   "folder for markers.csv, joints.csv, markers.c3d, blobs.bin, live_metrics.json")
      ->required();
  live_cmd->add_option("--subject", args->subject, "subject file (skip measuring the start pose)");
  live_cmd->add_option("--bodies", args->bodies,
                       "rigid body file (`mocap body define`): bodies tracked and streamed");
  live_cmd->add_option(
      "--subjects", args->subjects,
      "subjects file: several subjects, each labeled at its start mark (`mocap run` writes one)");
  live_cmd->add_option(
      "--vmc-subject", args->vmc_subject,
      "with --subjects: the subject VMC and /mocap/v1/joints carry (default: the first)");
  live_cmd->add_option("--osc", args->osc, "stream destination HOST:PORT, or off")
      ->capture_default_str();
  live_cmd
      ->add_option("--control-port", args->control_port, "OSC command port on 127.0.0.1 (0: none)")
      ->capture_default_str();
  live_cmd->add_option("--marker-set", args->marker_set, "marker set")->capture_default_str();
  live_cmd->add_option("--models", args->models_dir, "models folder (the start pose)")
      ->capture_default_str();
  live_cmd->add_option("--frames", args->max_frames, "stop after this many frame sets");
  live_cmd->add_flag("--record-blobs", args->record_blobs,
                     "record the raw blobs (blobs.bin) for a later --replay");
  live_cmd->add_flag("--realtime", args->realtime, "replay at the recording's own frame rate");
  live_cmd->add_flag(
      "--mpi", args->mpi,
      "distributed: mpirun -np 7 (a server, a rank per camera; -np 8 adds a controller)");
  // --web alone: port 8080; --web PORT: that one (0: any free one, printed).
  live_cmd
      ->add_option_function<std::string>(
          "--web",
          [args](const std::string& port) {
            try {
              size_t used = 0;
              args->web_port = port.empty() ? 8080 : std::stoi(port, &used);
              if (!port.empty() && used != port.size()) throw std::invalid_argument(port);
            } catch (const std::exception&) {
              throw CLI::ValidationError("--web", "'" + port + "' is not a port number");
            }
          },
          "serve the viewer's page, fed live over a WebSocket, on this port [8080]")
      ->expected(0, 1);
  live_cmd
      ->add_option("--web-wait", args->web_wait_s,
                   "a replay waits up to this many seconds for the viewer's page")
      ->check(CLI::NonNegativeNumber);
  live_cmd
      ->add_option("--web-host", args->web_host,
                   "address the viewer listens on (another than loopback: a warning)")
      ->capture_default_str();
  return live_cmd;
}

// `mocap view`: the browser viewer of a folder.
CLI::App* AddViewCommand(CLI::App* app, apps::ViewArgs* args) {
  CLI::App* view_cmd = app->add_subcommand(
      "view", "a 3D viewer in the browser for a run's output, a live recording or a solve");
  view_cmd
      ->add_option("dir", args->dir, "the folder `mocap run`, `mocap live` or `mocap solve` wrote")
      ->required();
  view_cmd->add_option("--port", args->port, "HTTP port (0: any free one, printed)")
      ->capture_default_str();
  view_cmd
      ->add_option("--host", args->host,
                   "address to listen on (another than loopback only when asked: a warning)")
      ->capture_default_str();
  view_cmd->add_option("--seconds", args->seconds,
                       "stop after this many seconds (0: until interrupted)");
  return view_cmd;
}

// `mocap export`: markers or the figure in other formats.
CLI::App* AddExportCommand(CLI::App* app, apps::ExportArgs* args) {
  CLI::App* export_cmd = app->add_subcommand(
      "export", "a run's markers or figure as C3D, TRC, CSV, BVH or glTF binary");
  export_cmd
      ->add_option("input", args->input,
                   "a folder `mocap run` wrote, or a .c3d, .trc or markers .csv")
      ->required();
  export_cmd->add_option("--format", args->format, "c3d, trc, csv (markers); bvh, glb (the figure)")
      ->required();
  export_cmd->add_option("--out", args->out, "output file")->required();
  export_cmd->add_option("--rate", args->rate_hz, "frame rate of a bare markers.csv (Hz)");
  export_cmd
      ->add_option("--marker-set", args->marker_set, "the marker set of the run's subject file")
      ->default_val("models/markers.yaml");
  export_cmd->add_flag(
      "--strict", args->strict,
      "refuse a C3D that bends the format's guide instead of reading it with warnings");
  return export_cmd;
}

// `mocap solve`: another system's markers through our back end.
CLI::App* AddSolveCommand(CLI::App* app, apps::SolveArgs* args) {
  CLI::App* solve_cmd = app->add_subcommand(
      "solve", "another system's labeled markers through gap filling, the subject and the figure");
  solve_cmd->add_option("input", args->input, "a .c3d, .trc or markers .csv of labeled markers")
      ->required();
  solve_cmd->add_option("--out", args->out, "output folder")->required();
  solve_cmd
      ->add_option("--marker-set", args->marker_set,
                   "the marker set: the file's labels on the figure's segments")
      ->capture_default_str();
  solve_cmd->add_option("--static", args->static_file,
                        "a static trial to measure the subject from (else the input's "
                        "first still stretch)");
  solve_cmd
      ->add_option("--subject", args->subject_file,
                   "a subject measured before (subject.yaml): no measurement")
      ->excludes(solve_cmd->get_option("--static"));
  solve_cmd->add_option("--rate", args->rate_hz, "frame rate of a markers .csv (Hz)");
  solve_cmd->add_option("--still", args->still_s, "length of the still stretch measured (s)")
      ->capture_default_str();
  solve_cmd->add_flag("--refine", args->refine, "refine the closed-form figure by least squares");
  solve_cmd->add_flag("--strict", args->strict,
                      "refuse a C3D that bends the format's guide instead of reading it");
  return solve_cmd;
}

// `mocap body define`: a rigid body's definition from a capture of it.
CLI::App* AddBodyCommand(CLI::App* app, apps::BodyArgs* args) {
  CLI::App* body = app->add_subcommand("body", "rigid bodies: define one from a capture of it");
  body->require_subcommand(1);
  CLI::App* define =
      body->add_subcommand("define", "a rigid body's marker layout from a capture of the object");
  define
      ->add_option("input", args->input,
                   "a .c3d, .trc or markers .csv with the body's markers labeled")
      ->required();
  define->add_option("--name", args->name, "the body's name")->required();
  define->add_option("--out", args->out, "the rigid body file to write")->required();
  define
      ->add_option("--markers", args->markers,
                   "the body's markers in the file, in order (M1, M2, ...); all by default")
      ->delimiter(',');
  define
      ->add_option("--pivot-m", args->pivot_m,
                   "where the pivot was in the first frame showing every marker "
                   "(X,Y,Z, m); the markers' centroid by default")
      ->delimiter(',');
  define->add_option("--diameter-mm", args->diameter_mm, "the markers' diameter")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  define
      ->add_option("--max-spread-mm", args->max_spread_mm,
                   "refuse markers that move more than this (RMS) about their layout")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  define->add_option("--rate", args->rate_hz, "frame rate of a markers .csv (Hz)");
  return body;
}

// `mocap calibrate`: the rig from a wand wave and an L-frame.
CLI::App* AddCalibrateCommand(CLI::App* app, CalibrateArgs* args) {
  CLI::App* calibrate =
      app->add_subcommand("calibrate", "calibrate the rig from a wand wave and an L-frame");
  calibrate
      ->add_option("input", args->input,
                   "a calibration scenario (.yaml), a frame recording, or detections (.csv)")
      ->required();
  calibrate->add_option("--out", args->out, "output folder")->required();
  calibrate->add_option("--initial", args->initial,
                        "calibration file with the cameras' models, sizes and first intrinsics "
                        "(a scenario's nominal lens when omitted)");
  calibrate->add_flag("--use-initial-poses", args->use_initial_poses,
                      "start from --initial's poses instead of the wand pairs");
  calibrate->add_option("--truth", args->truth,
                        "true calibration to compare with (a scenario's own when omitted)");
  calibrate->add_option("--tools", args->tools, "calibration tools (marker set) of a recording")
      ->capture_default_str();
  calibrate->add_option("--gl", args->gl, "GL backend for a scenario: auto, egl, osmesa");
  calibrate->add_option("--frames", args->max_frames,
                        "film at most this many frame sets of a scenario");
  calibrate
      ->add_option("--min-wand-frames", args->min_wand_frames, "wand frames needed to calibrate")
      ->capture_default_str();
  return calibrate;
}

}  // namespace
}  // namespace mocap

int main(int argc, char** argv) {
  using namespace mocap;
  CLI::App app{"mocap: real-time optical motion capture and its digital twin"};
  app.require_subcommand(1);
  std::string scenario, out, gl;
  int64_t max_frames = 0;
  auto* info =
      app.add_subcommand("info", "print the model's links, DOF, markers and the rig's cameras");
  info->add_option("--scenario", scenario, "scenario file")->default_val("scenarios/default.yaml");
  auto* simulate =
      app.add_subcommand("simulate", "simulate and render; write frames, truth and calibration");
  simulate->add_option("scenario", scenario, "scenario file")->required();
  simulate->add_option("--out", out, "output folder")->required();
  simulate->add_option("--gl", gl, "GL backend: auto, egl, osmesa (overrides the scenario)");
  simulate->add_option("--frames", max_frames, "stop after this many frame sets");
  auto* run = app.add_subcommand("run", "the main job on a scenario; writes metrics.json");
  run->add_option("scenario", scenario, "scenario file")->required();
  run->add_option("--out", out, "output folder")->required();
  run->add_option("--gl", gl, "GL backend: auto, egl, osmesa (overrides the scenario)");
  run->add_option("--frames", max_frames, "stop after this many frame sets");
  std::string calibration;
  run->add_option(
      "--calibration", calibration,
      "the tracker's calibration: wand (the scenario's own wand session, the default), truth, or a "
      "calibration file (overrides the scenario's calibration.source)");
  std::string observation;
  run->add_option("--observation", observation,
                  "rendered (film every camera, detect the blobs) or analytic (compute the blobs); "
                  "overrides the "
                  "scenario's observation.path");
  std::string cameras;
  run->add_option(
      "--cameras", cameras,
      "film with the cameras of this rig file (e.g. the twin's fake cameras, `mocap fake-cameras`) "
      "instead of rendering; the twin gives the truth");
  apps::SweepArgs sweep;
  CLI::App* sweep_cmd = AddSweepCommand(&app, &sweep);
  apps::PlanArgs plan_args;
  CLI::App* plan_cmd = AddPlanCommand(&app, &plan_args);
  apps::FakeCamerasArgs fake;
  CLI::App* fake_cmd = AddFakeCamerasCommand(&app, &fake);
  apps::LiveArgs live_args;
  CLI::App* live_cmd = AddLiveCommand(&app, &live_args);
  apps::ViewArgs view_args;
  CLI::App* view_cmd = AddViewCommand(&app, &view_args);
  apps::ExportArgs exp;
  CLI::App* export_cmd = AddExportCommand(&app, &exp);
  apps::SolveArgs solve_args;
  CLI::App* solve_cmd = AddSolveCommand(&app, &solve_args);
  apps::BodyArgs body_args;
  CLI::App* body_cmd = AddBodyCommand(&app, &body_args);
  CalibrateArgs cal;
  CLI::App* calibrate = AddCalibrateCommand(&app, &cal);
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
    if (export_cmd->parsed()) return apps::Export(exp);
    if (solve_cmd->parsed()) return apps::Solve(solve_args);
    if (body_cmd->parsed()) return apps::DefineBody(body_args);
    if (sweep_cmd->parsed()) return apps::Sweep(sweep, &g_stop);
    if (plan_cmd->parsed()) return apps::Plan(plan_args);
    if (fake_cmd->parsed()) return apps::FakeCameras(fake, &g_stop);
    if (live_cmd->parsed()) return apps::Live(live_args, &g_stop);
    if (view_cmd->parsed()) return apps::View(view_args, &g_stop);
    if (calibrate->parsed()) {
      if (cal.use_initial_poses && cal.initial.empty())
        throw InputError("--use-initial-poses needs --initial FILE");
      return Calibrate(cal);
    }
    const bool is_run = run->parsed();
    Loaded loaded = Load(scenario);
    nlohmann::json metrics =
        is_run ? Run(loaded, out, gl, max_frames, calibration, cameras, observation)
               : Simulate(loaded, out, gl, max_frames, true);
    WriteMetrics(metrics, out);
    return PrintTwinJob(metrics, out, is_run, loaded);
  } catch (const InputError& e) {
    std::fprintf(stderr, "mocap: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mocap: error: %s\n", e.what());
    return 1;
  }
}
