#pragma once
// The files `mocap run` writes frame by frame, so that an interrupted run closes them with the
// frames done: the tracker's markers (markers.csv, markers.c3d, markers.trc: every subject's
// and body's), the twin's (truth_markers.csv, truth_qpos.csv), every frame set's detections
// (blobs.bin), each figure's joints (joints.csv, joint_centres.csv; several subjects: in
// subjects/NAME/), the rigid bodies' poses (rigid_bodies.csv); and at the end the figure files
// (each subject's figure.bvh, one figure.glb with every figure), from the poses and marker
// positions kept meanwhile (a few hundred bytes a frame).

#include <cstdint>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "figure_io/gltf_writer.h"
#include "figure_io/joints_csv.h"
#include "ik/figure.h"
#include "ik/figure_solver.h"
#include "ik/subject.h"
#include "io/blob_file.h"
#include "io/c3d.h"
#include "io/markers_csv.h"
#include "io/rigid_bodies_csv.h"
#include "io/trc.h"
#include "recon/marker_tracker.h"
#include "recon/observations.h"
#include "recon/rig.h"
#include "recon/rigid_body_tracker.h"
#include "sim/humanoid_model.h"
#include "sim/twin.h"

namespace mocap::apps {

class RunFiles {
 public:
  // Opens every file in `out` (RuntimeFailure naming one that cannot be made). `subjects`: their
  // names (the marker files' labels are NAME:MARKER where there are several) and start marks
  // (several: subjects.yaml, io/subjects_file.h).
  RunFiles(const std::string& out, const sim::HumanoidModel& model,
           const std::vector<std::string>& subjects,
           const std::vector<std::optional<Eigen::Vector2d>>& start_marks, const recon::Rig& rig);

  void AddFrame(const sim::GroundTruthFrame& truth, const recon::TrackedFrame& tracked);
  void AddBlobs(const recon::ObservationFrame& detections, double timestamp_s);
  // Subject k's solved frame.
  void AddPose(int subject, int64_t frame_id, const ik::IkResult& result);
  // rigid_bodies.csv (scenarios with rigid bodies): per frame and body its state, the pivot's
  // place, the orientation, the fit's residual and the markers it was placed from; the bodies'
  // markers join the frame's in the marker files (as BODY:M1...), after the subject's.
  void AddBodies(const sim::GroundTruthFrame& truth, const std::vector<recon::BodyPose>& poses);
  // Closes the per-frame files; writes each measured subject's figure.bvh and subject.yaml (in
  // its folder) and figure.glb with every measured figure and every rigid body.
  void Finish(const std::vector<std::optional<ik::SubjectCalibration>>& subjects);
  // Where subject k's files go: the output folder for one subject, subjects/NAME/ of it for
  // several.
  const std::string& subject_dir(int k) const { return subjects_[k].dir; }

  // The figure's DOF layout (the same tree for every subject).
  const ik::Figure& figure() const { return figure_; }

 private:
  // A frame's markers into the marker files and figure.glb's tracks.
  void AppendMarkers(int64_t frame_id, const io::MarkerRecordingFrame& frame);

  std::string out_;
  double fps_;
  ik::Figure figure_;
  std::ofstream qpos_;
  io::MarkersCsvWriter truth_markers_;
  io::BlobFileWriter blobs_;
  io::MarkersCsvWriter markers_csv_;
  io::C3dWriter markers_c3d_;
  io::TrcWriter markers_trc_;
  struct SubjectFiles {
    std::string name, dir;
    figure_io::JointsCsvWriter joints;  // joints.csv, joint_centres.csv
    std::vector<ik::Pose> poses;  // by frame from the first tracked one; empty: not solved (the
                                  // figure files hold the previous pose there)
  };
  std::vector<SubjectFiles> subjects_;
  figure_io::MarkerTracks marker_tracks_;  // positions per frame, for figure.glb
  int64_t first_frame_id_ = -1;            // of the marker files
  std::vector<sim::RigidBodyModel> bodies_model_;
  std::optional<io::RigidBodiesCsvWriter> bodies_;  // rigid_bodies.csv, with bodies
  std::vector<figure_io::BodyTrack> body_tracks_;   // poses per frame, for figure.glb
  // With rigid bodies: the frame's subject markers, waiting for the bodies' (AddBodies).
  std::optional<std::pair<int64_t, io::MarkerRecordingFrame>> pending_;
};

// The marker set's labels, in order.
std::vector<std::string> MarkerLabels(const MarkerSet& set);
// Every marker of the twin's model: the marker set's labels (each subject's in turn, as
// NAME:MARKER where there are several), then each rigid body's BODY:M1...
std::vector<std::string> TwinMarkerLabels(const sim::HumanoidModel& model,
                                          const std::vector<std::string>& subjects);
// truth_qpos.csv: frame, time and every qpos entry of the twin.
void WriteQposHeader(int nq, std::ostream* out);
void WriteQposRow(const sim::GroundTruthFrame& t, std::ostream* out);
// The twin's markers in a frame as a recording's (truth_markers.csv: markers.csv's format,
// every marker measured by no camera).
io::MarkerRecordingFrame TruthFrame(const sim::GroundTruthFrame& t);

}  // namespace mocap::apps
