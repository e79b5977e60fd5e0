#include "sim/motion.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

#include "core/error.h"
#include "sim/bvh.h"

namespace mocap::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

Eigen::Quaterniond Rx(double a) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()));
}
Eigen::Quaterniond Ry(double a) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()));
}
Eigen::Quaterniond Rz(double a) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()));
}
double Smooth(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}
double Yaw(const Eigen::Quaterniond& q) {
  const Eigen::Vector3d fwd = q * Eigen::Vector3d::UnitX();
  return std::atan2(fwd.y(), fwd.x());
}

// The figure's pose in named terms; index 0 is the left side, 1 the right.
struct Pose {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  // root (planted clips: feet centre) on the floor
  Eigen::Quaterniond root = Eigen::Quaterniond::Identity();
  double hop = 0.0;        // metres above standing on the floor
  bool plant_feet = true;  // keep the feet's midpoint under xy (false: xy is the pelvis)
  bool clamp = false;      // clamp into joint ranges (user clips; library clips stay inside)
  Eigen::Quaterniond lumbar = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond neck = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond shoulder[2] = {Eigen::Quaterniond::Identity(), Eigen::Quaterniond::Identity()};
  Eigen::Quaterniond hip[2] = {Eigen::Quaterniond::Identity(), Eigen::Quaterniond::Identity()};
  double elbow[2] = {0, 0}, wrist[2] = {0, 0}, knee[2] = {0, 0};
  double ankle_flex[2] = {0, 0}, ankle_inv[2] = {0, 0};
};

Pose Blend(const Pose& a, const Pose& b, double w) {
  Pose p = b;
  p.xy = a.xy + (b.xy - a.xy) * w;
  p.root = a.root.slerp(w, b.root);
  p.hop = a.hop + (b.hop - a.hop) * w;
  p.clamp = a.clamp || b.clamp;
  p.lumbar = a.lumbar.slerp(w, b.lumbar);
  p.neck = a.neck.slerp(w, b.neck);
  for (int s = 0; s < 2; ++s) {
    p.shoulder[s] = a.shoulder[s].slerp(w, b.shoulder[s]);
    p.hip[s] = a.hip[s].slerp(w, b.hip[s]);
    p.elbow[s] = a.elbow[s] + (b.elbow[s] - a.elbow[s]) * w;
    p.wrist[s] = a.wrist[s] + (b.wrist[s] - a.wrist[s]) * w;
    p.knee[s] = a.knee[s] + (b.knee[s] - a.knee[s]) * w;
    p.ankle_flex[s] = a.ankle_flex[s] + (b.ankle_flex[s] - a.ankle_flex[s]) * w;
    p.ankle_inv[s] = a.ankle_inv[s] + (b.ankle_inv[s] - a.ankle_inv[s]) * w;
  }
  return p;
}

// Side sign: +1 for the left limb (along +Y in the start pose), -1 for the right.
double SideSign(int s) { return s == 0 ? 1.0 : -1.0; }

// Arm lowered by `down` from the spread pose, then swung forward by `swing` (about the
// lateral axis), e.g. walking arms.
Eigen::Quaterniond ArmDown(int s, double down, double swing) {
  return Ry(-swing) * Rx(-SideSign(s) * down);
}
// Arm kept horizontal and brought forward by `forward` (beyond 90 deg: across the body),
// then raised by `up`.
Eigen::Quaterniond ArmForward(int s, double forward, double up) {
  return Rz(-SideSign(s) * forward) * Rx(SideSign(s) * up);
}
// Thigh flexed forward by `flex`, abducted by `abd`.
Eigen::Quaterniond Leg(int s, double flex, double abd) { return Ry(-flex) * Rx(SideSign(s) * abd); }

// qpos addresses of the humanoid's joints, resolved once by name.
struct JointLayout {
  int root = 0, lumbar = 0, neck = 0;
  int shoulder[2] = {}, hip[2] = {}, elbow[2] = {}, wrist[2] = {}, knee[2] = {};
  int ankle_flex[2] = {}, ankle_inv[2] = {};
  int sole_sites[4] = {};
  int foot_bodies[2] = {};
  double standing_height = 0.9;

  // `prefix`: the subject's in the model's names (sim/humanoid_model.h's SubjectParts).
  JointLayout(const mjModel* m, const std::string& prefix) {
    auto joint = [m, &prefix](const std::string& name, int type) {
      const int id = mj_name2id(m, mjOBJ_JOINT, (prefix + name).c_str());
      if (id < 0) throw InputError("humanoid model: missing joint '" + name + "'");
      if (m->jnt_type[id] != type)
        throw InputError("humanoid model: joint '" + name + "' has the wrong type");
      return m->jnt_qposadr[id];
    };
    root = joint("root", mjJNT_FREE);
    lumbar = joint("lumbar", mjJNT_BALL);
    neck = joint("neck", mjJNT_BALL);
    const char* side[2] = {"_l", "_r"};
    for (int s = 0; s < 2; ++s) {
      shoulder[s] = joint(std::string("shoulder") + side[s], mjJNT_BALL);
      hip[s] = joint(std::string("hip") + side[s], mjJNT_BALL);
      elbow[s] = joint(std::string("elbow") + side[s], mjJNT_HINGE);
      wrist[s] = joint(std::string("wrist") + side[s], mjJNT_HINGE);
      knee[s] = joint(std::string("knee") + side[s], mjJNT_HINGE);
      ankle_flex[s] = joint(std::string("ankle_flex") + side[s], mjJNT_HINGE);
      ankle_inv[s] = joint(std::string("ankle_inv") + side[s], mjJNT_HINGE);
      const std::string foot = std::string("foot") + side[s];
      foot_bodies[s] = mj_name2id(m, mjOBJ_BODY, (prefix + foot).c_str());
      if (foot_bodies[s] < 0) throw InputError("humanoid model: missing body '" + foot + "'");
      for (int k = 0; k < 2; ++k) {
        const std::string site = std::string(k == 0 ? "heel" : "toe") + side[s] + "_sole";
        sole_sites[2 * s + k] = mj_name2id(m, mjOBJ_SITE, (prefix + site).c_str());
        if (sole_sites[2 * s + k] < 0)
          throw InputError("humanoid model: missing site '" + site + "'");
      }
    }
    standing_height = m->qpos0[root + 2];
  }
};

void PutQuat(double* qpos, int adr, const Eigen::Quaterniond& q) {
  const Eigen::Quaterniond n = q.normalized();
  qpos[adr] = n.w();
  qpos[adr + 1] = n.x();
  qpos[adr + 2] = n.y();
  qpos[adr + 3] = n.z();
}

// Base class of every clip: turns a Pose into qpos with the feet on the floor.
class PoseMotion : public Motion {
 public:
  PoseMotion(const mjModel* m, const std::string& prefix)
      : model_(m), layout_(m, prefix), scratch_(mj_makeData(m)) {}
  ~PoseMotion() override { mj_deleteData(scratch_); }

 protected:
  void ToQpos(const Pose& p, double* qpos) const {
    std::copy(model_->qpos0, model_->qpos0 + model_->nq, qpos);
    const JointLayout& L = layout_;
    qpos[L.root + 0] = p.xy.x();
    qpos[L.root + 1] = p.xy.y();
    qpos[L.root + 2] = L.standing_height;
    PutQuat(qpos, L.root + 3, p.root);
    PutQuat(qpos, L.lumbar, p.lumbar);
    PutQuat(qpos, L.neck, p.neck);
    for (int s = 0; s < 2; ++s) {
      PutQuat(qpos, L.shoulder[s], p.shoulder[s]);
      PutQuat(qpos, L.hip[s], p.hip[s]);
      qpos[L.elbow[s]] = p.elbow[s];
      qpos[L.wrist[s]] = p.wrist[s];
      qpos[L.knee[s]] = p.knee[s];
      qpos[L.ankle_flex[s]] = p.ankle_flex[s];
      qpos[L.ankle_inv[s]] = p.ankle_inv[s];
    }
    if (p.clamp) ClampToJointLimits(model_, qpos);
    // Put the lowest sole on the floor (plus any hop) and, for planted clips, the feet's
    // midpoint under p.xy: the whole figure moves rigidly, so one kinematics pass suffices.
    std::copy(qpos, qpos + model_->nq, scratch_->qpos);
    mj_kinematics(model_, scratch_);
    double lowest = 1e9;
    for (int site : L.sole_sites) lowest = std::min(lowest, scratch_->site_xpos[3 * site + 2]);
    qpos[L.root + 2] += p.hop - lowest;
    if (p.plant_feet) {
      for (int k = 0; k < 2; ++k) {
        double mid = 0;
        for (int s = 0; s < 2; ++s) mid += 0.5 * scratch_->xpos[3 * L.foot_bodies[s] + k];
        qpos[L.root + k] += p.xy[k] - mid;
      }
    }
  }

  const mjModel* model_;
  JointLayout layout_;
  mjData* scratch_;
};

// A procedural clip: a pose as a function of local time, starting at a placement.
class Clip {
 public:
  virtual ~Clip() = default;
  virtual double duration() const = 0;
  virtual Pose At(double t) const = 0;
};

struct Variation {
  double amp = 1.0;    // amplitude multiplier, 0.9 .. 1.1
  double phase = 0.0;  // radians
  int sign = 1;        // mirrored variant
  explicit Variation(uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    amp = 0.9 + 0.2 * u(rng);
    phase = 2 * M_PI * u(rng);
    sign = u(rng) < 0.5 ? 1 : -1;
  }
};

using PoseFn = std::function<Pose(double t, const Pose& start)>;

// A clip defined by a function of time; `start` carries the placement (xy, heading).
class FnClip : public Clip {
 public:
  FnClip(double duration, Pose start, PoseFn fn)
      : duration_(duration), start_(std::move(start)), fn_(std::move(fn)) {}
  double duration() const override { return duration_; }
  Pose At(double t) const override { return fn_(std::clamp(t, 0.0, duration_), start_); }

 private:
  double duration_;
  Pose start_;
  PoseFn fn_;
};

Pose Placed(const Pose& start) {
  Pose p;
  p.xy = start.xy;
  p.root = start.root;
  return p;
}

// The legs, arms and trunk of a walk at `speed` (m/s), `t` s into it; the root is the caller's.
void Gait(double t, double speed, const Variation& var, Pose* p) {
  const double cadence = 0.9 * std::sqrt(std::max(speed, 0.2));  // gait cycles per second
  const double a = var.amp;
  for (int s = 0; s < 2; ++s) {
    const double phi = 2 * M_PI * cadence * t + (s == 0 ? 0.0 : M_PI) + var.phase;
    p->hip[s] = Leg(s, a * (5 + 22 * std::sin(phi)) * kDeg, 2 * kDeg);
    p->knee[s] = a * (6 + 55 * std::pow(std::max(0.0, std::cos(phi + 0.3)), 1.5)) * kDeg;
    p->ankle_flex[s] = 8 * std::sin(phi - 0.5) * kDeg;
    p->shoulder[s] = ArmDown(s, 78 * kDeg, -a * 16 * std::sin(phi) * kDeg);
    p->elbow[s] = (18 + 8 * std::sin(phi)) * kDeg;
  }
  p->lumbar = Rz(4 * std::sin(2 * M_PI * cadence * t + var.phase) * kDeg);
}

PoseFn WalkFn(double speed, const Variation& var) {
  return [speed, var](double t, const Pose& start) {
    // Walk on a circle (it keeps the subject in the volume), turning towards the volume centre.
    const double radius = 0.7;
    const double heading0 = Yaw(start.root);
    const Eigen::Vector2d left(-std::sin(heading0), std::cos(heading0));
    const Eigen::Vector2d c_left = start.xy + radius * left, c_right = start.xy - radius * left;
    const double turn = c_left.norm() <= c_right.norm() ? 1.0 : -1.0;
    const Eigen::Vector2d centre = turn > 0 ? c_left : c_right;
    const Eigen::Vector2d r0 = start.xy - centre;
    const double alpha = std::atan2(r0.y(), r0.x()) + turn * speed * t / radius;
    Pose p;
    p.plant_feet = false;
    p.xy = centre + radius * Eigen::Vector2d(std::cos(alpha), std::sin(alpha));
    p.root = Rz(alpha + turn * M_PI / 2);
    Gait(t, speed, var, &p);
    return p;
  };
}

// Straight ahead along the start heading: far enough, out of the volume and of every camera.
PoseFn WalkLineFn(double speed, const Variation& var) {
  return [speed, var](double t, const Pose& start) {
    const double heading = Yaw(start.root);
    Pose p;
    p.plant_feet = false;
    p.xy = start.xy + speed * t * Eigen::Vector2d(std::cos(heading), std::sin(heading));
    p.root = Rz(heading);
    Gait(t, speed, var, &p);
    return p;
  };
}

PoseFn ArmCirclesFn(double speed, const Variation& var) {
  return [speed, var](double t, const Pose& start) {
    Pose p = Placed(start);
    const double w = 2 * M_PI * 0.7 * speed * t * var.sign + var.phase;
    const double amp = 28 * kDeg * var.amp;
    for (int s = 0; s < 2; ++s) {
      p.shoulder[s] = ArmForward(s, amp * std::sin(w), amp * std::cos(w));
      p.elbow[s] = 5 * kDeg;
    }
    return p;
  };
}

PoseFn SquatFn(double speed, const Variation& var, bool deep) {
  return [speed, var, deep](double t, const Pose& start) {
    Pose p = Placed(start);
    const double freq = (deep ? 0.22 : 0.35) * speed;
    double d = 0.5 * (1 - std::cos(2 * M_PI * freq * t));
    if (deep) d = Smooth(1.6 * d - 0.3);  // dwell at the bottom and the top
    d *= std::min(var.amp, 1.0);
    const double hip = (deep ? 118 : 95) * kDeg, knee = (deep ? 138 : 115) * kDeg;
    const double lumbar = (deep ? 35 : 18) * kDeg;
    p.lumbar = Ry(lumbar * d);
    // The pelvis tips forward over the feet; the thighs' flexion is measured from it.
    p.root = start.root * Ry(10 * kDeg * d);
    for (int s = 0; s < 2; ++s) {
      p.hip[s] = Leg(s, hip * d - 10 * kDeg * d, 6 * kDeg * d);
      p.knee[s] = knee * d;
      p.ankle_flex[s] = -28 * kDeg * d;
      if (deep) {
        p.shoulder[s] = ArmDown(s, 70 * kDeg * d, 55 * kDeg * d);
        p.elbow[s] = 70 * kDeg * d;
      } else {
        p.shoulder[s] = ArmForward(s, 85 * kDeg * d, 0);
      }
    }
    p.neck = Ry(-lumbar * 0.5 * d);
    return p;
  };
}

PoseFn TurnFn(double speed, const Variation& var) {
  return [speed, var](double t, const Pose& start) {
    Pose p = Placed(start);
    const double rate = 90 * kDeg * speed * var.sign;  // rad/s
    p.root = Rz(rate * t) * start.root;
    const double step = 2 * M_PI * 1.4 * speed * t + var.phase;
    for (int s = 0; s < 2; ++s) {
      const double lift = std::max(0.0, std::sin(step + (s == 0 ? 0 : M_PI)));
      p.hip[s] = Leg(s, 18 * kDeg * lift, 3 * kDeg);
      p.knee[s] = 35 * kDeg * lift;
      p.shoulder[s] = ArmDown(s, 45 * kDeg * var.amp, 0);
      p.elbow[s] = 30 * kDeg;
    }
    return p;
  };
}

PoseFn ReachAcrossFn(double speed, const Variation& var) {
  return [speed, var](double t, const Pose& start) {
    Pose p = Placed(start);
    const double cycle = 0.3 * speed * t + var.phase / (2 * M_PI);
    const double phase = cycle - std::floor(cycle);  // first half: right arm reaches left
    const int reacher = phase < 0.5 ? 1 : 0;
    const double d = std::sin(M_PI * std::fmod(phase, 0.5) / 0.5);  // 0 -> 1 -> 0 per reach
    const int other = 1 - reacher;
    // Reaching across: the arm passes forward (90 deg) and on over the other shoulder.
    p.shoulder[reacher] = ArmForward(reacher, (60 + 75 * var.amp) * kDeg * d, 10 * kDeg * d);
    p.elbow[reacher] = 15 * kDeg * d;
    p.shoulder[other] = ArmDown(other, 60 * kDeg * d, 0);
    p.elbow[other] = 20 * kDeg * d;
    // The trunk turns and leans towards the target side.
    const double twist = SideSign(other) * 30 * kDeg * d;
    p.lumbar = Rz(twist) * Ry(15 * kDeg * d);
    p.neck = Rz(twist * 0.7);
    for (int s = 0; s < 2; ++s) p.knee[s] = 10 * kDeg * d, p.hip[s] = Leg(s, 10 * kDeg * d, 0);
    return p;
  };
}

PoseFn JumpingJacksFn(double speed, const Variation& var) {
  return [speed, var](double t, const Pose& start) {
    Pose p = Placed(start);
    const double w = 2 * M_PI * 0.9 * speed * t;
    const double d = 0.5 * (1 - std::cos(w));  // 0: arms down, feet together; 1: spread
    p.hop = 0.05 * var.amp * std::abs(std::sin(w));
    for (int s = 0; s < 2; ++s) {
      // Arms sweep from the sides (80 deg down) to above the head (70 deg up).
      p.shoulder[s] = ArmDown(s, (80 - 150 * d) * kDeg, 0);
      p.elbow[s] = 10 * kDeg;
      p.hip[s] = Leg(s, 4 * kDeg, 13 * kDeg * d * var.amp);
      p.knee[s] = (8 + 20 * p.hop / 0.05) * kDeg;
      p.ankle_flex[s] = 12 * kDeg * p.hop / 0.05;
      p.ankle_inv[s] = -10 * kDeg * d;
    }
    return p;
  };
}

// A range-of-motion trial (for functional joint centres): each leg in turn, lifted a little,
// circles at the hip (flexion and abduction together), while both arms circle at the shoulders.
PoseFn RangeOfMotionFn(double speed, double duration, const Variation& var) {
  return [speed, duration, var](double t, const Pose& start) {
    Pose p = Placed(start);
    const double half = duration / 2;
    const int leg = t < half ? 0 : 1;
    const double local = t < half ? t : t - half;
    // The circle fades in and out over each half so that the legs change over at rest.
    const double env = std::sin(M_PI * std::clamp(local / half, 0.0, 1.0));
    const double w = 2 * M_PI * 0.8 * speed * local + var.phase;
    p.hip[leg] = Leg(leg, env * (30 + 28 * std::sin(w)) * kDeg,
                     env * (18 + 18 * std::cos(w)) * var.amp * kDeg);
    p.knee[leg] = env * 25 * kDeg;
    const double wa = 2 * M_PI * 0.6 * speed * t * var.sign;
    for (int s = 0; s < 2; ++s) {
      p.shoulder[s] = ArmForward(s, 40 * kDeg * std::sin(wa), 40 * kDeg * std::cos(wa));
      p.elbow[s] = 5 * kDeg;
    }
    return p;
  };
}

// A BVH file as a clip: segment orientations retargeted through rest-pose-relative rotations.
class BvhRetarget : public Clip {
 public:
  BvhRetarget(const ClipSpec& spec, const Pose& start, double hip_height);
  double duration() const override { return duration_; }
  Pose At(double t) const override;

 private:
  Pose FramePose(int f) const;
  int Segment(const std::vector<std::string>& names, const std::string& what) const;
  Eigen::Quaterniond Global(int frame, int joint) const;
  BvhClip bvh_;
  std::string file_;
  double duration_ = 0, scale_ = 1;
  Pose start_;
  Eigen::Vector2d origin_xy_ = Eigen::Vector2d::Zero();
  int pelvis_ = -1, chest_ = -1, head_ = -1;
  int upper_arm_[2] = {}, forearm_[2] = {}, hand_[2] = {}, thigh_[2] = {}, shank_[2] = {},
      foot_[2] = {};
};

// BVH files are Y up with the figure facing +Z (X to its left); ours are Z up facing +X.
const Eigen::Matrix3d& OursFromBvh() {
  static const Eigen::Matrix3d c = (Eigen::Matrix3d() << 0, 0, 1, 1, 0, 0, 0, 1, 0).finished();
  return c;
}

int BvhRetarget::Segment(const std::vector<std::string>& names, const std::string& what) const {
  for (const std::string& n : names) {
    const int j = bvh_.FindJoint(n);
    if (j >= 0) return j;
  }
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  throw InputError(file_ + ": no joint for the " + what + " (looked for " + list + ")");
}

BvhRetarget::BvhRetarget(const ClipSpec& spec, const Pose& start, double hip_height)
    : bvh_(LoadBvh(spec.file)), file_(spec.file), start_(start) {
  if (bvh_.frames.empty()) throw InputError(file_ + ": no frames");
  pelvis_ = Segment({"Hips", "hips", "Hip", "pelvis", "Pelvis", "Root"}, "pelvis");
  head_ = Segment({"Head", "head"}, "head");
  const int neck = Segment({"Neck", "neck", "Neck1", "Head"}, "neck");
  chest_ = bvh_.joints[neck].parent >= 0 ? bvh_.joints[neck].parent : pelvis_;
  const char* sides[2] = {"Left", "Right"};
  const char* lower[2] = {"l", "r"};
  for (int s = 0; s < 2; ++s) {
    const std::string S = sides[s], l = lower[s];
    upper_arm_[s] =
        Segment({S + "Arm", S + "UpArm", l + "humerus", S + "UpperArm"}, S + " upper arm");
    forearm_[s] =
        Segment({S + "ForeArm", S + "LowArm", l + "radius", S + "Forearm"}, S + " forearm");
    hand_[s] = Segment({S + "Hand", l + "hand", l + "wrist"}, S + " hand");
    thigh_[s] = Segment({S + "UpLeg", l + "femur", S + "Thigh", S + "UpperLeg"}, S + " thigh");
    shank_[s] =
        Segment({S + "Leg", l + "tibia", S + "Shin", S + "LowLeg", S + "LowerLeg"}, S + " shank");
    foot_[s] = Segment({S + "Foot", l + "foot", S + "Ankle"}, S + " foot");
  }
  if (!(bvh_.frame_time_s > 0)) throw InputError(file_ + ": Frame Time must be positive");
  const double file_length = (bvh_.frames.size() - 1) * bvh_.frame_time_s;
  duration_ = spec.duration_s > 0 ? std::min(spec.duration_s, file_length) : file_length;
  if (duration_ <= 0) throw InputError(file_ + ": needs at least two frames");
  // Scale: the file's hip-to-ankle length in the rest pose onto our hip height.
  scale_ = spec.bvh_scale;
  if (scale_ <= 0) {
    const double leg = bvh_.joints[shank_[0]].offset.norm() + bvh_.joints[foot_[0]].offset.norm();
    if (leg <= 0) throw InputError(file_ + ": zero leg length; give bvh_scale");
    scale_ = (hip_height - 0.08 * hip_height / 0.9) / leg;
  }
  const Eigen::Vector3d root0 = OursFromBvh() * bvh_.LocalTranslation(0, 0) * scale_;
  origin_xy_ = root0.head<2>();
}

Eigen::Quaterniond BvhRetarget::Global(int frame, int joint) const {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  for (int j = joint; j >= 0; j = bvh_.joints[j].parent) q = bvh_.LocalRotation(frame, j) * q;
  const Eigen::Quaterniond c(OursFromBvh());
  return c * q * c.conjugate();
}

// Angle of rotation q about `axis` (the twist of a swing-twist split).
double TwistAbout(const Eigen::Quaterniond& q, const Eigen::Vector3d& axis) {
  const double proj = q.vec().dot(axis);
  return 2 * std::atan2(proj, q.w());
}

Pose BvhRetarget::FramePose(int f) const {
  Pose p;
  p.plant_feet = false;
  p.clamp = true;
  auto rel = [&](int parent, int child) {
    return Global(f, parent).conjugate() * Global(f, child);
  };
  const Eigen::Vector3d root = OursFromBvh() * bvh_.LocalTranslation(f, 0) * scale_;
  p.xy = start_.xy + (root.head<2>() - origin_xy_);
  p.root = Global(f, pelvis_);
  p.lumbar = rel(pelvis_, chest_);
  p.neck = rel(chest_, head_);
  for (int s = 0; s < 2; ++s) {
    const double sign = SideSign(s);
    p.shoulder[s] = rel(chest_, upper_arm_[s]);
    p.hip[s] = rel(pelvis_, thigh_[s]);
    p.elbow[s] = TwistAbout(rel(upper_arm_[s], forearm_[s]), Eigen::Vector3d(0, 0, -sign));
    p.wrist[s] = TwistAbout(rel(forearm_[s], hand_[s]), Eigen::Vector3d(-sign, 0, 0));
    p.knee[s] = TwistAbout(rel(thigh_[s], shank_[s]), Eigen::Vector3d::UnitY());
    const Eigen::Matrix3d a = rel(shank_[s], foot_[s]).toRotationMatrix();
    p.ankle_flex[s] = std::atan2(-a(2, 0), a(0, 0));
    p.ankle_inv[s] = -sign * std::atan2(-a(1, 2), a(1, 1));
  }
  return p;
}

Pose BvhRetarget::At(double t) const {
  const double x = std::clamp(t, 0.0, duration_) / bvh_.frame_time_s;
  const int f0 = std::min(static_cast<int>(x), static_cast<int>(bvh_.frames.size()) - 1);
  const int f1 = std::min(f0 + 1, static_cast<int>(bvh_.frames.size()) - 1);
  return Blend(FramePose(f0), FramePose(f1), x - f0);
}

// The whole capture: clips laid end to end, each starting where the last one ended.
class Sequence : public PoseMotion {
 public:
  Sequence(const mjModel* m, const std::vector<ClipSpec>& specs, const StartPlacement& start,
           const std::string& prefix)
      : PoseMotion(m, prefix) {
    Pose placement;
    placement.xy = start.position;
    placement.root = Rz(start.heading_rad);
    ClipSpec hold{"tpose", kStartPoseHoldS};
    Add(hold, placement);
    for (size_t i = 0; i < specs.size(); ++i) {
      const Clip& last = *clips_.back();
      Pose end = last.At(last.duration());
      Pose next_start = Placed(end);
      next_start.root = Rz(Yaw(end.root));
      Add(specs[i], next_start);
    }
    // Each clip places the body its own way (a walk by its root, a planted clip by the middle
    // of its feet): a clip's root is offset so that it starts where the last one ended.
    offset_.assign(clips_.size(), Eigen::Vector2d::Zero());
    for (size_t k = 1; k < clips_.size(); ++k) {
      const Clip& prev = *clips_[k - 1];
      offset_[k] = offset_[k - 1] + RootXy(prev.At(prev.duration())) - RootXy(clips_[k]->At(0.0));
    }
  }
  double duration_s() const override { return starts_.back() + clips_.back()->duration(); }
  void Sample(double t, double* qpos) const override {
    t = std::clamp(t, 0.0, duration_s());
    size_t k = clips_.size() - 1;
    while (k > 0 && t < starts_[k]) --k;
    const double local = t - starts_[k];
    const Pose p = clips_[k]->At(local);
    const int root = layout_.root;
    if (k > 0 && local < kClipBlendS) {
      // The joints blend as poses; the root's place blends between where each clip puts it
      // (a blend of the poses alone would jump when the two place the body differently).
      const Clip& prev = *clips_[k - 1];
      const Pose from = prev.At(prev.duration());
      const double w = Smooth(local / kClipBlendS);
      const Eigen::Vector2d xy =
          (RootXy(from) + offset_[k - 1]) * (1 - w) + (RootXy(p) + offset_[k]) * w;
      ToQpos(Blend(from, p, w), qpos);
      qpos[root] = xy.x();
      qpos[root + 1] = xy.y();
      return;
    }
    ToQpos(p, qpos);
    qpos[root] += offset_[k].x();
    qpos[root + 1] += offset_[k].y();
  }

 private:
  void Add(const ClipSpec& spec, const Pose& start) {
    const std::string where =
        "motion clip " + std::to_string(clips_.size()) + " (" + spec.type + ")";
    if (spec.type != "bvh" && !(spec.duration_s > 0 && spec.duration_s <= 3600)) {
      throw InputError(where + ": duration_s must be in (0, 3600]");
    }
    if (!(spec.speed > 0.05 && spec.speed <= 5))
      throw InputError(where + ": speed must be in (0.05, 5]");
    const Variation var(spec.seed);
    std::unique_ptr<Clip> clip;
    const double d = spec.duration_s;
    if (spec.type == "tpose") {
      clip = std::make_unique<FnClip>(d, start, [](double, const Pose& s) { return Placed(s); });
    } else if (spec.type == "walk") {
      clip = std::make_unique<FnClip>(d, start, WalkFn(spec.speed, var));
    } else if (spec.type == "walk_line") {
      clip = std::make_unique<FnClip>(d, start, WalkLineFn(spec.speed, var));
    } else if (spec.type == "arm_circles") {
      clip = std::make_unique<FnClip>(d, start, ArmCirclesFn(spec.speed, var));
    } else if (spec.type == "squat") {
      clip = std::make_unique<FnClip>(d, start, SquatFn(spec.speed, var, false));
    } else if (spec.type == "crouch") {
      clip = std::make_unique<FnClip>(d, start, SquatFn(spec.speed, var, true));
    } else if (spec.type == "turn") {
      clip = std::make_unique<FnClip>(d, start, TurnFn(spec.speed, var));
    } else if (spec.type == "reach_across") {
      clip = std::make_unique<FnClip>(d, start, ReachAcrossFn(spec.speed, var));
    } else if (spec.type == "jumping_jacks") {
      clip = std::make_unique<FnClip>(d, start, JumpingJacksFn(spec.speed, var));
    } else if (spec.type == "range_of_motion") {
      clip = std::make_unique<FnClip>(d, start, RangeOfMotionFn(spec.speed, d, var));
    } else if (spec.type == "bvh") {
      if (spec.file.empty()) throw InputError(where + ": bvh clips need 'file'");
      clip = std::make_unique<BvhRetarget>(spec, start, layout_.standing_height);
    } else {
      std::string known;
      for (const std::string& n : ProceduralClipTypes()) known += n + ", ";
      throw InputError(where + ": unknown motion type '" + spec.type + "' (known: " + known +
                       "bvh)");
    }
    starts_.push_back(clips_.empty() ? 0.0 : starts_.back() + clips_.back()->duration());
    clips_.push_back(std::move(clip));
  }

  // Where a pose puts the root (before the clip's offset).
  Eigen::Vector2d RootXy(const Pose& p) const {
    ToQpos(p, root_scratch_.data());
    return {root_scratch_[layout_.root], root_scratch_[layout_.root + 1]};
  }

  std::vector<std::unique_ptr<Clip>> clips_;
  std::vector<double> starts_;
  std::vector<Eigen::Vector2d> offset_;  // (clips) added to each clip's root xy
  mutable std::vector<double> root_scratch_ = std::vector<double>(model_->nq);
};

// Rotation angle of a unit quaternion stored w, x, y, z.
double BallAngle(const double* q) {
  const double v = std::sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  return 2 * std::atan2(v, std::abs(q[0]));
}

}  // namespace

std::vector<std::string> ProceduralClipTypes() {
  return {"tpose", "walk",         "walk_line", "arm_circles",   "squat",
          "turn",  "reach_across", "crouch",    "jumping_jacks", "range_of_motion"};
}

std::unique_ptr<Motion> MakeMotionSequence(const mjModel* model, const std::vector<ClipSpec>& clips,
                                           const StartPlacement& start,
                                           const std::string& name_prefix) {
  return std::make_unique<Sequence>(model, clips, start, name_prefix);
}

namespace {

// Several subjects' motions at once: each samples the whole configuration, of which its
// subject's span is kept.
class Together : public Motion {
 public:
  Together(int nq, std::vector<std::unique_ptr<Motion>> motions, std::vector<QposSpan> spans)
      : motions_(std::move(motions)), spans_(std::move(spans)), scratch_(nq) {
    MOCAP_CHECK(!motions_.empty() && motions_.size() == spans_.size());
    for (const auto& m : motions_) duration_ = std::max(duration_, m->duration_s());
  }
  double duration_s() const override { return duration_; }
  void Sample(double t, double* qpos) const override {
    for (size_t k = 0; k < motions_.size(); ++k) {
      motions_[k]->Sample(t, k == 0 ? qpos : scratch_.data());
      if (k > 0)
        std::copy_n(scratch_.begin() + spans_[k].first, spans_[k].count, qpos + spans_[k].first);
    }
  }

 private:
  std::vector<std::unique_ptr<Motion>> motions_;
  std::vector<QposSpan> spans_;
  double duration_ = 0;
  mutable std::vector<double> scratch_;
};

}  // namespace

std::unique_ptr<Motion> PlayTogether(int nq, std::vector<std::unique_ptr<Motion>> motions,
                                     std::vector<QposSpan> spans) {
  if (motions.size() == 1) return std::move(motions[0]);
  return std::make_unique<Together>(nq, std::move(motions), std::move(spans));
}

double JointLimitViolation(const mjModel* m, const double* qpos) {
  double worst = 0;
  for (int j = 0; j < m->njnt; ++j) {
    if (!m->jnt_limited[j]) continue;
    const double* q = qpos + m->jnt_qposadr[j];
    const double lo = m->jnt_range[2 * j], hi = m->jnt_range[2 * j + 1];
    if (m->jnt_type[j] == mjJNT_HINGE || m->jnt_type[j] == mjJNT_SLIDE) {
      worst = std::max({worst, lo - q[0], q[0] - hi});
    } else if (m->jnt_type[j] == mjJNT_BALL) {
      worst = std::max(worst, BallAngle(q) - hi);
    }
  }
  return worst;
}

double ClampToJointLimits(const mjModel* m, double* qpos) {
  const double worst = JointLimitViolation(m, qpos);
  for (int j = 0; j < m->njnt; ++j) {
    if (!m->jnt_limited[j]) continue;
    double* q = qpos + m->jnt_qposadr[j];
    const double lo = m->jnt_range[2 * j], hi = m->jnt_range[2 * j + 1];
    if (m->jnt_type[j] == mjJNT_HINGE || m->jnt_type[j] == mjJNT_SLIDE) {
      q[0] = std::clamp(q[0], lo, hi);
    } else if (m->jnt_type[j] == mjJNT_BALL) {
      const double angle = BallAngle(q);
      if (angle > hi) {
        Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
        if (quat.w() < 0) quat.coeffs() *= -1;
        Eigen::AngleAxisd aa(quat);
        aa.angle() = hi;
        const Eigen::Quaterniond c(aa);
        q[0] = c.w(), q[1] = c.x(), q[2] = c.y(), q[3] = c.z();
      }
    }
  }
  return worst;
}

}  // namespace mocap::sim
