#include "scenarios/sweep.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <random>
#include <thread>

#include "core/error.h"
#include "scenarios/pipeline.h"
#include "scenarios/run_metrics.h"
#include "sim/studio.h"

namespace mocap::scenarios {
namespace {

constexpr int kMaxRedraws = 1000;
constexpr double kCentreTargetMm = 2.0, kRotationTargetDeg = 0.05;
constexpr double kAccuracyTarget = 0.999, kJointsTargetDeg = 1.5;

using Rng = std::mt19937_64;

double Uniform(Rng* rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(*rng);
}
int UniformInt(Rng* rng, int lo, int hi) {
  return std::uniform_int_distribution<int>(lo, hi)(*rng);
}

// Points of the capture volume (a cylinder 3 m across, 2 m high): its axis, rings at 0.5, 1.0
// and 1.5 m, from the floor to the top.
std::vector<Eigen::Vector3d> VolumeSamples() {
  std::vector<Eigen::Vector3d> points;
  for (double z : {0.05, 0.7, 1.35, 2.0}) {
    points.emplace_back(0, 0, z);
    for (double r : {0.5, 1.0, sim::kVolumeRadiusM}) {
      for (int k = 0; k < 8; ++k) {
        const double a = 2 * M_PI * k / 8;
        points.emplace_back(r * std::cos(a), r * std::sin(a), z);
      }
    }
  }
  return points;
}

bool InImage(const recon::RigCamera& c, const Eigen::Vector3d& p) {
  if ((c.cam_from_world * p).z() < 0.3) return false;
  const auto px = c.Project(p);
  return px && px->x() >= 0 && px->y() >= 0 && px->x() <= c.intrinsics.width - 1 &&
         px->y() <= c.intrinsics.height - 1;
}

}  // namespace

bool SeenByThreeCameras(const recon::Rig& rig) {
  for (const Eigen::Vector3d& p : VolumeSamples()) {
    int seeing = 0;
    for (const recon::RigCamera& c : rig.cameras) seeing += InImage(c, p);
    if (seeing < 3) return false;
  }
  return true;
}

namespace {

// A lens for a camera at `position` aimed at `target`: a focal length whose shorter half-image
// takes in the whole volume (up to 60 deg off axis), a little more or less; its distortion.
void DrawLens(Rng* rng, sim::PlacedCamera* cam) {
  const bool wide = UniformInt(rng, 0, 1) == 1;
  cam->width = UniformInt(rng, 480, 1280) / 16 * 16;
  cam->height = (wide ? cam->width * 9 / 16 : cam->width * 3 / 4) / 2 * 2;
  const Eigen::Vector3d axis = (cam->look_at_m - cam->position_m).normalized();
  double widest = 0;
  for (const Eigen::Vector3d& p : VolumeSamples()) {
    const Eigen::Vector3d ray = (p - cam->position_m).normalized();
    widest = std::max(widest, std::acos(std::clamp(axis.dot(ray), -1.0, 1.0)));
  }
  const double half_angle = std::min(widest, 60 * M_PI / 180) * Uniform(rng, 0.95, 1.15);
  cam->focal_px =
      0.5 * std::min(cam->width, cam->height) / std::tan(std::min(half_angle, 75 * M_PI / 180));
  const double half_diagonal = 0.5 * std::hypot(cam->width, cam->height);
  if (UniformInt(rng, 0, 1) == 0) {
    cam->model = "pixel_radial";
    cam->distortion = {Uniform(rng, 0.0, 0.03) / (half_diagonal * half_diagonal)};
  } else {
    cam->model = "brown_conrady";
    cam->distortion = {Uniform(rng, -0.25, 0.05), Uniform(rng, -0.02, 0.1),
                       Uniform(rng, -1e-3, 1e-3), Uniform(rng, -1e-3, 1e-3),
                       Uniform(rng, -0.02, 0.02)};
  }
  // Drawn distortion too strong for the field of view folds the image back on itself, as no
  // real lens does (recon::LensProblem): halved until the lens, its radial terms 1.5 times as
  // strong (room for the rig's k1 spread), does not.
  constexpr double kSpreadRoom = 1.5;
  while (!recon::LensProblem(cam->NominalLens(kSpreadRoom)).empty()) {
    for (double& k : cam->distortion) k *= 0.5;
  }
}

sim::PlacedCamera Camera(Rng* rng, const Eigen::Vector3d& position) {
  sim::PlacedCamera c;
  c.position_m = position;
  // Drawn z first, then y and x, in statements of their own: the arguments of one call are
  // evaluated in an order the compiler picks (core/random_draws.h).
  const double aim_z = Uniform(rng, 0.6, 1.2), aim_y = Uniform(rng, -0.3, 0.3),
               aim_x = Uniform(rng, -0.3, 0.3);
  c.look_at_m = Eigen::Vector3d(aim_x, aim_y, aim_z);
  DrawLens(rng, &c);
  return c;
}

// The cameras of one studio layout.
std::vector<sim::PlacedCamera> DrawCameras(Rng* rng, const std::string& layout, int n) {
  std::vector<sim::PlacedCamera> cams;
  const double half_x = Uniform(rng, 2.8, 5.0), half_y = Uniform(rng, 2.6, 4.5);  // the room
  auto height = [&] { return Uniform(rng, 1.5, 4.0); };
  auto on_ring = [&](int count) {
    const double radius = Uniform(rng, 2.6, 6.0), h = height(), first = Uniform(rng, 0, 2 * M_PI);
    for (int i = 0; i < count; ++i) {
      const double a = first + 2 * M_PI * i / count + Uniform(rng, -0.1, 0.1);
      cams.push_back(
          Camera(rng, {radius * std::cos(a), radius * std::sin(a), h + Uniform(rng, -0.1, 0.1)}));
    }
  };
  auto in_corners = [&](int count) {
    for (int i = 0; i < count; ++i) {
      const int corner = i % 4;
      cams.push_back(
          Camera(rng, {(corner & 1 ? 1 : -1) * half_x, (corner & 2 ? 1 : -1) * half_y, height()}));
    }
  };
  auto along_walls = [&](int count) {
    for (int i = 0; i < count; ++i) {
      const int wall = UniformInt(rng, 0, 3);
      const double along = Uniform(rng, -0.9, 0.9);
      const Eigen::Vector3d p =
          wall < 2 ? Eigen::Vector3d((wall == 0 ? 1 : -1) * half_x, along * half_y, height())
                   : Eigen::Vector3d(along * half_x, (wall == 2 ? 1 : -1) * half_y, height());
      cams.push_back(Camera(rng, p));
    }
  };
  if (layout == "ring") {
    on_ring(n);
  } else if (layout == "corners") {
    in_corners(n);
  } else if (layout == "walls") {
    along_walls(n);
  } else {
    const int ring = n / 2;
    on_ring(ring);
    along_walls(n - ring);
  }
  for (size_t i = 0; i < cams.size(); ++i) cams[i].name = "cam" + std::to_string(i);
  return cams;
}

nlohmann::json CameraJson(const sim::PlacedCamera& c) {
  return {{"name", c.name},
          {"position_m", {c.position_m.x(), c.position_m.y(), c.position_m.z()}},
          {"look_at_m", {c.look_at_m.x(), c.look_at_m.y(), c.look_at_m.z()}},
          {"width", c.width},
          {"height", c.height},
          {"focal_px", c.focal_px},
          {"model", c.model},
          {"distortion", c.distortion}};
}

// The subject: anywhere in the volume with its motion's path inside it, any heading, one of the
// library's motions after the start pose.
void DrawSubject(Rng* rng, Scenario* s, nlohmann::json* drawn) {
  static const char* kMotions[] = {"walk",   "turn",        "squat",        "reach_across",
                                   "crouch", "arm_circles", "jumping_jacks"};
  sim::ClipSpec clip;
  clip.type = kMotions[UniformInt(rng, 0, 6)];
  clip.duration_s = 1.5;
  clip.speed = clip.type == "walk" ? Uniform(rng, 0.6, 1.2) : Uniform(rng, 0.8, 1.2);
  clip.seed = (*rng)();
  s->subjects[0].height_m = Uniform(rng, 1.4, 2.1);
  s->subjects[0].start.heading_rad = Uniform(rng, -M_PI, M_PI);
  const double travel = clip.type == "walk" ? clip.speed * clip.duration_s : 0.0;
  const Eigen::Vector2d heading(std::cos(s->subjects[0].start.heading_rad),
                                std::sin(s->subjects[0].start.heading_rad));
  do {
    const double r = 1.0 * std::sqrt(Uniform(rng, 0, 1)), a = Uniform(rng, -M_PI, M_PI);
    s->subjects[0].start.position = Eigen::Vector2d(r * std::cos(a), r * std::sin(a));
  } while ((s->subjects[0].start.position + travel * heading).norm() > 1.2);
  s->subjects[0].motion = {clip};
  (*drawn)["subject"] = {
      {"height_m", s->subjects[0].height_m},
      {"start_xy_m", {s->subjects[0].start.position.x(), s->subjects[0].start.position.y()}},
      {"heading_deg", s->subjects[0].start.heading_rad * 180 / M_PI},
      {"motion", clip.type},
      {"speed", clip.speed}};
}

void DrawSensor(Rng* rng, Scenario* s, nlohmann::json* drawn) {
  sim::ImageFormationOptions& im = s->source.image;
  im.read_noise_dn = Uniform(rng, 0.5, 4.0);
  im.black_level_dn = std::round(Uniform(rng, 0, 16));
  im.marker_level_dn = Uniform(rng, 80, 250);
  (*drawn)["sensor"] = {{"read_noise_dn", im.read_noise_dn},
                        {"black_level_dn", im.black_level_dn},
                        {"marker_level_dn", im.marker_level_dn}};
}

// Judges a run's metrics against the targets: empty stage when it passes.
void Judge(const nlohmann::json& m, SweepCase* c) {
  auto number = [&](const char* block, const char* field) {
    return m[block][field].is_number() ? m[block][field].get<double>() : std::nan("");
  };
  c->figures = {
      {"centre_error_mm_max", m["calibration"].value("center_error_mm_max", std::nan(""))},
      {"rotation_error_deg_max", m["calibration"].value("rotation_error_deg_max", std::nan(""))},
      {"labeling_accuracy", m["labeling"]["accuracy"]},
      {"swaps", m["labeling"]["swaps"]},
      {"recall", m["marker3d"]["recall"]},
      {"ghosts_per_frame", m["marker3d"]["ghosts_per_frame"]},
      {"joints_deg_mean", m["joints"]["rmse_deg_mean"]},
      {"centroid_rmse_px", m["centroid"]["rmse_px"]}};
  // Whether a calibration miss is the rig's shape (the wand) or its place (the L-frame).
  const nlohmann::json placement =
      m["calibration"].value("world_placement", nlohmann::json::object());
  c->figures["world_rotation_deg"] = placement.value("rotation_deg", nlohmann::json());
  c->figures["rig_shape_error_mm_max"] = placement.value("shape_error_mm_max", nlohmann::json());
  // The fills, reported beside the targets (which do not judge them): a fill that ran away shows.
  const nlohmann::json gaps = m.value("gaps", nlohmann::json::object());
  c->figures["filled_rmse_mm"] = gaps.value("filled_rmse_mm", nlohmann::json());
  c->figures["filled_rmse_upto_50ms_mm"] = gaps.value("filled_rmse_upto_50ms_mm", nlohmann::json());
  auto fail = [&](const std::string& stage, const std::string& reason) {
    c->pass = false;
    c->stage = stage;
    c->reason = reason;
  };
  c->pass = true;
  const double centre = number("calibration", "center_error_mm_max"),
               turn = number("calibration", "rotation_error_deg_max");
  char text[160];
  if (m["calibration"].contains("reason"))
    return fail("calibration", m["calibration"]["reason"].get<std::string>());
  if (!(centre <= kCentreTargetMm) || !(turn <= kRotationTargetDeg)) {
    std::snprintf(
        text, sizeof text,
        "camera centres %.3f mm, rotation %.4f deg off the truth (targets 2 mm, 0.05 deg)", centre,
        turn);
    return fail("calibration", text);
  }
  if (m["labeling"].contains("reason"))
    return fail("labeling", m["labeling"]["reason"].get<std::string>());
  const double accuracy = number("labeling", "accuracy");
  const int swaps = m["labeling"]["swaps"].get<int>();
  if (!(accuracy >= kAccuracyTarget) || swaps > 0) {
    std::snprintf(text, sizeof text, "labeling %.5f, %d swaps (targets 0.999, 0)", accuracy, swaps);
    return fail("labeling", text);
  }
  if (m["joints"].contains("reason"))
    return fail("joints", m["joints"]["reason"].get<std::string>());
  const double joints = number("joints", "rmse_deg_mean");
  if (!(joints <= kJointsTargetDeg)) {
    std::snprintf(text, sizeof text, "joints %.3f deg mean (target 1.5 deg)", joints);
    return fail("joints", text);
  }
}

nlohmann::json CaseJson(const SweepCase& c) {
  nlohmann::json j = {{"index", c.index},  {"rendered", c.rendered}, {"redrawn", c.redrawn},
                      {"drawn", c.drawn},  {"pass", c.pass},         {"figures", c.figures},
                      {"wall_s", c.wall_s}};
  if (!c.pass) {
    j["stage"] = c.stage;
    j["reason"] = c.reason;
  }
  return j;
}

}  // namespace

std::string SweepOptions::Validate() const {
  if (cases < 1) return "--cases: must be at least 1";
  if (rendered < 0 || rendered > cases) return "--rendered: must be 0 .. --cases";
  if (threads < 1) return "--threads: must be at least 1";
  return "";
}

SweepCase JudgeCase(const nlohmann::json& metrics) {
  SweepCase c;
  Judge(metrics, &c);
  return c;
}

Scenario DrawCase(const Scenario& base, uint64_t seed, int index, bool rendered, int* redrawn,
                  nlohmann::json* drawn) {
  Rng rng(seed * 1000003 + static_cast<uint64_t>(index) * 7919 + 11);
  static const char* kLayouts[] = {"ring", "corners", "walls", "mixed"};
  Scenario s = base;
  s.name = "sweep case " + std::to_string(index);
  s.seed = rng();
  s.thresholds.clear();
  s.props.clear();
  s.stressors = {};
  s.calibration = {};
  s.rig_from_file.reset();
  s.observation.path = rendered ? ObservationPath::kRendered : ObservationPath::kAnalytic;
  *redrawn = 0;
  for (;; ++*redrawn) {
    if (*redrawn > kMaxRedraws)
      throw RuntimeFailure("sweep: no capturable studio in " + std::to_string(kMaxRedraws) +
                           " draws");
    const std::string layout = kLayouts[UniformInt(&rng, 0, 3)];
    const int n = UniformInt(&rng, 4, 16);
    s.camera_list = DrawCameras(&rng, layout, n);
    s.rig.cameras = n;
    s.rig.fps = std::vector<double>{100, 120, 180, 200, 240, 262}[UniformInt(&rng, 0, 5)];
    s.rig.focal_spread = 0.01;
    s.rig.principal_spread_px = 3.0;
    s.rig.k1_spread = 0.1;
    s.rig.aim_spread_m = 0.1;
    s.rig.seed = s.seed;
    if (!SeenByThreeCameras(MakeTrueRig(s))) continue;
    *drawn = {{"layout", layout}, {"fps", s.rig.fps}, {"cameras", nlohmann::json::array()}};
    for (const sim::PlacedCamera& c : s.camera_list) (*drawn)["cameras"].push_back(CameraJson(c));
    break;
  }
  s.source.twin.fps = s.rig.fps;
  s.source.exposure_s = std::min(s.source.exposure_s, 0.5 / s.rig.fps);
  DrawSensor(&rng, &s, drawn);
  DrawSubject(&rng, &s, drawn);
  DeriveAnalyticObservation(&s);
  return s;
}

SweepCase RunCase(const Scenario& s, int index, uint64_t seed, bool rendered, int redrawn,
                  const nlohmann::json& drawn, const std::atomic<bool>* stop) {
  SweepCase c;
  c.index = index;
  c.seed = seed;
  c.rendered = rendered;
  c.redrawn = redrawn;
  c.drawn = drawn;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    PipelineOptions po;
    po.stop = stop;
    const PipelineResult r = RunPipeline(s, po);
    if (r.interrupted) {
      c.stage = "interrupted";
      c.reason = "stopped before the case finished";
    } else {
      Judge(RunMetrics(s, r), &c);
    }
  } catch (const std::exception& e) {
    c.pass = false;
    const std::string what = e.what();
    c.stage = what.find("wand session") != std::string::npos ? "calibration" : "error";
    c.reason = what;
  }
  c.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return c;
}

nlohmann::json RunSweep(const Scenario& base, const SweepOptions& o,
                        const std::function<void(const SweepCase&, int)>& on_case) {
  if (const std::string problem = o.Validate(); !problem.empty()) throw InputError(problem);
  std::vector<SweepCase> done(o.cases);
  std::vector<bool> ran(o.cases, false);
  std::mutex lock;
  int finished = 0;
  auto stopped = [&] { return o.stop != nullptr && o.stop->load(); };
  auto run = [&](int i) {
    if (stopped()) return;
    int redrawn = 0;
    nlohmann::json drawn;
    const bool rendered = i < o.rendered;
    SweepCase c;
    try {
      const Scenario s = DrawCase(base, o.seed, i, rendered, &redrawn, &drawn);
      c = RunCase(s, i, o.seed, rendered, redrawn, drawn, o.stop);
    } catch (const std::exception& e) {
      c.index = i;
      c.stage = "error";
      c.reason = e.what();
    }
    if (c.stage == "interrupted") return;
    const std::lock_guard<std::mutex> guard(lock);
    done[i] = c;
    ran[i] = true;
    ++finished;
    if (on_case) on_case(c, finished);
  };
  // Rendered cases one at a time (each renders on its own GL context); analytic ones side by side.
  for (int i = 0; i < o.rendered; ++i) run(i);
  std::atomic<int> next{o.rendered};
  std::vector<std::thread> workers;
  for (int t = 0; t < o.threads; ++t) {
    workers.emplace_back([&] {
      for (int i = next++; i < o.cases; i = next++) run(i);
    });
  }
  for (std::thread& w : workers) w.join();
  nlohmann::json out = {{"seed", o.seed}, {"cases", nlohmann::json::array()}};
  int passed = 0, redrawn = 0, cases = 0;
  std::vector<double> wall;
  for (int i = 0; i < o.cases; ++i) {
    if (!ran[i]) continue;
    const SweepCase& c = done[i];
    ++cases;
    out["cases"].push_back(CaseJson(c));
    passed += c.pass;
    redrawn += c.redrawn;
    wall.push_back(c.wall_s);
  }
  out["summary"] = {{"cases", cases},
                    {"passed", passed},
                    {"redrawn", redrawn},
                    {"rendered", std::min(o.rendered, cases)},
                    {"interrupted", cases < o.cases}};
  if (!wall.empty()) {
    std::nth_element(wall.begin(), wall.begin() + wall.size() / 2, wall.end());
    out["summary"]["wall_s_median"] = wall[wall.size() / 2];
  }
  return out;
}

}  // namespace mocap::scenarios
