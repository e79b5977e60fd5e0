#pragma once
// The live pipeline's results over OSC (UDP), one bundle per frame: our own messages under
// /mocap/v1/ and, for CG-character tools, the VMC protocol (Virtual Motion Capture). The wire
// format is stream/README.md; this header is the sender's side.
//
// Glossary and conventions
//  - Our world: right-handed, X forward, Y left, Z up, metres (DESIGN.md).
//  - Unity (VMC's frame): left-handed, X right, Y up, Z forward, metres. unity_from_world maps
//    ours (x, y, z) to (-y, z, x): a reflection, since no rotation turns a right-handed frame
//    into a left-handed one. A rotation R of ours is C R C^T there, whose quaternion is ours
//    with (x, y, z, w) -> (y, -z, -x, w) (the axis is an axial vector: it flips with C).
//  - VMC bone rotations are local (parent_from_bone) against a normalized humanoid in T-pose:
//    identity is our zero pose (the start pose: standing, arms spread, palms down), in which
//    every segment frame is parallel to the world, as a normalized avatar's bones are.
//  - Bundle timetag: the frame's capture time on the wall clock. The session clock
//    (timestamp_s) is tied to the wall clock at the first frame sent, so a live stream's
//    timetags are when the frames were captured give or take the pipeline's jitter.
//  - Transport: our own non-blocking UDP sockets; liblo builds and serialises the bundles. A
//    send that would block, or fails, drops that bundle for that destination (counted): the
//    live loop never waits on a listener. Hosts are numeric addresses (or "localhost"): no name
//    server is ever asked, so nothing waits on DNS and a typo fails at once.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ik/figure.h"

namespace mocap::stream {

// A marker's state as /mocap/v1/marker carries it: these values are the protocol's (fixed by
// stream/README.md), not the tracker's enum values.
enum class StreamMarkerState : int32_t { kMeasured = 0, kFilled = 1, kMissing = 2 };

// One labeled marker in a frame.
struct StreamMarker {
  std::string name;                                    // the marker set's label
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // world, Z up, m; not when missing
  StreamMarkerState state = StreamMarkerState::kMissing;
};

// A rigid body's state as /mocap/v1/body carries it (the protocol's values, stream/README.md).
enum class StreamBodyState : int32_t { kTracked = 0, kPredicted = 1, kLost = 2, kAmbiguous = 3 };

// One rigid body in a frame: its pivot and orientation (world_from_body), when placed.
struct StreamBody {
  std::string name;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // world, Z up, m; not when lost or ambiguous
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  StreamBodyState state = StreamBodyState::kLost;
  double residual_mm = 0;
};

// One of several subjects' figures in a frame.
struct StreamSubject {
  std::string name;
  std::optional<ik::Pose> pose;  // none when it was not solved this frame
};

// What one frame streams.
struct StreamFrame {
  int64_t frame_id = 0;
  double timestamp_s = 0;               // capture time on the session's clock, s
  std::optional<ik::Pose> pose;         // the figure (/mocap/v1/joints and VMC: with several
                                        // subjects, the first's); none when not solved this frame
  std::vector<StreamSubject> subjects;  // several subjects: each one's (/mocap/v1/subject)
  std::vector<StreamMarker> markers;    // labeled markers, one /mocap/v1/marker message each
  std::vector<StreamBody> bodies;       // rigid bodies, one /mocap/v1/body message each
};

struct OscStreamOptions {
  std::string host = "127.0.0.1";  // first destination: this machine unless asked otherwise
  int port = 39539;                // VMC receivers' usual port
  bool vmc = true;                 // the /VMC/Ext/ messages
  bool mocap = true;               // the /mocap/v1/ messages
  double names_every_s = 1.0;      // /mocap/v1/dof_names again after this much frame time

  std::string Validate() const;  // empty when valid; else names the option
};

// Streams frames to one or more UDP destinations. Not thread-safe: the live loop owns it.
class OscStream {
 public:
  // InputError naming the option (OscStreamOptions.host, .port, ...) when it is bad; when vmc
  // is on, also when a segment of `figure` has no VMC bone (VmcBoneName).
  explicit OscStream(const ik::Figure& figure, const OscStreamOptions& options = {});
  ~OscStream();
  OscStream(const OscStream&) = delete;
  OscStream& operator=(const OscStream&) = delete;

  // One bundle to every destination. InputError when the frame is malformed (timestamp not
  // finite, pose of the wrong size); a failed send is counted, never thrown.
  void Send(const StreamFrame& frame);
  // Another destination (what /mocap/v1/subscribe asks for); its first bundle carries
  // /mocap/v1/dof_names. False when it is already one. InputError on a bad host or port.
  bool AddDestination(const std::string& host, int port);
  // False when it was not one.
  bool RemoveDestination(const std::string& host, int port);
  int num_destinations() const;

  int64_t bundles_sent() const;             // datagrams that left, over all destinations
  int64_t send_failures() const;            // bundles dropped (would block, refused, too big)
  const std::string& last_failure() const;  // why the last one was dropped; empty if none

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// True for a host the stream takes: a numeric IPv4 or IPv6 address, or "localhost".
bool IsStreamHost(const std::string& host);

// The VMC (Unity humanoid) bone a segment of our figure drives (pelvis -> Hips, chest ->
// Spine, head -> Head, upperarm_l -> LeftUpperArm, ...); nullptr when none.
const char* VmcBoneName(const std::string& segment);

// Our world's axes in Unity's: (x, y, z) -> (-y, z, x) (see the header comment).
Eigen::Vector3d ToUnity(const Eigen::Vector3d& v_in_world);
// A rotation in our axes as Unity's quaternion, and back.
Eigen::Quaterniond ToUnity(const Eigen::Quaterniond& rotation_in_world);
Eigen::Quaterniond FromUnity(const Eigen::Quaterniond& rotation_in_unity);

}  // namespace mocap::stream
