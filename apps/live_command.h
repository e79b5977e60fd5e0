#pragma once
// `mocap live`: the real-time pipeline. Capture (the rig's cameras through Aravis, or a replay
// of a frame or blob recording), detect, reconstruct, label, follow the rigid bodies of
// --bodies, solve the figure, stream (OSC: /mocap/v1 and VMC), with each stage's latency shown
// live; records markers.csv, joints.csv, markers.c3d and (asked for, or by /mocap/v1/record) the
// raw blobs for a later replay.
//
// With --mpi (`mpirun -np 7 mocap live --mpi ...`), as the paper's seven computers: ranks 1..6
// each own one camera (capture and detection) and send blob packets (io/blob_file.h); rank 0
// reconstructs, solves, streams and records. One more rank (-np 8) is a figure controller that
// receives every frame's joint angles (it writes them as controller_joints.csv).

#include <atomic>
#include <string>

namespace mocap::apps {

struct LiveArgs {
  std::string rig;          // rig file (capture/live_rig.h): real cameras
  std::string replay;       // or a recording: frames.bin (images) or a blob file
  std::string calib;        // calibration file of the rig's cameras (its fps is the frame rate)
  std::string out;          // folder for the recordings and live_metrics.json
  std::string subject;      // subject file: skip the start-pose measurement
  std::string bodies;       // rigid body file: the bodies tracked beside the subject and streamed
  std::string subjects;     // subjects file (io/subjects_file.h): several subjects, each labeled at
                            // its start mark, its markers NAME:MARKER, its joints in subjects/NAME/
  std::string vmc_subject;  // the subject VMC and /mocap/v1/joints carry (several: the first's)
  std::string osc = "127.0.0.1:39539";  // first stream destination; "off": none
  int control_port = 39570;             // OSC command input on 127.0.0.1; 0: off
  std::string marker_set = "models/markers.yaml";
  std::string models_dir = "models";
  int64_t max_frames = 0;
  bool record_blobs = false;
  bool realtime = false;  // a replay at its own frame rate (else as fast as it goes)
  bool mpi = false;
  int web_port = -1;  // the viewer's page over a WebSocket (view/live_feed.h); -1 off
  std::string web_host = "127.0.0.1";  // ... on loopback unless asked
  double web_wait_s = 0;               // a replay waits up to this long for a page to connect
};

// Exit status as the rest of the command line: 0 ok, 2 bad input, 1 runtime failure.
int Live(const LiveArgs& args, const std::atomic<bool>* stop);

}  // namespace mocap::apps
