#include "apps/run_files.h"

#include <filesystem>
#include <sstream>

#include "core/error.h"
#include "figure_io/bvh_writer.h"
#include "io/calibration_file.h"
#include "io/subjects_file.h"
#include "live/live_pipeline.h"

namespace mocap::apps {

std::vector<std::string> MarkerLabels(const MarkerSet& set) {
  std::vector<std::string> labels;
  for (const auto& m : set.markers) labels.push_back(m.name);
  return labels;
}

void WriteQposHeader(int nq, std::ostream* out) {
  *out << "frame,time_s";
  for (int i = 0; i < nq; ++i) *out << ",q" << i;
  *out << "\n";
}

void WriteQposRow(const sim::GroundTruthFrame& t, std::ostream* out) {
  *out << t.frame_id << "," << t.time_s;
  for (double q : t.qpos) *out << "," << q;
  *out << "\n";
}

std::vector<std::string> TwinMarkerLabels(const sim::HumanoidModel& model,
                                          const std::vector<std::string>& subjects) {
  MOCAP_CHECK(static_cast<int>(subjects.size()) >= model.num_subjects());
  std::vector<std::string> labels = io::SubjectMarkerLabels(
      model.markers(),
      std::vector<std::string>(subjects.begin(), subjects.begin() + model.num_subjects()));
  for (const sim::RigidBodyModel& b : model.rigid_bodies())
    for (size_t m = 0; m < b.markers.size(); ++m)
      labels.push_back(b.name + ":M" + std::to_string(m + 1));
  return labels;
}

io::MarkerRecordingFrame TruthFrame(const sim::GroundTruthFrame& t) {
  io::MarkerRecordingFrame frame;
  for (const Eigen::Vector3d& p : t.marker_world)
    frame.markers.push_back({p, io::MarkerSampleState::kMeasured, 0, {}, 0});
  return frame;
}

RunFiles::RunFiles(const std::string& out, const sim::HumanoidModel& model,
                   const std::vector<std::string>& subjects,
                   const std::vector<std::optional<Eigen::Vector2d>>& start_marks,
                   const recon::Rig& rig)
    : out_(out),
      fps_(rig.fps),
      figure_(ik::Figure::Reference(model.markers())),
      qpos_(out + "/truth_qpos.csv"),
      truth_markers_(out + "/truth_markers.csv", TwinMarkerLabels(model, subjects), false),
      blobs_(out + "/blobs.bin", static_cast<int>(rig.cameras.size())),
      markers_csv_(out + "/markers.csv", TwinMarkerLabels(model, subjects)),
      markers_c3d_(out + "/markers.c3d", rig.fps, TwinMarkerLabels(model, subjects)),
      markers_trc_(out + "/markers.trc", rig.fps, TwinMarkerLabels(model, subjects)),
      marker_tracks_{TwinMarkerLabels(model, subjects), {}},
      bodies_model_(model.rigid_bodies()) {
  if (!qpos_) throw RuntimeFailure(out + "/truth_qpos.csv: cannot write");
  if (model.num_subjects() > 1) {
    // Who stood where: what a replay of the blobs (`mocap live --subjects`) labels them by.
    std::vector<io::SubjectMark> marks;
    for (int k = 0; k < model.num_subjects(); ++k)
      marks.push_back({subjects.at(k), start_marks.at(k)});
    io::WriteSubjects(marks, out + "/subjects.yaml");
  }
  subjects_.reserve(static_cast<size_t>(model.num_subjects()));
  for (int k = 0; k < model.num_subjects(); ++k) {
    const std::string name = model.num_subjects() > 1 ? subjects.at(k) : "";
    const std::string dir = io::SubjectDir(out, name);
    std::filesystem::create_directories(dir);
    subjects_.push_back(
        {name,
         dir,
         figure_io::JointsCsvWriter(dir + "/joints.csv", dir + "/joint_centres.csv", figure_),
         {}});
  }
  qpos_.precision(10);
  WriteQposHeader(model.model()->nq, &qpos_);
  if (bodies_model_.empty()) return;
  std::vector<std::string> names;
  for (const sim::RigidBodyModel& b : bodies_model_) {
    names.push_back(b.name);
    body_tracks_.push_back({b.name, b.markers, {}});
  }
  bodies_.emplace(out + "/rigid_bodies.csv", names);
}

void RunFiles::AddBodies(const sim::GroundTruthFrame& t,
                         const std::vector<recon::BodyPose>& poses) {
  bodies_->Append(t.frame_id, t.time_s, poses);
  for (size_t b = 0; b < poses.size() && b < body_tracks_.size(); ++b) {
    const recon::BodyPose& p = poses[b];
    body_tracks_[b].frames.push_back(
        {p.world_from_body.translation, p.world_from_body.rotation, recon::PlacesBody(p.state)});
  }
  if (!pending_ || pending_->first != t.frame_id) return;
  // Each body's markers as the subject's are recorded: measured where seen, filled where the
  // body was placed without them, missing where it was not placed.
  io::MarkerRecordingFrame& frame = pending_->second;
  for (size_t b = 0; b < poses.size(); ++b) {
    const recon::BodyPose& p = poses[b];
    const bool placed = recon::PlacesBody(p.state);
    for (size_t m = 0; m < bodies_model_[b].markers.size(); ++m) {
      io::MarkerSample s;
      if (placed && m < p.marker_points.size() && p.marker_points[m]) {
        s.state = io::MarkerSampleState::kMeasured;
        s.position_m = *p.marker_points[m];
      } else if (placed) {
        s.state = io::MarkerSampleState::kFilled;
        s.position_m = p.world_from_body * bodies_model_[b].markers[m];
      }
      frame.markers.push_back(s);
    }
  }
  AppendMarkers(pending_->first, frame);
  pending_.reset();
}

void RunFiles::AddFrame(const sim::GroundTruthFrame& t, const recon::TrackedFrame& tracked) {
  // Whole rows only, written together: an interrupted run leaves no partial line.
  io::MarkerRecordingFrame frame = live::ToRecordingFrame(tracked);
  truth_markers_.Append(tracked.frame_id, TruthFrame(t));
  if (first_frame_id_ < 0) first_frame_id_ = tracked.frame_id;
  if (bodies_model_.empty()) {
    AppendMarkers(tracked.frame_id, frame);
  } else {
    pending_.emplace(tracked.frame_id, std::move(frame));  // the bodies' markers follow (AddBodies)
  }
  std::ostringstream q;
  q.precision(10);
  WriteQposRow(t, &q);
  qpos_ << q.str();
}

void RunFiles::AppendMarkers(int64_t frame_id, const io::MarkerRecordingFrame& frame) {
  markers_csv_.Append(frame_id, frame);
  markers_c3d_.Append(frame_id, frame);
  markers_trc_.Append(frame_id, frame);
  // Ids skipped (external cameras) are frames of missing markers, as in the marker files.
  marker_tracks_.frames.resize(static_cast<size_t>(frame_id - first_frame_id_),
                               std::vector<figure_io::MarkerSample>(marker_tracks_.names.size()));
  std::vector<figure_io::MarkerSample>& row = marker_tracks_.frames.emplace_back();
  for (const io::MarkerSample& m : frame.markers)
    row.push_back({m.position_m, m.state != io::MarkerSampleState::kMissing});
}

void RunFiles::AddBlobs(const recon::ObservationFrame& detections, double timestamp_s) {
  blobs_.Write(detections, timestamp_s);
}

void RunFiles::AddPose(int subject, int64_t frame_id, const ik::IkResult& result) {
  SubjectFiles& files = subjects_.at(static_cast<size_t>(subject));
  const size_t index = static_cast<size_t>(frame_id - first_frame_id_);
  if (files.poses.size() <= index) files.poses.resize(index + 1);
  files.poses[index] = result.pose;
  files.joints.Append(frame_id, result);
}

void RunFiles::Finish(const std::vector<std::optional<ik::SubjectCalibration>>& subjects) {
  markers_csv_.Close();
  markers_c3d_.Close();
  markers_trc_.Close();
  truth_markers_.Close();
  blobs_.Close();
  if (bodies_) bodies_->Close();
  std::vector<figure_io::FigureMotion> figures;
  for (size_t k = 0; k < subjects_.size() && k < subjects.size(); ++k) {
    SubjectFiles& files = subjects_[k];
    if (!subjects[k]) continue;
    ik::SaveSubject(*subjects[k], files.dir + "/subject.yaml");
    if (files.poses.empty()) continue;
    files.poses.resize(marker_tracks_.frames.size());
    figure_io::WriteBvh(files.dir + "/figure.bvh", subjects[k]->figure, files.poses, fps_);
    figures.push_back({files.name, subjects[k]->figure, std::move(files.poses)});
  }
  for (figure_io::BodyTrack& b : body_tracks_) b.frames.resize(marker_tracks_.frames.size());
  if (!figures.empty())
    figure_io::WriteGlb(out_ + "/figure.glb", figures, fps_, marker_tracks_, body_tracks_);
}

}  // namespace mocap::apps
