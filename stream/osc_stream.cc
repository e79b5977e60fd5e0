#include "stream/osc_stream.h"

#include <arpa/inet.h>
#include <lo/lo.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/error.h"

namespace mocap::stream {
namespace {

// The largest UDP payload over IPv4 (65535 - 8 UDP - 20 IP header bytes).
constexpr size_t kMaxUdpPayload = 65507;
constexpr double kTwoTo32 = 4294967296.0;

struct BoneOfSegment {
  const char* segment;
  const char* bone;
};

// Our 15 segments and the Unity humanoid bones they drive. Spine and Head rather than Chest and
// Neck: those two are optional in Unity's humanoid, so an avatar without them still bends and
// turns its head; the bones in between (Chest, UpperChest, Neck, shoulders) are not sent and
// stay at rest, which is what our rigid chest and head mean.
constexpr BoneOfSegment kBones[] = {
    {"pelvis", "Hips"},
    {"chest", "Spine"},
    {"head", "Head"},
    {"upperarm_l", "LeftUpperArm"},
    {"forearm_l", "LeftLowerArm"},
    {"hand_l", "LeftHand"},
    {"upperarm_r", "RightUpperArm"},
    {"forearm_r", "RightLowerArm"},
    {"hand_r", "RightHand"},
    {"thigh_l", "LeftUpperLeg"},
    {"shank_l", "LeftLowerLeg"},
    {"foot_l", "LeftFoot"},
    {"thigh_r", "RightUpperLeg"},
    {"shank_r", "RightLowerLeg"},
    {"foot_r", "RightFoot"},
};

// One datagram's worth of OSC: liblo's bundle, freed with the messages it holds.
class Bundle {
 public:
  explicit Bundle(lo_timetag timetag) : bundle_(lo_bundle_new(timetag)) {
    MOCAP_CHECK(bundle_ != nullptr);
  }
  ~Bundle() { lo_bundle_free_recursive(bundle_); }
  Bundle(const Bundle&) = delete;
  Bundle& operator=(const Bundle&) = delete;

  // A new message at `address`; the bundle owns it.
  lo_message Add(const char* address) {
    lo_message m = lo_message_new();
    MOCAP_CHECK(m != nullptr);
    MOCAP_CHECK(lo_bundle_add_message(bundle_, address, m) == 0);
    return m;
  }
  // Serialised into `out` (reused between frames).
  void Serialise(std::vector<char>* out) const {
    out->resize(lo_bundle_length(bundle_));
    size_t size = 0;
    MOCAP_CHECK(lo_bundle_serialise(bundle_, out->data(), &size) != nullptr);
    MOCAP_CHECK(size == out->size());
  }

 private:
  lo_bundle bundle_;
};

void AddFloats(lo_message m, const Eigen::Vector3d& v) {
  for (int k = 0; k < 3; ++k) lo_message_add_float(m, static_cast<float>(v[k]));
}

// x y z w, as VMC orders a quaternion; w >= 0 so that a rotation has one spelling.
void AddQuaternion(lo_message m, Eigen::Quaterniond q) {
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  for (const double c : {q.x(), q.y(), q.z(), q.w()})
    lo_message_add_float(m, static_cast<float>(c));
}

// Frame ids travel as int32 (what every OSC tool reads): the low 32 bits, which wrap after
// 2^31 frames (94 days at 262 fps); timestamp_s is the unambiguous clock.
int32_t WireFrameId(int64_t frame_id) {
  return static_cast<int32_t>(static_cast<uint32_t>(frame_id));
}

uint64_t NtpNow() {
  lo_timetag now;
  lo_timetag_now(&now);
  return (static_cast<uint64_t>(now.sec) << 32) | now.frac;
}

// A destination's socket address from a host IsStreamHost takes; false otherwise.
bool ParseAddress(const std::string& host, int port, sockaddr_storage* address, socklen_t* length) {
  std::memset(address, 0, sizeof *address);
  const std::string numeric = host == "localhost" ? "127.0.0.1" : host;
  auto* v4 = reinterpret_cast<sockaddr_in*>(address);
  if (inet_pton(AF_INET, numeric.c_str(), &v4->sin_addr) == 1) {
    v4->sin_family = AF_INET;
    v4->sin_port = htons(static_cast<uint16_t>(port));
    *length = sizeof(sockaddr_in);
    return true;
  }
  auto* v6 = reinterpret_cast<sockaddr_in6*>(address);
  if (inet_pton(AF_INET6, numeric.c_str(), &v6->sin6_addr) == 1) {
    v6->sin6_family = AF_INET6;
    v6->sin6_port = htons(static_cast<uint16_t>(port));
    *length = sizeof(sockaddr_in6);
    return true;
  }
  return false;
}

bool SameAddress(const sockaddr_storage& a, const sockaddr_storage& b) {
  if (a.ss_family != b.ss_family) return false;
  if (a.ss_family == AF_INET) {
    const auto& x = reinterpret_cast<const sockaddr_in&>(a);
    const auto& y = reinterpret_cast<const sockaddr_in&>(b);
    return x.sin_port == y.sin_port && x.sin_addr.s_addr == y.sin_addr.s_addr;
  }
  const auto& x = reinterpret_cast<const sockaddr_in6&>(a);
  const auto& y = reinterpret_cast<const sockaddr_in6&>(b);
  return x.sin6_port == y.sin6_port &&
         std::memcmp(&x.sin6_addr, &y.sin6_addr, sizeof x.sin6_addr) == 0;
}

std::string PortProblem(int port) {
  if (port >= 1 && port <= 65535) return "";
  return "must be 1..65535, got " + std::to_string(port);
}

std::string HostProblem(const std::string& host) {
  if (IsStreamHost(host)) return "";
  return "'" + host +
         "' is not a numeric IPv4 or IPv6 address or localhost (the stream asks no name server)";
}

}  // namespace

std::string OscStreamOptions::Validate() const {
  if (const std::string p = HostProblem(host); !p.empty()) return "OscStreamOptions.host: " + p;
  if (const std::string p = PortProblem(port); !p.empty()) return "OscStreamOptions.port: " + p;
  if (!vmc && !mocap) return "OscStreamOptions.vmc and .mocap are both off: nothing to stream";
  if (!(names_every_s > 0) || !std::isfinite(names_every_s)) {
    return "OscStreamOptions.names_every_s: must be positive and finite, got " +
           std::to_string(names_every_s);
  }
  return "";
}

struct OscStream::Impl {
  struct Destination {
    std::string host;
    int port = 0;
    sockaddr_storage address{};
    socklen_t length = 0;
    bool has_names = false;  // has been sent /mocap/v1/dof_names
  };

  ik::Figure figure;
  OscStreamOptions options;
  std::vector<std::string> dof_names;
  std::vector<const char*> bone_of_segment;  // (segments)
  std::vector<Destination> destinations;
  int socket_v4 = -1, socket_v6 = -1;  // opened when a destination needs one
  // The session clock on the wall clock: the first frame's timestamp and when it was sent.
  std::optional<double> first_timestamp_s;
  uint64_t first_ntp = 0;
  std::optional<double> names_sent_s;  // frame time dof_names last went out
  std::vector<char> datagram;
  int64_t sent = 0, failures = 0;
  std::string last_failure;

  ~Impl() {
    if (socket_v4 >= 0) close(socket_v4);
    if (socket_v6 >= 0) close(socket_v6);
  }

  int SocketFor(int family) {
    int& s = family == AF_INET ? socket_v4 : socket_v6;
    if (s < 0) {
      // Non-blocking: a full send buffer drops the bundle instead of stalling the live loop.
      s = socket(family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
      if (s < 0)
        throw RuntimeFailure(std::string("OSC stream: cannot open a UDP socket: ") +
                             std::strerror(errno));
    }
    return s;
  }

  lo_timetag Timetag(double timestamp_s) {
    if (!first_timestamp_s) {
      first_timestamp_s = timestamp_s;
      first_ntp = NtpNow();
    }
    const double since_first = timestamp_s - *first_timestamp_s;
    // 2^31 s either way keeps the 32.32 fixed point sum exact and in range.
    if (!(std::abs(since_first) < 2147483648.0)) {
      throw InputError("StreamFrame.timestamp_s: " + std::to_string(timestamp_s) +
                       " s is more than 2^31 s from the first frame's " +
                       std::to_string(*first_timestamp_s) + " s");
    }
    const uint64_t ntp = first_ntp + static_cast<uint64_t>(std::llround(since_first * kTwoTo32));
    return lo_timetag{static_cast<uint32_t>(ntp >> 32), static_cast<uint32_t>(ntp & 0xffffffffu)};
  }

  bool NamesDue(double timestamp_s) const {
    if (!names_sent_s || timestamp_s < *names_sent_s ||
        timestamp_s - *names_sent_s >= options.names_every_s)
      return true;
    for (const Destination& d : destinations) {
      if (!d.has_names) return true;
    }
    return false;
  }

  void AddMocap(const StreamFrame& frame, bool with_names, Bundle* bundle) const {
    if (with_names) {
      lo_message names = bundle->Add("/mocap/v1/dof_names");
      for (const std::string& n : dof_names) lo_message_add_string(names, n.c_str());
    }
    lo_message header = bundle->Add("/mocap/v1/frame");
    lo_message_add_int32(header, WireFrameId(frame.frame_id));
    lo_message_add_double(header, frame.timestamp_s);
    lo_message_add_int32(header, static_cast<int32_t>(frame.markers.size()));
    if (frame.pose) {
      lo_message joints = bundle->Add("/mocap/v1/joints");
      lo_message_add_int32(joints, WireFrameId(frame.frame_id));
      for (const double dof : frame.pose->Dofs(figure))
        lo_message_add_float(joints, static_cast<float>(dof));
    }
    for (const StreamSubject& subject : frame.subjects) {
      if (!subject.pose) continue;
      lo_message joints = bundle->Add("/mocap/v1/subject");
      lo_message_add_string(joints, subject.name.c_str());
      lo_message_add_int32(joints, WireFrameId(frame.frame_id));
      for (const double dof : subject.pose->Dofs(figure))
        lo_message_add_float(joints, static_cast<float>(dof));
    }
    constexpr float kNoPosition = std::numeric_limits<float>::quiet_NaN();
    for (const StreamMarker& marker : frame.markers) {
      lo_message m = bundle->Add("/mocap/v1/marker");
      lo_message_add_string(m, marker.name.c_str());
      if (marker.state == StreamMarkerState::kMissing) {
        // NaN, not zeros: a receiver that ignores the state must not draw the marker at the
        // origin.
        for (int k = 0; k < 3; ++k) lo_message_add_float(m, kNoPosition);
      } else {
        AddFloats(m, marker.position);
      }
      lo_message_add_int32(m, static_cast<int32_t>(marker.state));
    }
    for (const StreamBody& body : frame.bodies) {
      lo_message m = bundle->Add("/mocap/v1/body");
      lo_message_add_string(m, body.name.c_str());
      const bool placed =
          body.state == StreamBodyState::kTracked || body.state == StreamBodyState::kPredicted;
      if (placed) {
        AddFloats(m, body.position);
        const Eigen::Quaterniond& q = body.rotation;
        for (const double v : {q.w(), q.x(), q.y(), q.z()})
          lo_message_add_float(m, static_cast<float>(v));
      } else {
        for (int k = 0; k < 7; ++k)
          lo_message_add_float(m, kNoPosition);  // never a body at the origin
      }
      lo_message_add_int32(m, static_cast<int32_t>(body.state));
      lo_message_add_float(m, placed ? static_cast<float>(body.residual_mm) : kNoPosition);
    }
  }

  void AddVmc(const StreamFrame& frame, Bundle* bundle) const {
    if (frame.pose) {
      // The avatar's root stays at Unity's origin; the Hips bone carries the figure's place, as
      // VMC senders do, so a receiver may move the avatar or keep it put.
      lo_message root = bundle->Add("/VMC/Ext/Root/Pos");
      lo_message_add_string(root, "root");
      AddFloats(root, Eigen::Vector3d::Zero());
      AddQuaternion(root, Eigen::Quaterniond::Identity());
      for (size_t i = 0; i < figure.segments.size(); ++i) {
        const ik::Segment& s = figure.segments[i];
        lo_message bone = bundle->Add("/VMC/Ext/Bone/Pos");
        lo_message_add_string(bone, bone_of_segment[i]);
        // Local position: the joint centre in the parent (the subject's proportions); the root's
        // is its place in the world, which is the root's parent.
        AddFloats(bone, ToUnity(s.parent < 0 ? frame.pose->root_position : s.offset));
        AddQuaternion(bone, ToUnity(frame.pose->rotation[i]));
      }
    }
    lo_message ok = bundle->Add("/VMC/Ext/OK");
    lo_message_add_int32(ok, 1);  // an avatar is loaded
    lo_message t = bundle->Add("/VMC/Ext/T");
    lo_message_add_float(t, static_cast<float>(frame.timestamp_s));
  }

  void SendDatagram(Destination* d) {
    const auto fail = [&](const std::string& why) {
      ++failures;
      last_failure = d->host + ":" + std::to_string(d->port) + ": " + why;
    };
    if (datagram.size() > kMaxUdpPayload) {
      fail("bundle of " + std::to_string(datagram.size()) + " bytes exceeds UDP's " +
           std::to_string(kMaxUdpPayload));
      return;
    }
    const int s = SocketFor(d->address.ss_family);
    const ssize_t n = sendto(s, datagram.data(), datagram.size(), MSG_DONTWAIT | MSG_NOSIGNAL,
                             reinterpret_cast<const sockaddr*>(&d->address), d->length);
    if (n < 0) {
      fail(errno == EAGAIN || errno == EWOULDBLOCK ? "send buffer full, bundle dropped"
                                                   : std::strerror(errno));
    } else {
      ++sent;
    }
  }
};

OscStream::OscStream(const ik::Figure& figure, const OscStreamOptions& options)
    : impl_(std::make_unique<Impl>()) {
  if (const std::string problem = options.Validate(); !problem.empty()) throw InputError(problem);
  impl_->figure = figure;
  impl_->options = options;
  impl_->dof_names = figure.DofNames();
  for (const ik::Segment& s : figure.segments) {
    const char* bone = VmcBoneName(s.name);
    if (options.vmc && bone == nullptr) {
      throw InputError(
          "figure '" + figure.marker_set + "': segment '" + s.name +
          "' has no VMC bone (stream/README.md lists them); set OscStreamOptions.vmc = false");
    }
    impl_->bone_of_segment.push_back(bone);
  }
  AddDestination(options.host, options.port);
}

OscStream::~OscStream() = default;

void OscStream::Send(const StreamFrame& frame) {
  Impl& m = *impl_;
  if (!std::isfinite(frame.timestamp_s)) {
    throw InputError("StreamFrame.timestamp_s: not finite in frame " +
                     std::to_string(frame.frame_id));
  }
  if (frame.pose && frame.pose->rotation.size() != m.figure.segments.size()) {
    throw InputError("StreamFrame.pose: " + std::to_string(frame.pose->rotation.size()) +
                     " rotations in frame " + std::to_string(frame.frame_id) + ", the figure has " +
                     std::to_string(m.figure.segments.size()) + " segments");
  }
  for (const StreamSubject& subject : frame.subjects) {
    if (subject.pose && subject.pose->rotation.size() != m.figure.segments.size()) {
      throw InputError("StreamFrame.subjects: '" + subject.name + "' has " +
                       std::to_string(subject.pose->rotation.size()) + " rotations in frame " +
                       std::to_string(frame.frame_id) + ", the figure " +
                       std::to_string(m.figure.segments.size()) + " segments");
    }
  }
  Bundle bundle(m.Timetag(frame.timestamp_s));
  // Late listeners learn the DOF order within a second; a new destination at once.
  const bool with_names = m.options.mocap && m.NamesDue(frame.timestamp_s);
  if (m.options.mocap) m.AddMocap(frame, with_names, &bundle);
  if (m.options.vmc) m.AddVmc(frame, &bundle);
  bundle.Serialise(&m.datagram);
  for (Impl::Destination& d : m.destinations) m.SendDatagram(&d);
  if (with_names) {
    m.names_sent_s = frame.timestamp_s;
    for (Impl::Destination& d : m.destinations) d.has_names = true;
  }
}

bool OscStream::AddDestination(const std::string& host, int port) {
  if (const std::string p = HostProblem(host); !p.empty())
    throw InputError("OSC destination host: " + p);
  if (const std::string p = PortProblem(port); !p.empty())
    throw InputError("OSC destination port: " + p);
  Impl::Destination d;
  d.host = host;
  d.port = port;
  MOCAP_CHECK(ParseAddress(host, port, &d.address, &d.length));
  for (const Impl::Destination& other : impl_->destinations) {
    if (SameAddress(other.address, d.address)) return false;
  }
  impl_->SocketFor(d.address.ss_family);  // fail here, not in the live loop
  impl_->destinations.push_back(d);
  return true;
}

bool OscStream::RemoveDestination(const std::string& host, int port) {
  sockaddr_storage address;
  socklen_t length = 0;
  if (port < 1 || port > 65535 || !ParseAddress(host, port, &address, &length)) return false;
  auto& all = impl_->destinations;
  for (auto d = all.begin(); d != all.end(); ++d) {
    if (SameAddress(d->address, address)) {
      all.erase(d);
      return true;
    }
  }
  return false;
}

int OscStream::num_destinations() const { return static_cast<int>(impl_->destinations.size()); }
int64_t OscStream::bundles_sent() const { return impl_->sent; }
int64_t OscStream::send_failures() const { return impl_->failures; }
const std::string& OscStream::last_failure() const { return impl_->last_failure; }

bool IsStreamHost(const std::string& host) {
  sockaddr_storage address;
  socklen_t length = 0;
  return ParseAddress(host, 1, &address, &length);
}

const char* VmcBoneName(const std::string& segment) {
  for (const BoneOfSegment& b : kBones) {
    if (segment == b.segment) return b.bone;
  }
  return nullptr;
}

// Unity's axes: X right, Y up, Z forward, left-handed; ours X forward, Y left, Z up. So Unity's
// x is our -y (right is minus left), y our z, z our x.
Eigen::Vector3d ToUnity(const Eigen::Vector3d& v) { return Eigen::Vector3d(-v.y(), v.z(), v.x()); }

// C R C^T with C the reflection above. A rotation's axis is an axial vector: under a reflection
// it maps to -C axis, while the angle, and so w, stays. Unity's Quaternion is the standard unit
// quaternion of that matrix (its formulas are the usual ones applied to its coordinates).
Eigen::Quaterniond ToUnity(const Eigen::Quaterniond& q) {
  return Eigen::Quaterniond(q.w(), q.y(), -q.z(), -q.x());
}

// The inverse of the above: ours (x, y, z) = Unity's (-z, x, -y).
Eigen::Quaterniond FromUnity(const Eigen::Quaterniond& q) {
  return Eigen::Quaterniond(q.w(), -q.z(), q.x(), -q.y());
}

}  // namespace mocap::stream
