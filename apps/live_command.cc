#include "apps/live_command.h"

// The C API only: OpenMPI's deprecated C++ bindings would need their own library.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "apps/live_commands.h"
#include "apps/view_command.h"
#include "capture/aravis_source.h"
#include "capture/frame_file.h"
#include "capture/frame_set_detector.h"
#include "capture/live_rig.h"
#include "core/error.h"
#include "core/quantile_sketch.h"
#include "figure_io/joints_csv.h"
#include "io/blob_file.h"
#include "io/c3d.h"
#include "io/calibration_file.h"
#include "io/markers_csv.h"
#include "io/rigid_bodies_csv.h"
#include "io/rigid_body_file.h"
#include "io/subjects_file.h"
#include "live/blob_sets.h"
#include "live/camera_node.h"
#include "live/controller_node.h"
#include "live/live_pipeline.h"
#include "scenarios/run_metrics.h"
#include "sim/humanoid_model.h"
#include "stream/osc_control.h"
#include "stream/osc_stream.h"
#include "view/live_feed.h"

namespace mocap::apps {
namespace {

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

using live::BlobReplaySource;
using live::BlobSet;
using live::BlobSetSource;
using live::DetectingSource;
using live::IsFrameRecording;
using live::kTagEnd;
using live::kTagJoints;
using live::MpiBlobSource;

stream::OscStreamOptions ParseOsc(const std::string& text) {
  stream::OscStreamOptions o;
  const size_t colon = text.rfind(':');
  if (colon == std::string::npos)
    throw InputError("--osc: '" + text + "' is not HOST:PORT (or off)");
  o.host = text.substr(0, colon);
  try {
    size_t used = 0;
    o.port = std::stoi(text.substr(colon + 1), &used);
    if (used != text.size() - colon - 1) throw std::invalid_argument("");
  } catch (const std::exception&) {
    throw InputError("--osc: '" + text.substr(colon + 1) + "' is not a port number");
  }
  const std::string problem = o.Validate();
  if (!problem.empty()) throw InputError("--osc: " + problem);
  return o;
}

// Median and 99th percentile of a stage's per-frame times (ranks rounded from q (n - 1); the
// sketch's values are within its relative accuracy of the exact ones, in memory that does not
// grow with the session).
nlohmann::json Spread(const QuantileSketch& times) {
  if (times.count() == 0) return {{"median_ms", nullptr}, {"p99_ms", nullptr}};
  const auto at = [&times](double q) {
    return times.ValueAtRank(
        static_cast<int64_t>(q * static_cast<double>(times.count() - 1) + 0.5));
  };
  return {{"median_ms", at(0.5)}, {"p99_ms", at(0.99)}};
}

struct Setup {
  recon::Rig calibration;
  MarkerSet markers;
  std::vector<Eigen::Vector3d> start_pose;
  live::LivePipelineOptions options;
  int vmc_subject = 0;  // the subject VMC and /mocap/v1/joints carry
};

Setup Prepare(const LiveArgs& a) {
  if (a.calib.empty()) throw InputError("--calib: the rig's calibration file is needed");
  Setup s;
  s.calibration = io::ReadCalibration(a.calib);
  s.markers = MarkerSet::Load(a.marker_set);
  s.start_pose = sim::StartPoseMarkerTemplate(a.models_dir, s.markers);
  if (!a.subject.empty()) s.options.subject = ik::LoadSubject(a.subject, s.markers);
  if (!a.bodies.empty()) s.options.rigid_bodies = io::ReadRigidBodies(a.bodies);
  if (!a.subjects.empty()) {
    s.options.subjects = io::ReadSubjects(a.subjects);
    if (s.options.subjects.size() == 1)
      throw InputError(a.subjects + ": one subject needs no subjects file");
  }
  if (!a.vmc_subject.empty()) {
    const auto& subjects = s.options.subjects;
    const auto it = std::find_if(subjects.begin(), subjects.end(),
                                 [&](const io::SubjectMark& m) { return m.name == a.vmc_subject; });
    if (it == subjects.end()) {
      std::string known;
      for (const io::SubjectMark& m : subjects) known += (known.empty() ? "" : ", ") + m.name;
      throw InputError("--vmc-subject: no subject '" + a.vmc_subject + "'" +
                       (subjects.empty() ? std::string(" (give the subjects with --subjects)")
                                         : " (the subjects: " + known + ")"));
    }
    s.vmc_subject = static_cast<int>(it - subjects.begin());
  }
  return s;
}

view::LiveFeedOptions WebFeedOptions(const LiveArgs& a) {
  view::LiveFeedOptions o;
  o.server.host = a.web_host;
  o.server.port = a.web_port;
  o.server.page_dir = view::InstalledPageDir();
  if (const std::string w = NonLoopbackWarning(a.web_host); !w.empty())
    std::fprintf(stderr, "mocap live: warning: %s\n", w.c_str());
  return o;
}

// A replay shown from its first frame: it starts once a page is connected (or the wait is over).
void WaitForViewer(const view::LiveFeed& web, const LiveArgs& a, const std::atomic<bool>* stop) {
  if (a.replay.empty() || a.web_wait_s <= 0) return;
  std::fprintf(stderr, "mocap live: waiting up to %.0f s for the viewer to connect\n",
               a.web_wait_s);
  const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(a.web_wait_s));
  while (web.clients() == 0 && Clock::now() < until && !(stop && stop->load()))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  if (web.clients() == 0)
    std::fprintf(stderr, "mocap live: no viewer connected; replaying anyway\n");
}

// The latest frame's stage times (ms), as the status line shows them.
struct LatestTimes {
  double detect, recon, ik, stream, latency;
};

// A frame for the viewer's page: the markers as recorded, the figure's joint centres, each
// camera's blobs, and the rig's standing.
view::LiveUpdate WebUpdate(const BlobSet& set, const io::MarkerRecordingFrame& markers,
                           const live::LiveResult& r, const live::LivePipeline& pipeline,
                           const BlobSetSource& source, const LatestTimes& t, int64_t frames,
                           int64_t ids_skipped, bool recording) {
  view::LiveUpdate u;
  u.frame_id = set.blobs.frame_id;
  u.timestamp_s = set.timestamp_s;
  u.markers = markers;
  if (r.figure) u.joint_centres = r.figure->placed.joint_centre;
  for (const auto& camera : set.blobs.cameras) {
    std::vector<Eigen::Vector2d>& points = u.blobs.emplace_back();
    for (const recon::ImagePoint& p : camera) points.push_back(p.pixel);
  }
  const std::vector<bool> connected = source.Connected();
  const auto& states = pipeline.camera_states();
  nlohmann::json cameras = nlohmann::json::array();
  for (size_t c = 0; c < set.blobs.cameras.size(); ++c) {
    cameras.push_back(
        {{"lost", c < connected.size() && !connected[c]},
         {"calibration",
          c < states.size() ? recon::CameraCalibrationName(states[c].state) : "in_calibration"}});
  }
  u.status = {{"frames", frames},
              {"framesLost", ids_skipped},
              {"recording", recording},
              {"subjectMeasured", pipeline.subject().has_value()},
              {"health", source.Health()},
              {"cameras", cameras},
              {"stagesMs",
               {{"detect", t.detect},
                {"recon", t.recon},
                {"ik", t.ik},
                {"stream", t.stream},
                {"latency", t.latency}}}};
  return u;
}

// The viewer's feed, its address printed (a replay then waits for a page, when asked).
void OpenWebFeed(const LiveArgs& a, const recon::Rig& calibration,
                 const std::vector<std::string>& labels, const std::atomic<bool>* stop,
                 std::optional<view::LiveFeed>* web) {
  web->emplace(WebFeedOptions(a), calibration, labels);
  std::printf("mocap live: the viewer at %s\n", (*web)->url().c_str());
  std::fflush(stdout);
  WaitForViewer(**web, a, stop);
}

// A replay paced by the recording's clock, as the cameras gave it: the set waits for its time
// after the first set's (which sets `zero`).
void PaceReplay(bool first, Clock::time_point* zero, BlobSet* set) {
  const auto at =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(set->timestamp_s));
  if (first) *zero = Clock::now() - at;
  std::this_thread::sleep_until(*zero + at);
  set->first_arrival_s = set->complete_s = live::SteadyNowS();
}

// Every frame's stage times (ms), for live_metrics.json.
struct StageTimes {
  QuantileSketch detect, recon, ik, stream, latency, pipeline;
  void Add(const LatestTimes& t, bool solved, double pipeline_ms) {
    detect.Add(t.detect);
    recon.Add(t.recon);
    if (solved) ik.Add(t.ik);
    stream.Add(t.stream);
    latency.Add(t.latency);
    pipeline.Add(pipeline_ms);
  }
  nlohmann::json Json() const {
    return {{"detect", Spread(detect)},   {"recon", Spread(recon)},
            {"ik", Spread(ik)},           {"stream", Spread(stream)},
            {"latency", Spread(latency)}, {"pipeline", Spread(pipeline)}};
  }
};

// The frame as the OSC stream sends it.
// `vmc_subject`: the subject whose figure VMC and /mocap/v1/joints carry.
stream::StreamFrame ToStreamFrame(const BlobSet& set, const live::LiveResult& r,
                                  const std::vector<std::string>& labels,
                                  const std::vector<std::string>& body_names,
                                  const std::vector<io::SubjectMark>& subjects, int vmc_subject) {
  stream::StreamFrame sf;
  sf.frame_id = set.blobs.frame_id;
  sf.timestamp_s = set.timestamp_s;
  if (const auto& figure = r.figures.at(static_cast<size_t>(vmc_subject))) sf.pose = figure->pose;
  for (size_t k = 0; k < subjects.size() && k < r.figures.size(); ++k) {
    sf.subjects.push_back({subjects[k].name, r.figures[k]
                                                 ? std::optional<ik::Pose>(r.figures[k]->pose)
                                                 : std::nullopt});
  }
  for (size_t k = 0; k < r.tracked.markers.size(); ++k) {
    const recon::TrackedMarker& m = r.tracked.markers[k];
    stream::StreamMarker sm;
    sm.name = labels[k];
    sm.position = m.position;
    sm.state = m.state == recon::MarkerState::kMeasured ? stream::StreamMarkerState::kMeasured
               : m.state == recon::MarkerState::kFilled ? stream::StreamMarkerState::kFilled
                                                        : stream::StreamMarkerState::kMissing;
    sf.markers.push_back(sm);
  }
  for (size_t b = 0; b < r.bodies.size(); ++b) {
    const recon::BodyPose& p = r.bodies[b];
    stream::StreamBody body;
    body.name = body_names[b];
    body.position = p.pivot;
    body.rotation = p.world_from_body.rotation;
    body.residual_mm = p.residual_mm;
    body.state = p.state == recon::BodyState::kTracked     ? stream::StreamBodyState::kTracked
                 : p.state == recon::BodyState::kPredicted ? stream::StreamBodyState::kPredicted
                 : p.state == recon::BodyState::kLost      ? stream::StreamBodyState::kLost
                                                           : stream::StreamBodyState::kAmbiguous;
    sf.bodies.push_back(body);
  }
  return sf;
}

// The controller rank's message: frame id, the 34 DOF, the IK residual (mm).
void SendToController(int64_t frame_id, const ik::IkResult& figure, const ik::Figure& reference,
                      int controller_rank) {
  std::vector<double> msg{static_cast<double>(frame_id)};
  for (double v : figure.pose.Dofs(reference)) msg.push_back(v);
  msg.push_back(figure.marker_rms_m * 1000);
  MPI_Send(msg.data(), static_cast<int>(msg.size()), MPI_DOUBLE, controller_rank, kTagJoints,
           MPI_COMM_WORLD);
}

// The command port's commands: record on or off, stream destinations added or removed.
void ApplyCommands(const std::vector<stream::ControlCommand>& commands, stream::OscStream* osc,
                   bool* recording_blobs) {
  for (const stream::ControlCommand& c : commands) {
    if (c.kind == stream::ControlCommand::Kind::kRecord) *recording_blobs = c.record;
    if (osc && c.kind == stream::ControlCommand::Kind::kSubscribe)
      osc->AddDestination(c.host, c.port);
    if (osc && c.kind == stream::ControlCommand::Kind::kUnsubscribe)
      osc->RemoveDestination(c.host, c.port);
  }
}

// The session's summary on stdout: frames, each stage's median and p99, the cameras, the
// thresholds each camera's detector chose (they follow its background).
void PrintSummary(const nlohmann::json& m, const BlobSetSource& source, const std::string& out) {
  std::printf("%-22s %lld (%.1f per second), %lld frame ids skipped\n", "frames",
              static_cast<long long>(m["frames"].get<int64_t>()), m["fps"].get<double>(),
              static_cast<long long>(m["frame_ids_skipped"].get<int64_t>()));
  std::printf("%-22s %10s %10s\n", "stage (ms)", "median", "p99");
  for (const char* stage : {"detect", "recon", "ik", "stream", "pipeline", "latency"}) {
    const nlohmann::json& st = m["stages"][stage];
    if (st["median_ms"].is_null()) continue;
    std::printf("%-22s %10.3f %10.3f\n", stage, st["median_ms"].get<double>(),
                st["p99_ms"].get<double>());
  }
  if (!source.Health().empty()) std::printf("%-22s %s\n", "cameras", source.Health().c_str());
  if (const nlohmann::json sm = source.Metrics(); sm.contains("detection")) {
    std::string chosen;
    for (const nlohmann::json& c : sm["detection"]["cameras"]) {
      if (c.contains("seed_threshold")) {
        chosen += (chosen.empty() ? "" : ", ") + std::to_string(c["seed_threshold"].get<int>()) +
                  "/" + std::to_string(c["grow_threshold"].get<int>());
      }
    }
    if (!chosen.empty()) std::printf("%-22s %s\n", "seed/grow per camera", chosen.c_str());
  }
  std::printf("%-22s %s\n", "output", out.c_str());
}

// Whether each subject was measured, and why not (live_metrics.json).
void PutSubjects(const live::LivePipeline& pipeline, const std::vector<io::SubjectMark>& subjects,
                 nlohmann::json* m) {
  (*m)["subject_measured"] = pipeline.subject().has_value();
  if (!pipeline.subject_error().empty()) (*m)["subject_error"] = pipeline.subject_error();
  for (size_t k = 0; k < subjects.size(); ++k) {
    nlohmann::json& sj = (*m)["subjects"][subjects[k].name];
    sj["measured"] = pipeline.subject(static_cast<int>(k)).has_value();
    if (!pipeline.subject_error(static_cast<int>(k)).empty())
      sj["error"] = pipeline.subject_error(static_cast<int>(k));
  }
}

// Each subject's joints: joints.csv in `out`, or subjects/NAME/joints.csv for several.
std::vector<figure_io::JointsCsvWriter> JointsWriters(const std::string& out,
                                                      const std::vector<io::SubjectMark>& subjects,
                                                      const live::LivePipeline& pipeline) {
  std::vector<figure_io::JointsCsvWriter> joints;
  joints.reserve(static_cast<size_t>(pipeline.num_subjects()));
  for (int k = 0; k < pipeline.num_subjects(); ++k) {
    const std::string dir = io::SubjectDir(out, subjects.empty() ? "" : subjects[k].name);
    std::filesystem::create_directories(dir);
    joints.emplace_back(dir + "/joints.csv", dir + "/joint_centres.csv", pipeline.reference());
  }
  return joints;
}

// What a session handled: frame sets, ids never handed on, and its wall time.
struct SessionCounts {
  int64_t frames = 0, ids_skipped = 0;
  double seconds = 0;
};

// live_metrics.json: the session's counts and stage times, the source's, each subject's, and
// those of the stream, the command port and the viewer where they ran (null: not running).
nlohmann::json SessionMetrics(const SessionCounts& counts, const StageTimes& times,
                              const BlobSetSource& source, const live::LivePipeline& pipeline,
                              const std::vector<io::SubjectMark>& subjects,
                              const stream::OscStream* osc, const stream::OscControl* control,
                              const view::LiveFeed* web) {
  nlohmann::json m;
  m["frames"] = counts.frames;
  m["frame_ids_skipped"] = counts.ids_skipped;
  m["seconds"] = counts.seconds;
  m["fps"] = counts.seconds > 0 ? counts.frames / counts.seconds : 0;
  m["stages"] = times.Json();
  m["source"] = source.Metrics();
  PutSubjects(pipeline, subjects, &m);
  if (osc)
    m["stream"] = {{"bundles_sent", osc->bundles_sent()}, {"send_failures", osc->send_failures()}};
  if (control)
    m["control"] = {{"accepted", control->stats().accepted},
                    {"rejected", control->stats().rejected}};
  if (web)
    m["web"] = {{"updates_sent", web->updates_sent()},
                {"messages_refused", web->messages_refused()}};
  return m;
}

// Every subject's marker labels (past the first subject's, prefixed: io/subjects_file.h).
std::vector<std::string> SessionMarkerLabels(const Setup& setup) {
  std::vector<std::string> names;
  for (const io::SubjectMark& m : setup.options.subjects) names.push_back(m.name);
  return io::SubjectMarkerLabels(setup.markers, names);
}

// The terminal's status line, rewritten in place.
void ShowProgress(int64_t frame_id, double fps, const LatestTimes& latest,
                  const BlobSetSource& source) {
  std::fprintf(stderr,
               "\rframe %lld  %.1f fps  detect %.2f  recon %.2f  ik %.3f  stream %.3f  latency "
               "%.2f ms  %s   ",
               static_cast<long long>(frame_id), fps, latest.detect, latest.recon, latest.ik,
               latest.stream, latest.latency, source.Health().c_str());
}

// What a session writes as it goes, in `out`: markers.csv, markers.c3d, rigid_bodies.csv (with
// bodies), each subject's joints, the calibration beside them (`mocap view` draws the cameras
// from it), and blobs.bin from the first frame set recorded.
class SessionRecordings {
 public:
  SessionRecordings(const std::string& out, const Setup& setup,
                    const std::vector<std::string>& labels,
                    const std::vector<std::string>& body_names, const live::LivePipeline& pipeline)
      : out_(out),
        cameras_(static_cast<int>(setup.calibration.cameras.size())),
        markers_csv_(out + "/markers.csv", labels),
        markers_c3d_(out + "/markers.c3d", setup.calibration.fps, labels),
        joints_(JointsWriters(out, setup.options.subjects, pipeline)) {
    if (!body_names.empty()) bodies_csv_.emplace(out + "/rigid_bodies.csv", body_names);
    io::WriteCalibration(setup.calibration, out + "/calibration.yaml");
  }
  // The set's blobs as they came (before they are processed).
  void RecordBlobs(const BlobSet& set) {
    if (!blobs_) blobs_ = std::make_unique<io::BlobFileWriter>(out_ + "/blobs.bin", cameras_);
    blobs_->Write(set.blobs, set.timestamp_s);
  }
  // What the pipeline made of the set: its markers (`rec`), bodies and figures.
  void Append(const BlobSet& set, const io::MarkerRecordingFrame& rec, const live::LiveResult& r) {
    markers_csv_.Append(set.blobs.frame_id, rec);
    markers_c3d_.Append(set.blobs.frame_id, rec);
    if (bodies_csv_) bodies_csv_->Append(set.blobs.frame_id, set.timestamp_s, r.bodies);
    for (size_t k = 0; k < r.figures.size(); ++k) {
      if (r.figures[k]) joints_[k].Append(set.blobs.frame_id, *r.figures[k]);
    }
  }
  void Close() {
    markers_csv_.Close();
    if (blobs_) blobs_->Close();
    markers_c3d_.Close();
    if (bodies_csv_) bodies_csv_->Close();
  }

 private:
  std::string out_;
  int cameras_;
  io::MarkersCsvWriter markers_csv_;
  io::C3dWriter markers_c3d_;
  std::vector<figure_io::JointsCsvWriter> joints_;
  std::optional<io::RigidBodiesCsvWriter> bodies_csv_;
  std::unique_ptr<io::BlobFileWriter> blobs_;
};

// Rank 0 or the single process: reconstruct, solve, stream, record, show.
int Serve(BlobSetSource* source, const Setup& setup, const LiveArgs& a,
          const std::atomic<bool>* stop, int controller_rank) {
  live::LivePipeline pipeline(setup.calibration, setup.markers, setup.start_pose, setup.options);
  std::optional<stream::OscStream> osc;
  if (a.osc != "off") osc.emplace(pipeline.reference(), ParseOsc(a.osc));
  std::optional<stream::OscControl> control;
  if (a.control_port > 0) {
    stream::OscControlOptions co;
    co.port = a.control_port;
    control.emplace(co);
  }
  std::filesystem::create_directories(a.out);
  const std::vector<io::SubjectMark>& subjects = setup.options.subjects;
  const std::vector<std::string> labels = SessionMarkerLabels(setup);
  std::vector<std::string> body_names;
  for (const recon::RigidBodyDefinition& b : setup.options.rigid_bodies)
    body_names.push_back(b.name);
  SessionRecordings recordings(a.out, setup, labels, body_names, pipeline);
  bool recording_blobs = a.record_blobs;
  std::optional<view::LiveFeed> web;
  if (a.web_port >= 0) OpenWebFeed(a, setup.calibration, labels, stop, &web);
  const int cameras = static_cast<int>(setup.calibration.cameras.size());

  StageTimes times;
  const bool tty = isatty(STDERR_FILENO);
  const auto t0 = Clock::now();
  double last_shown = 0;
  int64_t frames = 0, last_id = 0, ids_skipped = 0;
  Clock::time_point replay_zero;
  while (!(stop && stop->load()) && (a.max_frames <= 0 || frames < a.max_frames)) {
    std::optional<BlobSet> set = source->Next();
    if (!set) break;
    if (a.realtime && !a.replay.empty()) PaceReplay(frames == 0, &replay_zero, &*set);
    if (static_cast<int>(set->blobs.cameras.size()) != cameras) set->blobs.cameras.resize(cameras);
    // Frame ids never handed on (sets dropped as incomplete, or lost whole on the way).
    if (frames > 0 && set->blobs.frame_id > last_id + 1)
      ids_skipped += set->blobs.frame_id - last_id - 1;
    last_id = set->blobs.frame_id;
    if (recording_blobs) recordings.RecordBlobs(*set);
    const live::LiveResult r = pipeline.Process(set->blobs);
    const auto s0 = Clock::now();
    if (osc) osc->Send(ToStreamFrame(*set, r, labels, body_names, subjects, setup.vmc_subject));
    const double sent = live::SteadyNowS();
    const LatestTimes latest{set->detect_ms, r.recon_ms + r.bodies_ms, r.figure ? r.ik_ms : 0.0,
                             MsSince(s0), (sent - set->first_arrival_s) * 1000};
    times.Add(latest, r.figure.has_value(), (sent - set->complete_s) * 1000);
    // Recordings after the stream: they are not on the latency path.
    const io::MarkerRecordingFrame rec = live::ToRecordingFrame(r.tracked);
    recordings.Append(*set, rec, r);
    if (r.figure && controller_rank > 0)
      SendToController(set->blobs.frame_id, *r.figure, pipeline.reference(), controller_rank);
    if (web) {
      if (web->Due()) {
        web->Publish(WebUpdate(*set, rec, r, pipeline, *source, latest, frames, ids_skipped,
                               recording_blobs));
      }
      if (const std::optional<bool> record = web->TakeRecordRequest()) recording_blobs = *record;
    }
    if (control) ApplyCommands(control->Poll(0), osc ? &*osc : nullptr, &recording_blobs);
    ++frames;
    const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
    if (tty && elapsed - last_shown > 0.5) {
      last_shown = elapsed;
      ShowProgress(set->blobs.frame_id, frames / elapsed, latest, *source);
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  if (controller_rank > 0)
    MPI_Send(nullptr, 0, MPI_DOUBLE, controller_rank, kTagEnd, MPI_COMM_WORLD);
  recordings.Close();
  const SessionCounts counts{frames, ids_skipped,
                             std::chrono::duration<double>(Clock::now() - t0).count()};
  const nlohmann::json m =
      SessionMetrics(counts, times, *source, pipeline, subjects, osc ? &*osc : nullptr,
                     control ? &*control : nullptr, web ? &*web : nullptr);
  std::ofstream(a.out + "/live_metrics.json") << m.dump(2) << "\n";
  PrintSummary(m, *source, a.out);
  return 0;
}

int LiveMpi(const LiveArgs& a, const std::atomic<bool>* stop) {
  MPI_Init(nullptr, nullptr);
  int rank = 0, size = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  int status = 0;
  // Every rank reads the same inputs: a problem with them is told once, by rank 0.
  std::optional<Setup> setup;
  int cameras = 0, controller = -1;
  try {
    setup = Prepare(a);
    cameras = static_cast<int>(setup->calibration.cameras.size());
    if (size != cameras + 1 && size != cameras + 2) {
      throw InputError("--mpi: " + std::to_string(size) + " ranks; the rig's " +
                       std::to_string(cameras) + " cameras need " + std::to_string(cameras + 1) +
                       " (a server and a rank per camera), or " + std::to_string(cameras + 2) +
                       " with a figure controller");
    }
    if (a.rig.empty() == a.replay.empty()) throw InputError("give one of --rig and --replay");
    if (size == cameras + 2) controller = cameras + 1;
  } catch (const std::exception& e) {
    if (rank == 0) std::fprintf(stderr, "mocap live: %s\n", e.what());
    // An abort kills every rank at once: the others give rank 0 the time to tell the problem
    // first (a camera rank quicker to abort lost the message). Camera ranks started as
    // mocap-camera take part in no collective here, so none could order them.
    if (rank != 0) std::this_thread::sleep_for(std::chrono::seconds(2));
    MPI_Abort(MPI_COMM_WORLD, dynamic_cast<const InputError*>(&e) ? 2 : 1);
  }
  // A rank's own problem (its camera, a packet it got) is told by that rank.
  try {
    if (rank == 0) {
      const double give_up_s = a.rig.empty() ? 0 : capture::LoadLiveRig(a.rig).lost_after_s;
      MpiBlobSource source(cameras, give_up_s, stop);
      status = Serve(&source, *setup, a, stop, controller);
    } else if (rank <= cameras) {
      live::RunCameraNode({rank - 1, cameras, a.rig, a.replay, a.max_frames}, stop);
    } else {
      live::RunControllerNode(setup->markers, a.out);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mocap live: rank %d: %s\n", rank, e.what());
    MPI_Abort(MPI_COMM_WORLD, dynamic_cast<const InputError*>(&e) ? 2 : 1);
  }
  MPI_Finalize();
  return status;
}

}  // namespace

int Live(const LiveArgs& a, const std::atomic<bool>* stop) {
  if (a.out.empty()) throw InputError("--out: a folder for the recordings is needed");
  if (a.mpi) return LiveMpi(a, stop);
  if (a.rig.empty() == a.replay.empty())
    throw InputError("give one of --rig (cameras) and --replay (a recording)");
  const Setup setup = Prepare(a);
  const int cameras = static_cast<int>(setup.calibration.cameras.size());
  if (!a.replay.empty() && !IsFrameRecording(a.replay)) {
    BlobReplaySource source(a.replay);
    if (source.num_cameras() != cameras) {
      throw InputError(a.replay + ": " + std::to_string(source.num_cameras()) + " cameras, " +
                       a.calib + " has " + std::to_string(cameras));
    }
    return Serve(&source, setup, a, stop, -1);
  }
  std::unique_ptr<capture::FrameSource> frames;
  capture::AravisSource* aravis = nullptr;
  if (!a.replay.empty()) {
    frames = std::make_unique<capture::FileSource>(a.replay);
    if (frames->num_cameras() != cameras) {
      throw InputError(a.replay + ": " + std::to_string(frames->num_cameras()) + " cameras, " +
                       a.calib + " has " + std::to_string(cameras));
    }
  } else {
    auto cams = OpenCameras(a.rig, setup.calibration, a.max_frames, stop);
    aravis = cams.get();
    frames = std::move(cams);
  }
  DetectingSource source(frames.get(), aravis, cameras);
  return Serve(&source, setup, a, stop, -1);
}

}  // namespace mocap::apps
