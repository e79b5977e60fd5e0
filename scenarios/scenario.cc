#include "scenarios/scenario.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <set>

#include "core/error.h"
#include "core/yaml_options.h"
#include "core/yaml_util.h"
#include "io/calibration_file.h"
#include "io/rigid_body_file.h"
#include "io/subjects_file.h"
#include "scenarios/scenario_keys.h"

namespace mocap::scenarios {

namespace {

// The keys of the ring shorthand: a studio given camera by camera has none of them.
constexpr std::string_view kRingKeys[] = {"cameras",   "radius_m", "height_m", "first_azimuth_deg",
                                          "aim",       "width",    "height",   "focal_px",
                                          "k1_per_px2"};

sim::PlacedCamera LoadPlacedCamera(const YamlNode& c, int index) {
  c.RequireKeys(ScenarioBlockAt("rig.camera_list").Keys());
  sim::PlacedCamera p;
  p.name = c.Get("name", ("cam" + std::to_string(index)).c_str());
  if (!c.Has("position_m") || !c.Has("look_at_m"))
    c.Fail("a camera needs position_m and look_at_m");
  p.position_m = c["position_m"].AsVector3();
  p.look_at_m = c["look_at_m"].AsVector3();
  if (c.Has("up")) p.up = c["up"].AsVector3();
  p.width = c.Get("width", p.width);
  p.height = c.Get("height", p.height);
  p.focal_px = c.Get("focal_px", p.focal_px);
  if (c.Has("principal_px")) {
    const std::vector<double> pp = c["principal_px"].AsDoubles();
    if (pp.size() != 2) c["principal_px"].Fail("expected [cx, cy]");
    p.principal_px = Eigen::Vector2d(pp[0], pp[1]);
  }
  p.model = c.Get("model", p.model.c_str());
  if (c.Has("distortion")) p.distortion = c["distortion"].AsDoubles();
  if (const std::string why = p.Validate(); !why.empty()) c.Fail(why);
  return p;
}

// rig.camera_list (cameras placed one by one) or rig.calibration_file (a real rig's calibrated
// cameras): either replaces the ring.
template <typename Resolve>
void LoadListedCameras(const YamlNode& r, const Resolve& resolve, Scenario* s) {
  const bool listed = r.Has("camera_list"), from_file = r.Has("calibration_file");
  if (!listed && !from_file) return;
  if (listed && from_file) r.Fail("give camera_list or calibration_file, not both");
  for (std::string_view key : kRingKeys) {
    if (r.Has(key))
      r[key].Fail("a ring key: not with " +
                  std::string(listed ? "camera_list" : "calibration_file"));
  }
  if (listed) {
    const std::vector<YamlNode> cameras = r["camera_list"].Elements();
    if (cameras.empty()) r["camera_list"].Fail("needs at least one camera");
    for (size_t i = 0; i < cameras.size(); ++i)
      s->camera_list.push_back(LoadPlacedCamera(cameras[i], static_cast<int>(i)));
    for (size_t a = 0; a < s->camera_list.size(); ++a) {
      for (size_t b = a + 1; b < s->camera_list.size(); ++b) {
        if (s->camera_list[a].name == s->camera_list[b].name) {
          cameras[b].Fail("a second camera named " + s->camera_list[b].name);
        }
      }
    }
    s->rig.cameras = static_cast<int>(s->camera_list.size());
  } else {
    s->calibration_file_rig = resolve(r["calibration_file"].AsString());
    try {
      s->rig_from_file = io::ReadCalibration(s->calibration_file_rig);
    } catch (const InputError& e) {
      r["calibration_file"].Fail(e.what());
    }
    if (s->rig_from_file->cameras.empty())
      r["calibration_file"].Fail("the calibration file has no camera");
    // The twin films through these lenses: each must map its image one to one.
    for (const recon::RigCamera& c : s->rig_from_file->cameras) {
      if (const std::string problem = recon::LensProblem(c.intrinsics); !problem.empty())
        r["calibration_file"].Fail("camera " + c.name + ": " + problem);
    }
    s->rig.cameras = static_cast<int>(s->rig_from_file->cameras.size());
    if (!r.Has("fps")) s->rig.fps = s->rig_from_file->fps;
  }
}

}  // namespace

namespace {

// Paths in a scenario file are relative to the file's folder.
using Resolver = std::function<std::string(const std::string&)>;

// rig: the ring (or the cameras listed, or a calibration file's).
void ParseRig(const YamlNode& root, const Resolver& resolve, Scenario* s) {
  if (root.Has("rig")) {
    const YamlNode r = root["rig"];
    r.RequireKeys(ScenarioBlockAt("rig").Keys());
    LoadListedCameras(r, resolve, s);
    ReadOptionKeys(r, sim::RingRigKeys(), &s->rig);
    if (r.Has("aim")) s->rig.aim = r["aim"].AsVector3();
    const std::string problem = s->rig.Validate();
    if (!problem.empty()) r.Fail(problem);
  }
}

// A subject's height and start placement (`subject`'s, or an entry of `subjects`).
void ParsePlacement(const YamlNode& node, bool ring, ScenarioSubject* subject) {
  subject->height_m = node.Get("height_m", 1.70);
  if (!(subject->height_m >= 1.0 && subject->height_m <= 2.5))
    node["height_m"].Fail("must be 1.0 .. 2.5 m");
  if (node.Has("start_xy_m")) {
    const std::vector<double> xy = node["start_xy_m"].AsDoubles();
    if (xy.size() != 2) node["start_xy_m"].Fail("expected [x, y]");
    subject->start.position = {xy[0], xy[1]};
    // A ring's volume is its own; a studio of placed cameras sees what its cameras see.
    if (ring && subject->start.position.norm() > sim::kVolumeRadiusM)
      node["start_xy_m"].Fail("outside the capture volume");
  }
  subject->start.heading_rad = node.Get("heading_deg", 0.0) * M_PI / 180;
}

// A motion list: the humanoid's clips.
std::vector<sim::ClipSpec> ParseClips(const YamlNode& motion, const Resolver& resolve,
                                      uint64_t seed) {
  std::vector<sim::ClipSpec> clips;
  for (const YamlNode& clip : motion.Elements()) {
    clip.RequireKeys(ScenarioBlockAt("motion").Keys());
    sim::ClipSpec c;
    c.type = clip["type"].AsString();
    c.duration_s = clip.Get("duration_s", c.type == "bvh" ? 0.0 : 2.0);
    c.speed = clip.Get("speed", 1.0);
    c.seed = static_cast<uint64_t>(clip.Get("seed", static_cast<int64_t>(seed)));
    if (clip.Has("file")) c.file = resolve(clip["file"].AsString());
    c.bvh_scale = clip.Get("bvh_scale", 0.0);
    const auto types = sim::ProceduralClipTypes();
    if (c.type != "bvh" && std::find(types.begin(), types.end(), c.type) == types.end()) {
      std::string known;
      for (const std::string& t : types) known += t + ", ";
      clip["type"].Fail("unknown motion type '" + c.type + "' (known: " + known + "bvh)");
    }
    if (c.type != "bvh" && !(c.duration_s > 0 && c.duration_s <= 3600))
      clip["duration_s"].Fail("must be in (0, 3600]");
    if (!(c.speed > 0.05 && c.speed <= 5)) clip["speed"].Fail("must be in (0.05, 5]");
    if (c.type == "bvh" && c.file.empty()) clip.Fail("a bvh clip needs 'file'");
    clips.push_back(c);
  }
  if (clips.empty()) motion.Fail("needs at least one clip");
  return clips;
}

// subjects: the people in the volume, each with its own placement and motion.
void ParseSubjectList(const YamlNode& root, const Resolver& resolve, Scenario* s) {
  const bool ring = s->camera_list.empty() && !s->rig_from_file;
  s->subjects.clear();
  std::set<std::string> names;
  for (const YamlNode& entry : root["subjects"].Elements()) {
    entry.RequireKeys(ScenarioBlockAt("subjects").Keys());
    ScenarioSubject subject;
    subject.name =
        entry.Has("name") ? entry["name"].AsString() : "S" + std::to_string(s->subjects.size() + 1);
    if (!io::IsPlainName(subject.name))
      entry["name"].Fail("a subject's name is letters, digits, '_' and '-'");
    if (!names.insert(subject.name).second)
      entry["name"].Fail("a second subject named '" + subject.name + "'");
    ParsePlacement(entry, ring, &subject);
    subject.mark =
        entry.Has("mark_xy_m") ? FloorPointOrNone(entry["mark_xy_m"]) : subject.start.position;
    subject.motion = ParseClips(entry["motion"], resolve, s->seed + s->subjects.size());
    s->subjects.push_back(std::move(subject));
  }
  if (s->subjects.empty()) root["subjects"].Fail("needs at least one subject");
  if (s->subjects.size() > 16) root["subjects"].Fail("at most 16 subjects");
}

// subject: what stands in the studio (the humanoid, or the calibration tools), its models and
// marker set; with no `subjects` list, also the one subject's height and start.
void ParseSubject(const YamlNode& root, const Resolver& resolve, Scenario* s) {
  const YamlNode subject = root["subject"];
  const bool listed = root.Has("subjects");
  if (listed) {
    subject.RequireKeys(ScenarioBlockAt("subject", "listed").Keys());
  } else {
    subject.RequireKeys(ScenarioBlockAt("subject").Keys());
  }
  const std::string kind = subject.Get("kind", "humanoid");
  if (kind == "calibration_tools") {
    s->subject = sim::Subject::kCalibrationTools;
  } else if (kind != "humanoid") {
    subject["kind"].Fail("expected humanoid or calibration_tools, got '" + kind + "'");
  }
  s->models_dir = resolve(subject.Get("models_dir", "../models"));
  const bool tools = s->subject == sim::Subject::kCalibrationTools;
  s->marker_set = resolve(subject.Get(
      "marker_set", tools ? "../models/calibration_tools.yaml" : "../models/markers.yaml"));
  if (listed && tools) root["subjects"].Fail("the calibration tools are filmed without subjects");
  if (!listed)
    ParsePlacement(subject, s->camera_list.empty() && !s->rig_from_file, &s->subjects[0]);
}

// motion (the humanoid's clips: one subject's, when the scenario has no `subjects` list) or
// calibration_session (the tools').
void ParseMotion(const YamlNode& root, const Resolver& resolve, Scenario* s) {
  const bool tools = s->subject == sim::Subject::kCalibrationTools;
  if (tools) {
    if (root.Has("motion"))
      root["motion"].Fail("the calibration tools follow calibration_session, not motion clips");
    if (root.Has("calibration_session")) {
      const YamlNode c = root["calibration_session"];
      c.RequireKeys(ScenarioBlockAt("calibration_session").Keys());
      sim::CalibrationMotionSpec& cs = s->calibration_session;
      cs.lframe_s = c.Get("lframe_s", cs.lframe_s);
      cs.wand_s = c.Get("wand_s", cs.wand_s);
      cs.speed = c.Get("speed", cs.speed);
      cs.seed = static_cast<uint64_t>(c.Get("seed", static_cast<int64_t>(s->seed)));
      const std::string problem = cs.Validate();
      if (!problem.empty()) c.Fail(problem);
    } else {
      s->calibration_session.seed = s->seed;
    }
    return;
  }
  if (root.Has("calibration_session"))
    root["calibration_session"].Fail("only for subject.kind: calibration_tools");
  if (root.Has("subjects")) {
    if (root.Has("motion"))
      root["motion"].Fail("with a subjects list, each subject has its own motion");
    ParseSubjectList(root, resolve, s);
    return;
  }
  s->subjects[0].motion = ParseClips(root["motion"], resolve, s->seed);
}

// props: pillars and boxes in the volume.
void ParseProps(const YamlNode& root, Scenario* s) {
  if (root.Has("props")) {
    for (const YamlNode& p : root["props"].Elements()) s->props.push_back(LoadProp(p));
  }
}

// A rigid body's path in the twin: still, a figure eight (a drone), or carried by the subject.
sim::RigidBodyPath ParseRigidBodyPath(const YamlNode& node,
                                      const std::vector<ScenarioSubject>& subjects) {
  sim::RigidBodyPath path;
  const std::string type = node["type"].AsString();
  if (type == "still") {
    node.RequireKeys(ScenarioBlockAt("rigid_bodies.path", "still").Keys());
    path.position_m = node["position_m"].AsVector3();
    if (node.Has("rotation_deg")) path.rotation_deg = node["rotation_deg"].AsVector3();
  } else if (type == "figure_eight") {
    node.RequireKeys(ScenarioBlockAt("rigid_bodies.path", "figure_eight").Keys());
    path.type = sim::RigidBodyPathType::kFigureEight;
    const std::vector<double> centre = node["centre_m"].AsDoubles();
    if (centre.size() != 2)
      node["centre_m"].Fail("expected [x, y] (the flight height is height_m)");
    path.position_m = Eigen::Vector3d(centre[0], centre[1], node["height_m"].AsDouble());
    const std::vector<double> size = node["size_m"].AsDoubles();
    if (size.size() != 2 || !(size[0] > 0 && size[1] > 0))
      node["size_m"].Fail("expected [length along x, width along y] above 0");
    path.size_m = Eigen::Vector2d(size[0], size[1]);
    path.speed_mps = node["speed_mps"].AsDouble();
    if (!(path.speed_mps > 0 && path.speed_mps < 30))
      node["speed_mps"].Fail("expected a speed in (0, 30) m/s");
  } else if (type == "carried") {
    node.RequireKeys(ScenarioBlockAt("rigid_bodies.path", "carried").Keys());
    path.type = sim::RigidBodyPathType::kCarried;
    size_t carrier = 0;  // the first subject unless named
    if (node.Has("subject")) {
      const std::string name = node["subject"].AsString();
      while (carrier < subjects.size() && subjects[carrier].name != name) ++carrier;
      if (carrier == subjects.size()) {
        std::string known;
        for (const ScenarioSubject& subject : subjects)
          known += (known.empty() ? "" : ", ") + subject.name;
        node["subject"].Fail("no subject '" + name + "' (the scenario's: " + known + ")");
      }
    }
    // The segment's name in the model (sim::SubjectParts' prefix).
    path.segment =
        (carrier == 0 ? "" : "S" + std::to_string(carrier + 1) + "_") + node["segment"].AsString();
    if (node.Has("offset_m")) path.offset_m = node["offset_m"].AsVector3();
    if (node.Has("rotation_deg")) path.rotation_deg = node["rotation_deg"].AsVector3();
  } else {
    node["type"].Fail("expected still, figure_eight or carried");
  }
  return path;
}

// rigid_bodies: each a body (as in a rigid body file, or `file:` naming one and `name:` the
// body in it) and its `path:`.
void ParseRigidBodies(const YamlNode& root, const Resolver& resolve, Scenario* s) {
  if (!root.Has("rigid_bodies")) return;
  std::set<std::string> names;
  for (const YamlNode& entry : root["rigid_bodies"].Elements()) {
    ScenarioRigidBody body;
    if (entry.Has("file")) {
      entry.RequireKeys(ScenarioBlockAt("rigid_bodies", "file").Keys());
      const std::string name = entry["name"].AsString();
      const std::vector<recon::RigidBodyDefinition> in_file =
          io::ReadRigidBodies(resolve(entry["file"].AsString()));
      const auto it = std::find_if(in_file.begin(), in_file.end(),
                                   [&](const auto& b) { return b.name == name; });
      if (it == in_file.end())
        entry["name"].Fail("no body '" + name + "' in " + entry["file"].AsString());
      body.definition = *it;
    } else {
      body.definition = io::ParseRigidBody(entry, {"path"});
    }
    const std::string& name = body.definition.name;
    if (!io::IsPlainName(name)) entry["name"].Fail("a body's name is letters, digits, '_' and '-'");
    if (!names.insert(name).second) entry["name"].Fail("a second body named '" + name + "'");
    body.path = ParseRigidBodyPath(entry["path"], s->subjects);
    s->source.twin.rigid_body_paths.push_back(body.path);
    s->rigid_bodies.push_back(std::move(body));
  }
}

// sim, render, noise: the twin's stepping and image formation.
void ParseImaging(const YamlNode& root, Scenario* s) {
  const bool tools = s->subject == sim::Subject::kCalibrationTools;
  capture::SimSourceOptions& o = s->source;
  o.seed = s->seed;
  o.twin.fps = s->rig.fps;
  if (tools) o.twin.mode = sim::SimMode::kKinematic;
  if (root.Has("sim")) {
    const YamlNode sim = root["sim"];
    sim.RequireKeys(ScenarioBlockAt("sim").Keys());
    const std::string mode = sim.Get("mode", "physics");
    const auto m = sim::SimModeFromName(mode);
    if (!m) sim["mode"].Fail("expected physics or kinematic, got '" + mode + "'");
    o.twin.mode = *m;
    if (tools && sim.Has("mode") && *m != sim::SimMode::kKinematic) {
      sim["mode"].Fail("the calibration tools are played kinematically (mode: kinematic)");
    }
    ReadOptionKeys(sim, sim::TwinStepKeys(), &o.twin);
  }
  if (root.Has("render")) {
    const YamlNode r = root["render"];
    r.RequireKeys(ScenarioBlockAt("render").Keys());
    const std::string backend = r.Get("backend", "auto");
    const auto b = sim::GlBackendFromName(backend);
    if (!b) r["backend"].Fail("expected auto, egl or osmesa, got '" + backend + "'");
    o.gl = *b;
    ReadOptionKeys(r, sim::RenderOptionKeys(), &o.image);
    o.exposure_s = r.Get("exposure_s", o.exposure_s);
    if (!(o.exposure_s >= 0 && o.exposure_s <= 1.0 / s->rig.fps))
      r["exposure_s"].Fail("must be 0 .. one frame period");
  }
  if (root.Has("noise")) {
    const YamlNode n = root["noise"];
    n.RequireKeys(ScenarioBlockAt("noise").Keys());
    ReadOptionKeys(n, sim::SensorNoiseOptionKeys(), &o.image);
  }
  const std::string problem = o.image.Validate();
  if (!problem.empty()) root.Fail("render/noise: " + problem);
}

// detection (fixed thresholds) and observation (rendered or analytic).
void ParseDetection(const YamlNode& root, Scenario* s) {
  // Detection: thresholds from each camera's background, unless the file fixes them.
  if (root.Has("detection")) {
    const YamlNode d = root["detection"];
    const ScenarioBlock& keys = ScenarioBlockAt("detection");
    d.RequireKeys(keys.Keys());
    capture::DetectorOptions& fixed = s->detection.options;
    s->detection.adaptive = std::none_of(keys.tabled.begin(), keys.tabled.end(),
                                         [&](const TableKey& k) { return d.Has(k.key); });
    ReadOptionKeys(d, capture::DetectorThresholdKeys(), &fixed);
    fixed.min_peak = fixed.seed_threshold;
    if (const std::string why = fixed.Validate(); !why.empty()) d.Fail(why);
  }
  DeriveAnalyticObservation(s);
  capture::AnalyticObserverOptions& ao = s->observation.analytic;
  if (!s->source.image.noise) ao.centroid_noise_px = 0;
  if (root.Has("observation")) {
    const YamlNode ob = root["observation"];
    ob.RequireKeys(ScenarioBlockAt("observation").Keys());
    const std::string path_name = ob.Get("path", "rendered");
    const std::optional<ObservationPath> path = ObservationPathFromName(path_name);
    if (!path) ob["path"].Fail("expected rendered or analytic, got '" + path_name + "'");
    s->observation.path = *path;
    ReadOptionKeys(ob, capture::AnalyticObservationKeys(), &ao);
    if (const std::string why = ao.Validate(); !why.empty()) ob.Fail(why);
  }
}

// calibration: where the tracker's calibration comes from.
void ParseCalibration(const YamlNode& root, const Resolver& resolve, Scenario* s) {
  const bool tools = s->subject == sim::Subject::kCalibrationTools;
  if (root.Has("calibration")) {
    const YamlNode c = root["calibration"];
    if (tools)
      c.Fail("only for a humanoid scenario (a calibration scenario is the session itself)");
    c.RequireKeys(ScenarioBlockAt("calibration").Keys());
    CalibrationSettings& cs = s->calibration;
    const std::string source = c.Get("source", c.Has("file") ? "file" : "wand");
    if (source == "wand") {
      cs.source = CalibrationSettings::Source::kWand;
    } else if (source == "truth") {
      cs.source = CalibrationSettings::Source::kTruth;
    } else if (source == "file") {
      cs.source = CalibrationSettings::Source::kFile;
      if (!c.Has("file")) c.Fail("source file needs file: PATH");
      cs.file = resolve(c["file"].AsString());
      if (!std::filesystem::exists(cs.file)) c["file"].Fail("no such file: " + cs.file);
    } else {
      c["source"].Fail("expected wand, truth or file, got '" + source + "'");
    }
    ReadOptionKeys(c, CalibrationKeys(), &cs);
  }
}

// stressors on cameras: failures and bumps.
void ParseCameraStressors(const YamlNode& st, Scenario* s) {
  auto camera_index = [&](const YamlNode& node) {
    if (!node.Has("camera")) node.Fail("needs camera (an index into the rig)");
    const int64_t c = node["camera"].AsInt();
    if (c < 0 || c >= s->rig.cameras) {
      node["camera"].Fail("camera " + std::to_string(c) + " is not in the rig (0 .. " +
                          std::to_string(s->rig.cameras - 1) + ")");
    }
    return static_cast<int>(c);
  };
  if (st.Has("camera_failures")) {
    for (const YamlNode& f : st["camera_failures"].Elements()) {
      f.RequireKeys(ScenarioBlockAt("stressors.camera_failures").Keys());
      CameraFailure cf{camera_index(f), {f.Get("start_s", 0.0), f.Get("duration_s", 0.0)}};
      if (!(cf.span.start_s >= 0)) f["start_s"].Fail("must be 0 or more");
      if (!(cf.span.duration_s >= 0)) f["duration_s"].Fail("must be 0 (to the end) or more");
      if (cf.span.duration_s == 0) cf.span.duration_s = 1e9;
      s->stressors.camera_failures.push_back(cf);
    }
  }
  if (st.Has("camera_bumps")) {
    for (const YamlNode& b : st["camera_bumps"].Elements()) {
      b.RequireKeys(ScenarioBlockAt("stressors.camera_bumps").Keys());
      CameraBump bump;
      bump.camera = camera_index(b);
      bump.start_s = b.Get("start_s", 0.0);
      bump.angle_deg = b.Get("angle_deg", bump.angle_deg);
      if (b.Has("axis")) bump.axis = b["axis"].AsVector3();
      if (!(bump.start_s >= 0)) b["start_s"].Fail("must be 0 or more");
      if (!(std::abs(bump.angle_deg) <= 45)) b["angle_deg"].Fail("must be within +-45 deg");
      if (!(bump.axis.norm() > 0)) b["axis"].Fail("must not be zero");
      bump.axis.normalize();
      s->stressors.camera_bumps.push_back(bump);
    }
  }
}

// stressors on frame sets: lost sets, timing jitter, cameras off the rig's instant.
void ParseFrameStressors(const YamlNode& st, Scenario* s) {
  s->stressors.timing_jitter_us = st.Get("timing_jitter_us", 0.0);
  const double period_us = 1e6 / s->rig.fps;
  if (!(s->stressors.timing_jitter_us >= 0 && s->stressors.timing_jitter_us <= period_us)) {
    st["timing_jitter_us"].Fail("must be 0 .. one frame period (" + std::to_string(period_us) +
                                " us)");
  }
  if (st.Has("camera_time_offsets_us")) {
    const YamlNode offsets = st["camera_time_offsets_us"];
    for (const YamlNode& offset : offsets.Elements()) {
      const double us = offset.AsDouble();
      if (!(std::abs(us) <= period_us))
        offset.Fail("must be within one frame period (" + std::to_string(period_us) + " us)");
      s->stressors.camera_time_offsets_us.push_back(us);
    }
    if (static_cast<int>(s->stressors.camera_time_offsets_us.size()) != s->rig.cameras) {
      offsets.Fail("needs one offset per camera (" + std::to_string(s->rig.cameras) + "), got " +
                   std::to_string(s->stressors.camera_time_offsets_us.size()));
    }
  }
}

// stressors on the rig and the body: a calibration off the truth, skin that slides.
void ParseBodyAndRigStressors(const YamlNode& st, Scenario* s) {
  if (st.Has("calibration_error")) {
    const YamlNode c = st["calibration_error"];
    c.RequireKeys(ScenarioBlockAt("stressors.calibration_error").Keys());
    ReadOptionKeys(c, CalibrationErrorKeys(), &s->stressors.calibration_error);
  }
  if (st.Has("soft_tissue")) {
    const YamlNode t = st["soft_tissue"];
    t.RequireKeys(ScenarioBlockAt("stressors.soft_tissue").Keys());
    sim::SoftTissueOptions& skin = s->source.twin.soft_tissue;
    skin.seed = s->seed;
    ReadOptionKeys(t, sim::SoftTissueOptionKeys(), &skin);
  }
}

// stressors: every camera dark for a while.
void ParseBlackouts(const YamlNode& st, Scenario* s) {
  if (st.Has("blackouts")) {
    for (const YamlNode& b : st["blackouts"].Elements()) {
      b.RequireKeys(ScenarioBlockAt("stressors.blackouts").Keys());
      if (!b.Has("start_s") || !b.Has("duration_s"))
        b.Fail("a blackout needs start_s and duration_s");
      const TimeSpan span{b["start_s"].AsDouble(), b["duration_s"].AsDouble()};
      if (!(span.start_s >= 0)) b["start_s"].Fail("must be 0 or more");
      if (!(span.duration_s > 0)) b["duration_s"].Fail("must be positive");
      s->stressors.blackouts.push_back(span);
    }
  }
}

// stressors: what the twin does to the capture.
void ParseStressors(const YamlNode& root, Scenario* s) {
  if (!root.Has("stressors")) return;
  const YamlNode st = root["stressors"];
  st.RequireKeys(ScenarioBlockAt("stressors").Keys());
  ReadOptionKeys(st, StressorKeys(), &s->stressors);
  ParseCameraStressors(st, s);
  if (st.Has("reflections")) {
    for (const YamlNode& r : st["reflections"].Elements())
      s->stressors.reflections.push_back(r.AsVector3());
  }
  ParseFrameStressors(st, s);
  ParseBodyAndRigStressors(st, s);
  ParseBlackouts(st, s);
}

// tracker: the tracker's options.
void ParseTracker(const YamlNode& root, Scenario* s) {
  if (root.Has("tracker")) {
    const YamlNode t = root["tracker"];
    t.RequireKeys(ScenarioBlockAt("tracker").Keys());
    ReadOptionKeys(t, recon::TrackerOptionKeys(), &s->tracker);
    if (const std::string why = s->tracker.Validate(); !why.empty()) t.Fail(why);
  }
}

// ik: the figure's solve and the subject's measurement.
void ParseIk(const YamlNode& root, const Resolver& resolve, Scenario* s) {
  if (root.Has("ik")) {
    const YamlNode k = root["ik"];
    k.RequireKeys(ScenarioBlockAt("ik").Keys());
    ReadOptionKeys(k, ik::IkOptionKeys(), &s->ik.options);
    ReadOptionKeys(k, IkSettingKeys(), &s->ik);
    if (k.Has("subject_file")) s->ik.subject_file = resolve(k["subject_file"].AsString());
  }
}

// thresholds: block.field_min / _max of metrics.json.
void ParseThresholds(const YamlNode& root, Scenario* s) {
  if (root.Has("thresholds")) {
    // block.field_min / block.field_max of metrics.json; the block is checked here so that a
    // typo fails before the run, the field when the metrics exist.
    static const std::vector<std::string> kBlocks = {
        "centroid", "marker3d", "labeling",    "gaps",         "joints",
        "subject",  "timing",   "calibration", "rigid_bodies", "subjects"};
    for (const auto& [key, value] : root["thresholds"].Entries()) {
      const bool bound = key.size() > 4 && (key.ends_with("_min") || key.ends_with("_max"));
      const std::string block = key.substr(0, key.find('.'));
      if (!bound || key.find('.') == std::string::npos ||
          std::find(kBlocks.begin(), kBlocks.end(), block) == kBlocks.end()) {
        root["thresholds"][key].Fail(
            "expected <block>.<field>_min or _max with block one of centroid, marker3d, labeling, "
            "gaps, joints, subject, timing, calibration, rigid_bodies (rigid_bodies.NAME.field), "
            "subjects "
            "(subjects.NAME.block.field)");
      }
      s->thresholds[key] = value.AsDouble();
    }
  }
}

}  // namespace

sim::Prop LoadProp(const YamlNode& p) {
  p.RequireKeys(ScenarioBlockAt("props").Keys());
  sim::Prop prop;
  prop.name = p["name"].AsString();
  prop.shape = p["shape"].AsString();
  if (prop.shape != "cylinder" && prop.shape != "box") p["shape"].Fail("expected cylinder or box");
  prop.position = p["position_m"].AsVector3();
  const std::vector<double> size = p["size_m"].AsDoubles();
  const size_t expected = prop.shape == "cylinder" ? 2 : 3;
  if (size.size() != expected) {
    p["size_m"].Fail(prop.shape == "cylinder" ? "expected [radius, half height]"
                                              : "expected [half x, half y, half z]");
  }
  for (double v : size) {
    if (!(v > 0 && v < 20)) p["size_m"].Fail("sizes must be in (0, 20) m");
  }
  prop.size = Eigen::Vector3d(size[0], size[1], expected == 3 ? size[2] : 0.0);
  return prop;
}

Scenario LoadScenario(const std::string& path) {
  const YamlNode root = YamlNode::LoadFile(path);
  root.RequireKeys(ScenarioBlockAt("").Keys());
  Scenario s;
  s.file = path;
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  const Resolver resolve = [&dir](const std::string& p) {
    return std::filesystem::path(p).is_absolute() ? p : (dir / p).lexically_normal().string();
  };
  s.name = root["name"].AsString();
  s.seed = static_cast<uint64_t>(root.Get("seed", int64_t{1}));
  s.rig.seed = s.seed;
  // In this order: later blocks read earlier ones (the rig's cameras and rate, the subject's kind).
  ParseRig(root, resolve, &s);
  ParseSubject(root, resolve, &s);
  ParseMotion(root, resolve, &s);
  ParseProps(root, &s);
  ParseImaging(root, &s);
  ParseRigidBodies(root, resolve, &s);
  ParseDetection(root, &s);
  ParseCalibration(root, resolve, &s);
  ParseStressors(root, &s);
  ParseTracker(root, &s);
  ParseIk(root, resolve, &s);
  ParseThresholds(root, &s);
  return s;
}

std::vector<std::string> SubjectNames(const Scenario& scenario) {
  std::vector<std::string> names;
  for (const ScenarioSubject& subject : scenario.subjects) names.push_back(subject.name);
  return names;
}

std::unique_ptr<sim::HumanoidModel> BuildModel(const Scenario& scenario) {
  sim::ModelOptions mo;
  mo.models_dir = scenario.models_dir;
  mo.subject = scenario.subject;
  if (scenario.subject == sim::Subject::kHumanoid) {
    mo.height_m = scenario.subjects[0].height_m;
    for (size_t k = 1; k < scenario.subjects.size(); ++k)
      mo.more_subjects_height_m.push_back(scenario.subjects[k].height_m);
  }
  mo.markers = MarkerSet::Load(scenario.marker_set);
  mo.props = scenario.props;
  for (const ScenarioRigidBody& b : scenario.rigid_bodies)
    mo.rigid_bodies.push_back({b.definition.name, b.definition.markers, b.definition.diameter_m});
  return sim::HumanoidModel::Build(mo);
}

recon::Rig MakeTrueRig(const Scenario& scenario) {
  if (scenario.rig_from_file) {
    recon::Rig rig = *scenario.rig_from_file;
    rig.fps = scenario.rig.fps;
    return rig;
  }
  if (!scenario.camera_list.empty()) return sim::MakePlacedRig(scenario.camera_list, scenario.rig);
  return sim::MakeRingRig(scenario.rig);
}

recon::Rig MakeNominalRig(const Scenario& scenario) {
  // A real rig's calibration is its own best first guess.
  if (scenario.rig_from_file) return MakeTrueRig(scenario);
  sim::RingRigOptions o = scenario.rig;
  o.focal_spread = o.principal_spread_px = o.k1_spread = o.aim_spread_m = 0;
  return scenario.camera_list.empty() ? sim::MakeRingRig(o)
                                      : sim::MakePlacedRig(scenario.camera_list, o);
}

// The twin's figures do not collide: subjects whose motions bring their pelvises closer than
// their trunks allow would pass through each other. InputError naming them and when.
void CheckSubjectsKeepApart(const Scenario& scenario, const sim::HumanoidModel& model,
                            const sim::Motion& motion) {
  constexpr double kTrunkRadiusM = 0.25;  // the reference figure's, arms aside, at 1.70 m
  constexpr double kStepS = 1.0 / 30;
  std::vector<double> qpos(static_cast<size_t>(model.model()->nq));
  for (double t = 0; t <= motion.duration_s() + 1e-9; t += kStepS) {
    motion.Sample(t, qpos.data());
    for (int a = 0; a < model.num_subjects(); ++a) {
      for (int b = a + 1; b < model.num_subjects(); ++b) {
        const sim::SubjectParts& pa = model.subject_parts(a);
        const sim::SubjectParts& pb = model.subject_parts(b);
        const Eigen::Vector2d da(qpos[pa.qpos_adr], qpos[pa.qpos_adr + 1]),
            db(qpos[pb.qpos_adr], qpos[pb.qpos_adr + 1]);
        const double apart = (da - db).norm(), needed = kTrunkRadiusM * (pa.scale + pb.scale);
        if (apart >= needed) continue;
        char when[160];
        std::snprintf(when, sizeof when,
                      " come within %.2f m of each other at %.2f s (their trunks need %.2f m)",
                      apart, t, needed);
        throw InputError(scenario.file + ": subjects " + scenario.subjects[a].name + " and " +
                         scenario.subjects[b].name + when +
                         ": the twin's figures do not collide, they would pass through each other; "
                         "keep their motions apart");
      }
    }
  }
}

std::unique_ptr<sim::Motion> MakeMotion(const Scenario& scenario, const sim::HumanoidModel& model) {
  if (scenario.subject == sim::Subject::kCalibrationTools) {
    return sim::MakeCalibrationMotion(model.model(), scenario.calibration_session);
  }
  std::vector<std::unique_ptr<sim::Motion>> motions;
  std::vector<sim::QposSpan> spans;
  for (int k = 0; k < model.num_subjects(); ++k) {
    const sim::SubjectParts& part = model.subject_parts(k);
    const ScenarioSubject& subject = scenario.subjects.at(k);
    motions.push_back(
        sim::MakeMotionSequence(model.model(), subject.motion, subject.start, part.prefix));
    spans.push_back({part.qpos_adr, part.nq});
  }
  auto together = sim::PlayTogether(model.model()->nq, std::move(motions), std::move(spans));
  CheckSubjectsKeepApart(scenario, model, *together);
  return together;
}

void DeriveAnalyticObservation(Scenario* s) {
  const capture::SimSourceOptions& o = s->source;
  capture::AnalyticObserverOptions& ao = s->observation.analytic;
  ao.seed = s->seed;
  ao.exposure_s = o.exposure_s;
  ao.psf_sigma_px = o.image.psf_sigma_px;
  ao.marker_level_dn = o.image.marker_level_dn;
  ao.black_level_dn = o.image.black_level_dn;
  // Computed detections follow the thresholds the images would have been given.
  ao.detector = s->detection.adaptive
                    ? capture::ThresholdsFor(capture::SensorBackground(
                          o.image.black_level_dn, o.image.read_noise_dn, o.image.marker_level_dn))
                    : s->detection.options;
}

void OverrideGlBackend(const std::string& name, Scenario* scenario) {
  if (name.empty()) return;
  const auto b = sim::GlBackendFromName(name);
  if (!b) throw InputError("--gl: expected auto, egl or osmesa, got '" + name + "'");
  scenario->source.gl = *b;
}

std::optional<ObservationPath> ObservationPathFromName(const std::string& name) {
  if (name == "rendered") return ObservationPath::kRendered;
  if (name == "analytic") return ObservationPath::kAnalytic;
  return std::nullopt;
}

void OverrideObservationPath(const std::string& name, Scenario* scenario) {
  if (name.empty()) return;
  const std::optional<ObservationPath> path = ObservationPathFromName(name);
  if (!path) throw InputError("--observation: expected rendered or analytic, got '" + name + "'");
  scenario->observation.path = *path;
}

}  // namespace mocap::scenarios
