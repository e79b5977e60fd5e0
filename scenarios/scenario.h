#pragma once
// Scenario files (YAML): the rig, the subject, the motion, the sensor, and the thresholds a
// run must meet. Every key is documented in scenarios/README.md; unknown keys and bad values
// are InputErrors naming file, line and key.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "capture/analytic_observer.h"
#include "capture/frame_set_detector.h"
#include "capture/sim_source.h"
#include "core/yaml_util.h"
#include "ik/figure_solver.h"
#include "recon/marker_tracker.h"
#include "recon/rigid_body.h"
#include "sim/calibration_motion.h"
#include "sim/humanoid_model.h"
#include "sim/motion.h"
#include "sim/studio.h"

namespace mocap::scenarios {

// Joint angles: how the subject is measured and the figure solved.
struct IkSettings {
  ik::IkOptions options;         // refine: the least-squares refinement after the closed form
  double tpose_s = 0.75;         // start-pose time (from the first labeled frame) measured for the
                                 // subject's figure
  double range_of_motion_s = 0;  // after the start pose, this much of the capture is the
                                 // range-of-motion trial (functional hips and shoulders); 0: none
  std::string subject_file;      // a subject file to use instead (absolute, or relative to the
                                 // scenario's folder); empty: measure from the start pose
};

// A span of capture time, seconds from the start.
struct TimeSpan {
  double start_s = 0, duration_s = 0;
  bool Contains(double t) const { return t >= start_s && t < start_s + duration_s; }
};

// A camera that stops delivering: from start_s for duration_s (0: to the end).
struct CameraFailure {
  int camera = 0;
  TimeSpan span;
};

// A camera knocked out of its calibrated aim at start_s: turned by angle_deg about `axis`
// (its own frame: x right, y down, z forward), the calibration left as it was.
struct CameraBump {
  int camera = 0;
  double start_s = 0;
  double angle_deg = 1;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitY();
};

// Stressors applied to the detections (the image stays clean; see scenarios/README.md).
struct Stressors {
  double blob_dropout = 0;          // share of detected blobs lost, at random, every camera
  double ghost_blobs = 0;           // bright spots added per detected blob, at random places
  double centroid_noise_px = 0;     // Gaussian noise added to every blob's centre, px per axis
  std::vector<TimeSpan> blackouts;  // every camera sees nothing (lights out, the subject away)
  std::vector<CameraFailure> camera_failures;
  std::vector<CameraBump> camera_bumps;
  // Reflections: fixed bright spots in the world (on props) that every camera sees as blobs
  // where they project (not occluded: a shiny spot is bright from everywhere).
  std::vector<Eigen::Vector3d> reflections;
  // Frame sets lost on the way to the server (a network or a camera computer too busy): each
  // set starts a run of `dropped_frame_burst` lost sets with probability `dropped_frames`.
  // The tracker never sees them; they are not scored and are counted in metrics.json.
  double dropped_frames = 0;
  int dropped_frame_burst = 1;
  // Cameras that do not expose at the same instant: camera c's exposure is centred at
  // t + camera_time_offsets_us[c] + N(0, timing_jitter_us), in microseconds, while the frame
  // keeps the rig's time t. Each image point of a marker moves where the marker was then (the
  // marker's true velocity times the offset, projected; exact to its acceleration's term).
  double timing_jitter_us = 0;
  std::vector<double> camera_time_offsets_us;  // one per camera, or empty
  // The tracker's calibration off the truth, whatever its source: every camera's centre moved
  // (sigma per axis), turned (sigma per axis) and its focal length scaled (sigma); seeded.
  struct CalibrationError {
    double position_mm = 0, rotation_deg = 0, focal_percent = 0;
    bool any() const { return position_mm > 0 || rotation_deg > 0 || focal_percent > 0; }
  } calibration_error;
  // Soft tissue (the markers slide on the skin) is the twin's: source.twin.soft_tissue.
};

// How frames become image points: rendered and detected, or computed from the twin's state
// (capture/analytic_observer.h: no rendering, for long or many-camera scenarios).
enum class ObservationPath { kRendered, kAnalytic };
// "rendered" or "analytic"; nullopt for any other name.
std::optional<ObservationPath> ObservationPathFromName(const std::string& name);
struct ObservationSettings {
  ObservationPath path = ObservationPath::kRendered;
  capture::AnalyticObserverOptions
      analytic;  // exposure, PSF, levels and seed follow render/noise/seed
};

// Which calibration the tracker uses (the scorer always uses the truth).
struct CalibrationSettings {
  enum class Source { kWand, kTruth, kFile };
  Source source = Source::kWand;  // wand: the scenario's own wand session, calibrated first
  std::string file;               // source file: a calibration file (absolute or relative to
                                  // the scenario's folder)
  double lframe_s = 0.5;          // the wand session: L-frame, then the wand
  double wand_s = 10.0;
};

// A rigid body the twin films and the tracker follows: its definition (what the tracker is
// given: the layout, never where it goes) and its path in the twin.
struct ScenarioRigidBody {
  recon::RigidBodyDefinition definition;
  sim::RigidBodyPath path;
};

// One person in the volume, wearing the marker set and following its own motion: the scenario's
// `subject` and `motion`, or an entry of `subjects`.
struct ScenarioSubject {
  std::string name = "S1";  // in labels (S1:LKNE where several share the volume) and metrics
  double height_m = 1.70;
  sim::StartPlacement start;  // where it stands in the start pose, facing which way
  // Where the operator tells the tracker it will stand in the start pose (with several subjects):
  // its start by default; none: wherever it does, among the markers no other subject holds (a
  // subject that walks in later).
  std::optional<Eigen::Vector2d> mark;
  std::vector<sim::ClipSpec> motion;
};

struct Scenario {
  std::string file;  // where it was read from
  std::string name;
  uint64_t seed = 1;
  sim::RingRigOptions rig;  // the ring, or (camera_list, rig_from_file) its fps, spreads and
                            // camera count
  std::vector<sim::PlacedCamera> camera_list;      // rig.camera_list: cameras placed one by one
  std::optional<recon::Rig> rig_from_file;         // rig.calibration_file: a real rig's cameras
  std::string calibration_file_rig;                // ... that file
  sim::Subject subject = sim::Subject::kHumanoid;  // subject.kind: humanoid | calibration_tools
  std::string models_dir;                          // absolute or relative to the working directory
  std::string marker_set;                          // path of the marker-set file
  // The people in the volume (humanoid scenarios: one or more; the first is `subject`'s when the
  // scenario has no `subjects` list). Their humanoids follow one another in the model.
  std::vector<ScenarioSubject> subjects = {ScenarioSubject{}};
  std::vector<sim::Prop> props;                    // occluders in the volume
  std::vector<ScenarioRigidBody> rigid_bodies;     // also in source.twin.rigid_body_paths
  sim::CalibrationMotionSpec calibration_session;  // the tools' session (calibration_tools only)
  capture::SimSourceOptions source;      // twin mode, image formation, GL backend, exposure, seed
  capture::DetectionSettings detection;  // thresholds per camera from its background, or fixed
  ObservationSettings observation;
  CalibrationSettings calibration;  // humanoid scenarios: the tracker's calibration
  Stressors stressors;
  IkSettings ik;
  recon::TrackerOptions tracker;  // fps is the rig's
  std::map<std::string, double>
      thresholds;  // metric path ("timing.render_fps") -> minimum or maximum
};

// The subjects' names, in order.
std::vector<std::string> SubjectNames(const Scenario& scenario);

// A prop (`{name, shape: cylinder | box, position_m, size_m}`, scenarios/README.md's `props`):
// InputError naming the key when it is not one.
sim::Prop LoadProp(const YamlNode& node);

// Reads a scenario; paths inside it are relative to the scenario file's folder.
Scenario LoadScenario(const std::string& path);

// The analytic observation's seed, exposure, PSF, sensor levels and detection thresholds from
// the scenario's own (what the rendered path would film and detect with). LoadScenario calls it;
// call it again after changing those.
void DeriveAnalyticObservation(Scenario* scenario);

// A command line's `--gl NAME` (auto, egl, osmesa) over the scenario's GL backend; an empty name
// keeps it. Throws InputError naming the flag and the value.
void OverrideGlBackend(const std::string& name, Scenario* scenario);
// `--observation NAME` (rendered, analytic; empty: the scenario's); InputError otherwise.
void OverrideObservationPath(const std::string& name, Scenario* scenario);

// What a scenario films: its model (subject, marker set, props), its true rig, and its motion.
std::unique_ptr<sim::HumanoidModel> BuildModel(const Scenario& scenario);
recon::Rig MakeTrueRig(const Scenario& scenario);
// The rig as designed: the nominal lens and aim, without the cameras' deviations (the first
// guess a calibration starts from).
recon::Rig MakeNominalRig(const Scenario& scenario);
// Several subjects: InputError (naming them and when) where their motions bring them closer
// than their trunks allow (CheckSubjectsKeepApart).
std::unique_ptr<sim::Motion> MakeMotion(const Scenario& scenario, const sim::HumanoidModel& model);
void CheckSubjectsKeepApart(const Scenario& scenario, const sim::HumanoidModel& model,
                            const sim::Motion& motion);

}  // namespace mocap::scenarios
