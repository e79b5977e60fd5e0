#include "stream/osc_stream.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <lo/lo.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/error.h"
#include "stream/udp_test_support.h"

extern char** environ;

namespace mocap::stream {
namespace {

using Clock = std::chrono::steady_clock;

ik::Figure TestFigure() {
  MarkerSet none;
  none.name = "test";
  return ik::Figure::Reference(none);
}

// One argument as decoded: numbers as double, strings as text.
struct Arg {
  char type = 0;
  double number = 0;
  std::string text;
};

struct Message {
  std::string address;
  std::string types;
  std::vector<Arg> args;
};

struct DecodedBundle {
  uint64_t timetag = 0;  // NTP 32.32
  std::vector<Message> messages;
  std::vector<const Message*> At(const std::string& address) const {
    std::vector<const Message*> out;
    for (const Message& m : messages) {
      if (m.address == address) out.push_back(&m);
    }
    return out;
  }
};

// An argument's value, copied out: lo_arg's 8-byte members sit at 4-byte offsets.
template <typename T>
T ArgAs(const lo_arg* arg) {
  T v;
  std::memcpy(&v, arg, sizeof v);
  return v;
}

uint32_t BigEndian32(const unsigned char* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}

// A datagram as one flat bundle of messages, each parsed by liblo; fails the test otherwise.
DecodedBundle Decode(std::vector<unsigned char> d) {
  DecodedBundle b;
  EXPECT_GE(d.size(), 16u);
  EXPECT_EQ(std::memcmp(d.data(), "#bundle", 8), 0) << "not a bundle";
  b.timetag = (uint64_t{BigEndian32(&d[8])} << 32) | BigEndian32(&d[12]);
  size_t pos = 16;
  while (pos + 4 <= d.size()) {
    const uint32_t n = BigEndian32(&d[pos]);
    pos += 4;
    EXPECT_LE(pos + n, d.size());
    if (pos + n > d.size()) break;
    int result = 0;
    lo_message m = lo_message_deserialise(&d[pos], n, &result);
    EXPECT_NE(m, nullptr) << "liblo error " << result;
    if (m == nullptr) break;
    Message out;
    out.address = reinterpret_cast<const char*>(&d[pos]);
    out.types = lo_message_get_types(m);
    lo_arg** argv = lo_message_get_argv(m);
    for (size_t i = 0; i < out.types.size(); ++i) {
      Arg a;
      a.type = out.types[i];
      switch (a.type) {
        case 'i':
          a.number = ArgAs<int32_t>(argv[i]);
          break;
        case 'h':
          a.number = static_cast<double>(ArgAs<int64_t>(argv[i]));
          break;
        case 'f':
          a.number = ArgAs<float>(argv[i]);
          break;
        case 'd':
          a.number = ArgAs<double>(argv[i]);
          break;
        case 's':
          a.text = reinterpret_cast<const char*>(argv[i]);
          break;
        default:
          ADD_FAILURE() << "unexpected type " << a.type;
      }
      out.args.push_back(a);
    }
    lo_message_free(m);
    b.messages.push_back(out);
    pos += n;
  }
  EXPECT_EQ(pos, d.size());
  return b;
}

DecodedBundle ReceiveBundle(LoopbackUdp* listener) {
  auto d = listener->Receive();
  EXPECT_TRUE(d.has_value()) << "no datagram within 2 s";
  return d ? Decode(*d) : DecodedBundle();
}

// A pose whose 34 DOF are `dofs`, checked to come back out of Pose::Dofs unchanged (the ball
// angles stay inside +-pi/2, where intrinsic X-Y-Z angles are unique).
ik::Pose PoseOf(const ik::Figure& figure, const std::vector<double>& dofs) {
  ik::Pose pose = ik::Pose::FromDofs(figure, dofs);
  const std::vector<double> back = pose.Dofs(figure);
  for (size_t k = 0; k < dofs.size(); ++k) EXPECT_NEAR(back[k], dofs[k], 1e-12) << k;
  return pose;
}

// DOF that float32 and oscdump's %f both hold exactly: multiples of 1/64 (six decimals).
std::vector<double> DyadicDofs(int frame) {
  std::vector<double> d(34);
  for (int k = 0; k < 34; ++k) d[k] = ((k * 7 + frame * 5) % 41 - 20) / 64.0;
  return d;
}

// DOF that float32 rounds (its 24-bit mantissa), to see that nothing rounds them further.
std::vector<double> ArbitraryDofs(int frame) {
  std::vector<double> d(34);
  for (int k = 0; k < 34; ++k) d[k] = 0.6 * std::sin(1.7 * k + 0.9 * frame + 0.123456789);
  return d;
}

StreamFrame FrameWith(int64_t id, double t, const ik::Pose& pose) {
  StreamFrame f;
  f.frame_id = id;
  f.timestamp_s = t;
  f.pose = pose;
  f.markers = {{"LASI", Eigen::Vector3d(0.125, 0.25, 0.875), StreamMarkerState::kMeasured},
               {"RASI", Eigen::Vector3d(0.5, -0.25, 0.9375), StreamMarkerState::kFilled},
               {"LTOE", Eigen::Vector3d::Zero(), StreamMarkerState::kMissing}};
  return f;
}

double AngleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.normalized().angularDistance(b.normalized());
}

std::string FindOnPath(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path != nullptr ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    std::string candidate = dir;
    candidate += "/";
    candidate += program;
    if (access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return "";
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

void SendRaw(int port, const char* address) {
  lo_message m = lo_message_new();
  size_t size = 0;
  void* data = lo_message_serialise(m, address, nullptr, &size);
  const int s = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  sendto(s, data, size, 0, reinterpret_cast<sockaddr*>(&a), sizeof a);
  close(s);
  free(data);
  lo_message_free(m);
}

// liblo-tools' oscdump as a child process, its stdout (line-buffered: -L) in a file.
class Oscdump {
 public:
  Oscdump(const std::string& program, int port, const std::string& output) : output_(output) {
    posix_spawn_file_actions_t files;
    posix_spawn_file_actions_init(&files);
    posix_spawn_file_actions_addopen(&files, STDOUT_FILENO, output.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&files, STDOUT_FILENO, STDERR_FILENO);
    const std::string port_text = std::to_string(port);
    std::vector<char*> argv = {const_cast<char*>("oscdump"), const_cast<char*>("-L"),
                               const_cast<char*>(port_text.c_str()), nullptr};
    if (posix_spawn(&pid_, program.c_str(), &files, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&files);
  }
  ~Oscdump() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      waitpid(pid_, nullptr, 0);
    }
    std::remove(output_.c_str());
  }
  std::string Output() const { return ReadAll(output_); }
  // Waits (at most timeout_s) until the output has `n` lines holding `what`.
  bool WaitFor(const std::string& what, size_t n, double timeout_s = 3.0,
               int port_to_probe = 0) const {
    const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (Clock::now() < end) {
      if (port_to_probe > 0) SendRaw(port_to_probe, what.c_str());
      if (Count(Output(), what) >= n) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }

 private:
  std::string output_;
  pid_t pid_ = -1;
};

// An oscdump line: timetag (hex sec.frac), address, type tags, arguments (strings unquoted).
struct DumpLine {
  uint64_t timetag = 0;
  std::string address, types;
  std::vector<std::string> args;
};

std::vector<DumpLine> ParseDump(const std::string& text) {
  std::vector<DumpLine> lines;
  std::stringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::stringstream words(line);
    DumpLine d;
    std::string tt;
    if (!(words >> tt >> d.address)) continue;
    const size_t dot = tt.find('.');
    if (dot == std::string::npos) continue;
    d.timetag = (std::stoull(tt.substr(0, dot), nullptr, 16) << 32) |
                std::stoull(tt.substr(dot + 1), nullptr, 16);
    words >> d.types;
    for (std::string w; words >> w;) {
      if (w.size() >= 2 && w.front() == '"' && w.back() == '"') w = w.substr(1, w.size() - 2);
      d.args.push_back(w);
    }
    lines.push_back(d);
  }
  return lines;
}

// The quaternion's norm from VMC's x y z w arguments (args 4..7 of a Bone/Pos line).
double NormOf(const std::vector<std::string>& args, size_t first) {
  double sum = 0;
  for (size_t k = first; k < first + 4; ++k) sum += std::stod(args[k]) * std::stod(args[k]);
  return std::sqrt(sum);
}

TEST(OscStream, OscdumpDecodesJointsMarkersAndVmcBones) {
  const std::string program = FindOnPath("oscdump");
  if (program.empty())
    GTEST_SKIP() << "oscdump not installed (Debian: apt-get install liblo-tools); the independent "
                    "decoder check is skipped";
  // oscdump cannot be told port 0: take a free port, and another if someone took it first.
  std::unique_ptr<Oscdump> dump;
  int port = 0;
  for (int attempt = 0; attempt < 3 && dump == nullptr; ++attempt) {
    port = FreeUdpPort();
    auto d = std::make_unique<Oscdump>(program, port,
                                       testing::TempDir() + "oscdump_" + std::to_string(getpid()) +
                                           "_" + std::to_string(port) + ".txt");
    if (d->WaitFor("/mocap/test/ready", 1, 2.0, port)) dump = std::move(d);
  }
  ASSERT_NE(dump, nullptr) << "oscdump did not start listening on a free port";

  const ik::Figure figure = TestFigure();
  OscStreamOptions options;
  options.port = port;
  OscStream stream(figure, options);
  const double dt = 1.0 / 262;
  const std::vector<std::vector<double>> sent = {DyadicDofs(0), DyadicDofs(1), ArbitraryDofs(2)};
  std::vector<StreamFrame> frames;
  for (int f = 0; f < 3; ++f) {
    frames.push_back(FrameWith(1000 + f, 5.0 + f * dt, PoseOf(figure, sent[f])));
    stream.Send(frames.back());
  }
  // /VMC/Ext/T ends each bundle. oscdump holds a bundle until its timetag (a few ms ahead).
  ASSERT_TRUE(dump->WaitFor("/VMC/Ext/T", 3)) << dump->Output();
  EXPECT_EQ(stream.bundles_sent(), 3);
  EXPECT_EQ(stream.send_failures(), 0) << stream.last_failure();

  std::vector<DumpLine> lines;
  for (const DumpLine& l : ParseDump(dump->Output())) {
    if (l.address != "/mocap/test/ready") lines.push_back(l);
  }
  EXPECT_EQ(dump->Output().find("liblo server error"), std::string::npos) << dump->Output();
  std::map<std::string, std::vector<const DumpLine*>> by_address;
  for (const DumpLine& l : lines) by_address[l.address].push_back(&l);

  // The DOF names once (the first bundle; the next is due a second later), in Dofs order.
  ASSERT_EQ(by_address["/mocap/v1/dof_names"].size(), 1u);
  EXPECT_EQ(by_address["/mocap/v1/dof_names"][0]->types, std::string(34, 's'));
  EXPECT_EQ(by_address["/mocap/v1/dof_names"][0]->args, figure.DofNames());

  ASSERT_EQ(by_address["/mocap/v1/frame"].size(), 3u);
  ASSERT_EQ(by_address["/mocap/v1/joints"].size(), 3u);
  for (int f = 0; f < 3; ++f) {
    const DumpLine& header = *by_address["/mocap/v1/frame"][f];
    EXPECT_EQ(header.types, "idi");
    EXPECT_EQ(header.args[0], std::to_string(1000 + f));
    EXPECT_NEAR(std::stod(header.args[1]), frames[f].timestamp_s, 1e-6);
    EXPECT_EQ(header.args[2], "3");

    const DumpLine& joints = *by_address["/mocap/v1/joints"][f];
    EXPECT_EQ(joints.types, "i" + std::string(34, 'f'));
    ASSERT_EQ(joints.args.size(), 35u);
    EXPECT_EQ(joints.args[0], std::to_string(1000 + f));
    for (int k = 0; k < 34; ++k) {
      const float expected = static_cast<float>(sent[f][k]);
      const double decoded = std::stod(joints.args[k + 1]);
      if (f < 2) {
        // k/64 survives float32 and six decimals exactly: any reordering or rounding shows.
        EXPECT_EQ(static_cast<float>(decoded), expected)
            << "frame " << f << " dof " << figure.DofNames()[k];
      } else {
        // oscdump prints six decimals: within half a unit of the last, plus float32's rounding.
        EXPECT_NEAR(decoded, expected, 5.1e-7) << "frame " << f << " dof " << figure.DofNames()[k];
      }
    }
    // Every message of a bundle carries its timetag: capture times 1/262 s apart.
    if (f > 0) {
      const double step =
          static_cast<double>(header.timetag - by_address["/mocap/v1/frame"][f - 1]->timetag) /
          4294967296.0;
      EXPECT_NEAR(step, dt, 1e-6);
    }
  }

  ASSERT_EQ(by_address["/mocap/v1/marker"].size(), 9u);
  const DumpLine& lasi = *by_address["/mocap/v1/marker"][0];
  EXPECT_EQ(lasi.types, "sfffi");
  ASSERT_EQ(lasi.args.size(), 5u);
  EXPECT_EQ(lasi.args[0], "LASI");
  for (int k = 0; k < 3; ++k)
    EXPECT_EQ(std::stod(lasi.args[k + 1]), frames[0].markers[0].position[k]) << k;
  EXPECT_EQ(lasi.args[4], "0");                                    // measured
  EXPECT_EQ(by_address["/mocap/v1/marker"][1]->args.back(), "1");  // filled
  EXPECT_EQ(by_address["/mocap/v1/marker"][2]->args.back(), "2");  // missing
  EXPECT_TRUE(std::isnan(std::stod(by_address["/mocap/v1/marker"][2]->args[1])));

  // VMC: every bone, every frame, a unit quaternion; the avatar's root, OK and the time.
  ASSERT_EQ(by_address["/VMC/Ext/Bone/Pos"].size(), 3 * figure.segments.size());
  std::map<std::string, int> bones;
  for (const DumpLine* l : by_address["/VMC/Ext/Bone/Pos"]) {
    EXPECT_EQ(l->types, "sfffffff");
    ++bones[l->args[0]];
    EXPECT_NEAR(NormOf(l->args, 4), 1.0, 1e-5) << l->args[0];
  }
  for (const ik::Segment& s : figure.segments) EXPECT_EQ(bones[VmcBoneName(s.name)], 3) << s.name;
  EXPECT_EQ(bones.size(), figure.segments.size());
  ASSERT_EQ(by_address["/VMC/Ext/Root/Pos"].size(), 3u);
  EXPECT_EQ(by_address["/VMC/Ext/Root/Pos"][0]->types, "sfffffff");
  ASSERT_EQ(by_address["/VMC/Ext/OK"].size(), 3u);
  EXPECT_EQ(by_address["/VMC/Ext/OK"][0]->args, std::vector<std::string>{"1"});
  EXPECT_NEAR(std::stod(by_address["/VMC/Ext/T"][2]->args[0]), frames[2].timestamp_s, 1e-6);
  // The Hips bone carries the root's place: ours (x, y, z) is Unity's (-y, z, x).
  const DumpLine& hips = *by_address["/VMC/Ext/Bone/Pos"][0];
  ASSERT_EQ(hips.args[0], "Hips");
  EXPECT_NEAR(std::stod(hips.args[1]), -sent[0][1], 1e-6);
  EXPECT_NEAR(std::stod(hips.args[2]), sent[0][2], 1e-6);
  EXPECT_NEAR(std::stod(hips.args[3]), sent[0][0], 1e-6);
}

// C of the README, written out: Unity (x right, y up, z forward) from ours (x forward, y left,
// z up).
Eigen::Matrix3d UnityFromWorldMatrix() {
  Eigen::Matrix3d c;
  c << 0, -1, 0,  //
      0, 0, 1,    //
      1, 0, 0;
  return c;
}

// Unity's Quaternion * Vector3, from the components (the standard formula, no Eigen).
Eigen::Vector3d RotateLikeUnity(const Eigen::Quaterniond& q, const Eigen::Vector3d& v) {
  const Eigen::Vector3d u(q.x(), q.y(), q.z());
  const Eigen::Vector3d t = 2.0 * u.cross(v);
  return v + q.w() * t + u.cross(t);
}

TEST(OscStream, VmcConversionIsOurRotationInUnitysAxes) {
  const Eigen::Matrix3d c = UnityFromWorldMatrix();
  EXPECT_NEAR(c.determinant(), -1.0, 1e-15);  // a reflection: right-handed to left-handed
  for (int i = 0; i < 20; ++i) {
    const Eigen::Quaterniond q = Eigen::Quaterniond::UnitRandom();
    const Eigen::Quaterniond u = ToUnity(q);
    EXPECT_NEAR(u.norm(), 1.0, 1e-12);
    EXPECT_LT(AngleBetween(FromUnity(u), q), 1e-12);
    // Rotating a vector in Unity's axes is rotating it in ours and converting.
    const Eigen::Vector3d v = Eigen::Vector3d::Random();
    EXPECT_LT((RotateLikeUnity(u, c * v) - c * (q * v)).norm(), 1e-12);
    EXPECT_LT((ToUnity(v) - c * v).norm(), 1e-15);
  }
  // Turning right (clockwise seen from above: -90 deg about our Z) turns Unity's forward (+Z)
  // to its right (+X).
  const Eigen::Quaterniond turn_right(Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitZ()));
  EXPECT_LT(
      (RotateLikeUnity(ToUnity(turn_right), Eigen::Vector3d::UnitZ()) - Eigen::Vector3d::UnitX())
          .norm(),
      1e-12);
  // The left arm (our +Y in the T-pose, Unity's -X) swung forward points along Unity's +Z.
  const Eigen::Quaterniond arm_forward(Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitZ()));
  EXPECT_LT((RotateLikeUnity(ToUnity(arm_forward), ToUnity(Eigen::Vector3d::UnitY())) -
             Eigen::Vector3d::UnitZ())
                .norm(),
            1e-12);
  EXPECT_LT((ToUnity(Eigen::Vector3d::UnitY()) + Eigen::Vector3d::UnitX()).norm(), 1e-15);
}

TEST(OscStream, VmcBonesOfAKnownPoseDecodeBackToOurRotations) {
  const ik::Figure figure = TestFigure();
  LoopbackUdp listener;
  OscStreamOptions options;
  options.port = listener.port();
  OscStream stream(figure, options);
  const ik::Pose pose = PoseOf(figure, ArbitraryDofs(7));
  stream.Send(FrameWith(1, 0.0, pose));
  const DecodedBundle b = ReceiveBundle(&listener);
  const auto bones = b.At("/VMC/Ext/Bone/Pos");
  ASSERT_EQ(bones.size(), figure.segments.size());
  for (size_t i = 0; i < figure.segments.size(); ++i) {
    const ik::Segment& s = figure.segments[i];
    const Message& m = *bones[i];
    ASSERT_EQ(m.args.size(), 8u);
    EXPECT_EQ(m.args[0].text, VmcBoneName(s.name));
    // Decoded with the README's rule: ours (x, y, z) = Unity's (z, -x, y); our quaternion
    // (x, y, z, w) = Unity's (-z, x, -y, w).
    const Eigen::Vector3d p_unity(m.args[1].number, m.args[2].number, m.args[3].number);
    const Eigen::Vector3d p(p_unity.z(), -p_unity.x(), p_unity.y());
    const Eigen::Quaterniond q_unity(m.args[7].number, m.args[4].number, m.args[5].number,
                                     m.args[6].number);
    const Eigen::Quaterniond q(q_unity.w(), -q_unity.z(), q_unity.x(), -q_unity.y());
    EXPECT_LT(AngleBetween(q, pose.rotation[i]), 2e-6) << s.name;
    EXPECT_LT((p - (s.parent < 0 ? pose.root_position : s.offset)).norm(), 1e-6) << s.name;
  }
  const auto root = b.At("/VMC/Ext/Root/Pos");
  ASSERT_EQ(root.size(), 1u);
  EXPECT_EQ(root[0]->args[0].text, "root");
  EXPECT_EQ(root[0]->args[7].number, 1.0);  // identity: the avatar stays at Unity's origin
}

TEST(OscStream, OneBundlePerFrameTimetaggedWithTheCaptureTime) {
  const ik::Figure figure = TestFigure();
  LoopbackUdp listener;
  OscStreamOptions options;
  options.port = listener.port();
  OscStream stream(figure, options);
  lo_timetag now;
  lo_timetag_now(&now);
  std::vector<uint64_t> timetags;
  for (int f = 0; f < 3; ++f) {
    StreamFrame frame = FrameWith(f, 10.0 + 0.25 * f, PoseOf(figure, DyadicDofs(f)));
    if (f == 1) frame.pose.reset();  // not solved: markers only
    stream.Send(frame);
    const DecodedBundle b = ReceiveBundle(&listener);
    timetags.push_back(b.timetag);
    EXPECT_EQ(b.At("/mocap/v1/frame").size(), 1u);
    EXPECT_EQ(b.At("/mocap/v1/marker").size(), 3u);
    EXPECT_EQ(b.At("/VMC/Ext/OK").size(), 1u);
    EXPECT_EQ(b.At("/VMC/Ext/T").size(), 1u);
    EXPECT_EQ(b.At("/mocap/v1/joints").size(), f == 1 ? 0u : 1u);
    EXPECT_EQ(b.At("/VMC/Ext/Bone/Pos").size(), f == 1 ? 0u : figure.segments.size());
    const auto missing = b.At("/mocap/v1/marker")[2];
    EXPECT_TRUE(std::isnan(missing->args[1].number));
    EXPECT_EQ(missing->args[4].number, 2);
  }
  // On the wall clock from the first frame on (now, give or take), then the frames' spacing.
  const uint64_t now_ntp = (uint64_t{now.sec} << 32) | now.frac;
  EXPECT_LT(
      std::abs(static_cast<double>(static_cast<int64_t>(timetags[0] - now_ntp))) / 4294967296.0,
      5.0);
  for (int f = 1; f < 3; ++f)
    EXPECT_NEAR(static_cast<double>(timetags[f] - timetags[f - 1]) / 4294967296.0, 0.25, 1e-9);
}

TEST(OscStream, RigidBodiesGoOutWithTheirPoseStateAndResidual) {
  const ik::Figure figure = TestFigure();
  LoopbackUdp listener;
  OscStreamOptions options;
  options.port = listener.port();
  options.vmc = false;
  OscStream stream(figure, options);
  std::mt19937 rng(12);
  std::normal_distribution<double> normal(0, 1);
  for (int f = 0; f < 5; ++f) {
    StreamFrame frame = FrameWith(f, 0.01 * f, PoseOf(figure, DyadicDofs(f)));
    StreamBody drone;
    drone.name = "drone";
    drone.position = Eigen::Vector3d(normal(rng), normal(rng), 1 + normal(rng));
    const double w = normal(rng), x = normal(rng), y = normal(rng), z = normal(rng);
    drone.rotation = Eigen::Quaterniond(w, x, y, z).normalized();
    drone.state = f % 2 == 0 ? StreamBodyState::kTracked : StreamBodyState::kPredicted;
    drone.residual_mm = 0.25 * f;
    StreamBody box;
    box.name = "box";
    box.state = f == 3 ? StreamBodyState::kAmbiguous : StreamBodyState::kLost;
    frame.bodies = {drone, box};
    stream.Send(frame);
    const DecodedBundle b = ReceiveBundle(&listener);
    const auto bodies = b.At("/mocap/v1/body");
    ASSERT_EQ(bodies.size(), 2u);
    const auto& d = bodies[0]->args;
    ASSERT_EQ(d.size(), 10u);
    EXPECT_EQ(d[0].text, "drone");
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(d[1 + k].number, drone.position[k], 1e-6);
    const Eigen::Quaterniond got(d[4].number, d[5].number, d[6].number, d[7].number);
    EXPECT_LT(AngleBetween(got, drone.rotation), 1e-5);
    EXPECT_EQ(d[8].number, static_cast<int>(drone.state));
    EXPECT_NEAR(d[9].number, drone.residual_mm, 1e-6);
    const auto& l = bodies[1]->args;
    EXPECT_EQ(l[0].text, "box");
    for (int k = 1; k <= 7; ++k)
      EXPECT_TRUE(std::isnan(l[k].number));  // never a body at the origin
    EXPECT_EQ(l[8].number, f == 3 ? 3 : 2);
    EXPECT_TRUE(std::isnan(l[9].number));
  }
}

TEST(OscStream, DofNamesOnConnectThenEverySecond) {
  const ik::Figure figure = TestFigure();
  LoopbackUdp first, late;
  OscStreamOptions options;
  options.port = first.port();
  OscStream stream(figure, options);
  const ik::Pose pose = figure.ZeroPose();
  const double times[] = {0.0, 0.5, 1.0, 1.2, 2.1};
  std::vector<bool> named;
  for (int f = 0; f < 5; ++f) {
    stream.Send(FrameWith(f, times[f], pose));
    const DecodedBundle b = ReceiveBundle(&first);
    const auto names = b.At("/mocap/v1/dof_names");
    named.push_back(!names.empty());
    if (!names.empty()) {
      std::vector<std::string> got;
      for (const Arg& a : names[0]->args) got.push_back(a.text);
      EXPECT_EQ(got, figure.DofNames());
      EXPECT_EQ(&b.messages.front(), names[0]) << "dof_names opens the bundle";
    }
  }
  EXPECT_EQ(named, (std::vector<bool>{true, false, true, false, true}));
  // A destination added later (a subscriber) learns the order with its first bundle.
  EXPECT_TRUE(stream.AddDestination("127.0.0.1", late.port()));
  EXPECT_FALSE(stream.AddDestination("localhost", late.port())) << "the same address twice";
  EXPECT_EQ(stream.num_destinations(), 2);
  stream.Send(FrameWith(5, 2.2, pose));
  EXPECT_EQ(ReceiveBundle(&late).At("/mocap/v1/dof_names").size(), 1u);
  EXPECT_EQ(ReceiveBundle(&first).At("/mocap/v1/dof_names").size(), 1u);
  stream.Send(FrameWith(6, 2.3, pose));
  EXPECT_EQ(ReceiveBundle(&late).At("/mocap/v1/dof_names").size(), 0u);
  EXPECT_TRUE(stream.RemoveDestination("127.0.0.1", late.port()));
  EXPECT_FALSE(stream.RemoveDestination("127.0.0.1", late.port()));
  EXPECT_EQ(stream.num_destinations(), 1);
}

TEST(OscStream, VmcAndMocapAreSwitchable) {
  const ik::Figure figure = TestFigure();
  for (const bool vmc : {false, true}) {
    LoopbackUdp listener;
    OscStreamOptions options;
    options.port = listener.port();
    options.vmc = vmc;
    options.mocap = !vmc;
    OscStream stream(figure, options);
    stream.Send(FrameWith(0, 0.0, figure.ZeroPose()));
    const DecodedBundle b = ReceiveBundle(&listener);
    ASSERT_FALSE(b.messages.empty());
    for (const Message& m : b.messages)
      EXPECT_EQ(m.address.rfind(vmc ? "/VMC/Ext/" : "/mocap/v1/", 0), 0u) << m.address;
  }
}

TEST(OscStream, BadOptionsThrowNamingTheOption) {
  const ik::Figure figure = TestFigure();
  const auto message_of = [](const OscStreamOptions& o,
                             const ik::Figure& f = TestFigure()) -> std::string {
    try {
      OscStream stream(f, o);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  for (const int port : {0, -1, 65536, 70000}) {
    OscStreamOptions o;
    o.port = port;
    EXPECT_NE(message_of(o).find("OscStreamOptions.port"), std::string::npos) << port;
  }
  for (const std::string host : {"", "studio.local", "999.1.2.3", "127.0.0.1 ", "1.2.3.4:9000"}) {
    OscStreamOptions o;
    o.host = host;
    EXPECT_NE(message_of(o).find("OscStreamOptions.host"), std::string::npos) << host;
  }
  OscStreamOptions neither;
  neither.vmc = neither.mocap = false;
  EXPECT_NE(message_of(neither).find("OscStreamOptions.vmc"), std::string::npos);
  EXPECT_EQ(message_of(OscStreamOptions()), "") << "the defaults are valid";
  OscStreamOptions v6;
  v6.host = "::1";
  EXPECT_EQ(message_of(v6), "");

  // A figure with a segment VMC has no bone for: an error unless VMC is off.
  ik::Figure other = figure;
  other.segments[2].name = "tail";
  EXPECT_NE(message_of(OscStreamOptions(), other).find("segment 'tail' has no VMC bone"),
            std::string::npos);
  OscStreamOptions mocap_only;
  mocap_only.vmc = false;
  EXPECT_EQ(message_of(mocap_only, other), "");

  OscStream stream(figure, OscStreamOptions());
  EXPECT_THROW(stream.AddDestination("127.0.0.1", 0), InputError);
  EXPECT_THROW(stream.AddDestination("nowhere", 9000), InputError);
  StreamFrame bad_pose;
  bad_pose.pose = figure.ZeroPose();
  bad_pose.pose->rotation.pop_back();
  EXPECT_THROW(stream.Send(bad_pose), InputError);
  StreamFrame bad_time;
  bad_time.timestamp_s = std::nan("");
  EXPECT_THROW(stream.Send(bad_time), InputError);
}

TEST(OscStream, NobodyListeningIsNotAnError) {
  const ik::Figure figure = TestFigure();
  OscStreamOptions options;
  options.port = FreeUdpPort();
  OscStream stream(figure, options);
  for (int f = 0; f < 10; ++f)
    EXPECT_NO_THROW(stream.Send(FrameWith(f, f / 262.0, figure.ZeroPose())));
  EXPECT_EQ(stream.bundles_sent() + stream.send_failures(), 10);
}

}  // namespace
}  // namespace mocap::stream
