#pragma once
// The files `mocap run` writes frame by frame, so that an interrupted run closes them with the
// frames done: the tracker's markers (markers.csv, markers.c3d, markers.trc), the twin's
// (truth_markers.csv, truth_qpos.csv), every frame set's detections (blobs.bin), the figure's
// joints (joints.csv, joint_centres.csv), the rigid bodies' poses (rigid_bodies.csv); and at the end the figure files (figure.bvh,
// figure.glb), from the poses and marker positions kept meanwhile (a few hundred bytes a frame).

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
#include "recon/rigid_body_tracker.h"
#include "recon/rig.h"
#include "sim/humanoid_model.h"
#include "sim/twin.h"

namespace mocap::apps {

class RunFiles {
 public:
  // Opens every file in `out` (RuntimeFailure naming one that cannot be made). `subjects`: their
  // names (the marker files' labels are NAME:MARKER where there are several).
  RunFiles(const std::string& out, const sim::HumanoidModel& model, const std::vector<std::string>& subjects,
           const recon::Rig& rig);

  void AddFrame(const sim::GroundTruthFrame& truth, const recon::TrackedFrame& tracked);
  void AddBlobs(const recon::ObservationFrame& detections, double timestamp_s);
  void AddPose(int64_t frame_id, const ik::IkResult& result);
  // rigid_bodies.csv (scenarios with rigid bodies): per frame and body its state, the pivot's
  // place, the orientation, the fit's residual and the markers it was placed from; the bodies'
  // markers join the frame's in the marker files (as BODY:M1...), after the subject's.
  void AddBodies(const sim::GroundTruthFrame& truth, const std::vector<recon::BodyPose>& poses);
  // Closes the per-frame files; with a measured subject, writes figure.bvh and figure.glb.
  void Finish(const std::optional<ik::SubjectCalibration>& subject);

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
  figure_io::JointsCsvWriter joints_;
  figure_io::MarkerTracks marker_tracks_;  // positions per frame, for figure.glb
  std::vector<ik::Pose> poses_;  // by frame from the first tracked one; empty: not solved (the
                                 // figure files hold the previous pose there)
  int64_t first_frame_id_ = -1;  // of the marker files
  std::vector<sim::RigidBodyModel> bodies_model_;
  std::optional<io::RigidBodiesCsvWriter> bodies_;  // rigid_bodies.csv, with bodies
  // With rigid bodies: the frame's subject markers, waiting for the bodies' (AddBodies).
  std::optional<std::pair<int64_t, io::MarkerRecordingFrame>> pending_;
};

// The marker set's labels, in order.
std::vector<std::string> MarkerLabels(const MarkerSet& set);
// Every marker of the twin's model: the marker set's labels (each subject's in turn, as
// NAME:MARKER where there are several), then each rigid body's BODY:M1...
std::vector<std::string> TwinMarkerLabels(const sim::HumanoidModel& model, const std::vector<std::string>& subjects);
// truth_qpos.csv: frame, time and every qpos entry of the twin.
void WriteQposHeader(int nq, std::ostream* out);
void WriteQposRow(const sim::GroundTruthFrame& t, std::ostream* out);
// The twin's markers in a frame as a recording's (truth_markers.csv: markers.csv's format,
// every marker measured by no camera).
io::MarkerRecordingFrame TruthFrame(const sim::GroundTruthFrame& t);

}  // namespace mocap::apps
