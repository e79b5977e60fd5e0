#include "sim/calibration_motion.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

#include "core/error.h"

namespace mocap::sim {
namespace {

// Where a parked tool waits: under the floor, hidden from every camera.
const Eigen::Vector3d kParked(0, 0, -2);
// The wand's centre stays this far inside the volume's wall and floor/ceiling, so that the
// whole wand (0.5 m) stays in the volume whatever its direction.
constexpr double kPathRadiusM = 1.25;
constexpr double kPathMidHeightM = 1.0;
constexpr double kPathHalfHeightM = 0.72;
// Position of the wand's centre along its axis (the markers span 0 .. 0.5 m on +X).
constexpr double kWandCentreM = 0.25;

class CalibrationMotion : public Motion {
 public:
  CalibrationMotion(int wand_adr, int lframe_adr, int nq, const CalibrationMotionSpec& spec)
      : wand_adr_(wand_adr), lframe_adr_(lframe_adr), nq_(nq), spec_(spec) {
    std::mt19937_64 rng(spec.seed);
    std::uniform_real_distribution<double> phase(0, 2 * M_PI), tempo(0.9, 1.1);
    // Incommensurate tempos so that the path does not repeat within a session.
    const double base[5] = {0.19, 0.25, 0.38, 0.30, 0.23};  // Hz: x, y, z, azimuth, elevation
    for (int i = 0; i < 5; ++i) {
      freq_[i] = 2 * M_PI * base[i] * tempo(rng) * spec.speed;
      phase_[i] = phase(rng);
    }
  }

  double duration_s() const override {
    return spec_.lframe_s + kCalibrationPhaseGapS + spec_.wand_s;
  }

  void Sample(double t, double* qpos) const override {
    t = std::clamp(t, 0.0, duration_s());
    std::fill(qpos, qpos + nq_, 0.0);
    const bool lframe_phase = t < spec_.lframe_s;
    const double tau = t - spec_.lframe_s - kCalibrationPhaseGapS;
    Place(lframe_adr_, lframe_phase ? Eigen::Vector3d::Zero() : kParked,
          Eigen::Quaterniond::Identity(), qpos);
    if (tau < 0) {
      Place(wand_adr_, kParked, Eigen::Quaterniond::Identity(), qpos);
      return;
    }
    Eigen::Vector2d xy(kPathRadiusM * std::sin(freq_[0] * tau + phase_[0]),
                       kPathRadiusM * std::sin(freq_[1] * tau + phase_[1]));
    if (xy.norm() > kPathRadiusM) xy *= kPathRadiusM / xy.norm();  // the volume is round
    const Eigen::Vector3d centre(
        xy.x(), xy.y(), kPathMidHeightM + kPathHalfHeightM * std::sin(freq_[2] * tau + phase_[2]));
    const double azimuth = freq_[3] * tau + phase_[3];
    const double elevation = 1.0 * std::sin(freq_[4] * tau + phase_[4]);  // up to 57 deg
    const Eigen::Quaterniond q = Eigen::AngleAxisd(azimuth, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(-elevation, Eigen::Vector3d::UnitY());
    Place(wand_adr_, centre - q * Eigen::Vector3d(kWandCentreM, 0, 0), q, qpos);
  }

 private:
  static void Place(int adr, const Eigen::Vector3d& p, const Eigen::Quaterniond& q, double* qpos) {
    for (int k = 0; k < 3; ++k) qpos[adr + k] = p[k];
    qpos[adr + 3] = q.w();
    qpos[adr + 4] = q.x();
    qpos[adr + 5] = q.y();
    qpos[adr + 6] = q.z();
  }
  int wand_adr_, lframe_adr_, nq_;
  CalibrationMotionSpec spec_;
  double freq_[5], phase_[5];
};

int FreeJointAdr(const mjModel* m, const char* name) {
  const int j = mj_name2id(m, mjOBJ_JOINT, name);
  if (j < 0 || m->jnt_type[j] != mjJNT_FREE) {
    throw InputError(std::string("calibration motion: the model has no free joint '") + name +
                     "' (build it with the calibration tools)");
  }
  return m->jnt_qposadr[j];
}

}  // namespace

std::string CalibrationMotionSpec::Validate() const {
  if (!(lframe_s > 0 && lframe_s <= 60)) return "lframe_s must be in (0, 60]";
  if (!(wand_s > 0 && wand_s <= 600)) return "wand_s must be in (0, 600]";
  if (!(speed > 0.05 && speed <= 3)) return "speed must be in (0.05, 3]";
  return "";
}

std::unique_ptr<Motion> MakeCalibrationMotion(const mjModel* model,
                                              const CalibrationMotionSpec& spec) {
  const std::string problem = spec.Validate();
  if (!problem.empty()) throw InputError("calibration motion: " + problem);
  return std::make_unique<CalibrationMotion>(FreeJointAdr(model, "wand_free"),
                                             FreeJointAdr(model, "lframe_free"), model->nq, spec);
}

}  // namespace mocap::sim
