// Calibration pieces on synthetic data (fast, no rendering): residual gradients, the tools'
// labeling, triangulation, and whole calibrations of exactly known rigs from projected wand
// poses with Gaussian pixel noise, including the ways a camera can fail.

#include "recon/calibration.h"

#include <ceres/manifold.h>
#include <ceres/product_manifold.h>
#include <ceres/sphere_manifold.h>
#include <gtest/gtest.h>

#include <memory>
#include <random>

#include "core/error.h"
#include "core/random_draws.h"
#include "recon/calibration_residuals.h"
#include "recon/triangulation.h"
#include "sim/studio.h"
#include "sim/test_support.h"

namespace mocap::recon {
namespace {

CalibrationTools Tools() {
  const std::string path = sim::RepoRoot() + "/models/calibration_tools.yaml";
  return CalibrationTools::FromMarkerSet(MarkerSet::Load(path), path);
}

Camera BrownConrady(int w, int h) {
  return {BrownConradyModel::kId, w, h, {748, 752, 258, 252, -0.08, 0.02, 0.0005, -0.0003, 0.001}};
}

// Parameters of every camera model worth probing.
std::vector<Camera> ProbeCameras() {
  return {{PixelRadialModel::kId, 512, 512, {751, 749, 256.5, 254.0, 3.9e-8}},
          BrownConrady(512, 512)};
}

// Worst relative error between a cost function's Jacobians (each block in its tangent space)
// and central differences. Our own check rather than ceres::GradientChecker: its Ridders steps
// start at a fraction of the value and misjudge k1 (4e-8 px^-2 beside 750 px focal lengths).
// Steps: along a manifold's tangent directions 1e-6; along a Euclidean coordinate, the step that
// moves the residual by about 1e-4 px (coordinates differ by 10 orders of magnitude).
double WorstJacobianError(const ceres::CostFunction& cost, std::vector<std::vector<double>> x,
                          const std::vector<const ceres::Manifold*>& manifolds) {
  const int nr = cost.num_residuals();
  const size_t nb = x.size();
  std::vector<const double*> params(nb);
  for (size_t b = 0; b < nb; ++b) params[b] = x[b].data();
  std::vector<std::vector<double>> jac(nb);
  std::vector<double*> jac_ptrs(nb);
  for (size_t b = 0; b < nb; ++b) {
    jac[b].resize(nr * x[b].size());
    jac_ptrs[b] = jac[b].data();
  }
  std::vector<double> r(nr), rp(nr), rm(nr);
  EXPECT_TRUE(cost.Evaluate(params.data(), r.data(), jac_ptrs.data()));
  double worst = 0;
  for (size_t b = 0; b < nb; ++b) {
    const int n = static_cast<int>(x[b].size());
    const ceres::Manifold* m = manifolds[b];
    const int t = m != nullptr ? m->TangentSize() : n;
    // Analytic tangent Jacobian: J (nr x n) * PlusJacobian (n x t).
    Eigen::MatrixXd plus_jac = Eigen::MatrixXd::Identity(n, t);
    if (m != nullptr) {
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> pj(n, t);
      m->PlusJacobian(x[b].data(), pj.data());
      plus_jac = pj;
    }
    const Eigen::MatrixXd ja =
        Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
            jac[b].data(), nr, n) *
        plus_jac;
    const std::vector<double> x0 = x[b];
    for (int j = 0; j < t; ++j) {
      const double column_scale = ja.col(j).cwiseAbs().maxCoeff();
      const double h = m != nullptr || column_scale == 0 ? 1e-6 : 1e-4 / column_scale;
      Eigen::VectorXd delta = Eigen::VectorXd::Zero(t);
      for (int sign : {1, -1}) {
        delta[j] = sign * h;
        if (m != nullptr) {
          m->Plus(x0.data(), delta.data(), x[b].data());
        } else {
          x[b] = x0;
          x[b][j] += sign * h;
        }
        EXPECT_TRUE(cost.Evaluate(params.data(), sign > 0 ? rp.data() : rm.data(), nullptr));
      }
      x[b] = x0;
      for (int i = 0; i < nr; ++i) {
        const double numeric = (rp[i] - rm[i]) / (2 * h);
        const double err =
            std::abs(numeric - ja(i, j)) / (std::abs(ja(i, j)) + 1e-4 * column_scale + 1e-12);
        worst = std::max(worst, err);
      }
    }
  }
  return worst;
}

TEST(CalibrationResiduals, GradientsMatchNumericDifferentiation) {
  ceres::QuaternionManifold quaternion;
  ceres::ProductManifold<ceres::EuclideanManifold<3>, ceres::SphereManifold<3>> wand{
      ceres::EuclideanManifold<3>(), ceres::SphereManifold<3>()};
  const Rigid3d pose = sim::LookAt({3.5, 2.0, 3.0}, {0.1, -0.2, 1.0});
  const std::vector<double> q = {pose.rotation.w(), pose.rotation.x(), pose.rotation.y(),
                                 pose.rotation.z()};
  const std::vector<double> t = {pose.translation.x(), pose.translation.y(), pose.translation.z()};
  const Eigen::Vector3d dir = Eigen::Vector3d(0.3, -0.8, 0.4).normalized();
  const std::vector<double> w = {0.2, -0.3, 1.1, dir.x(), dir.y(), dir.z()};
  for (const Camera& cam : ProbeCameras()) {
    SCOPED_TRACE(CameraModelName(cam.model_id));
    for (double offset : {0.0, 0.18, 0.5}) {
      std::unique_ptr<ceres::CostFunction> cost(
          MakeWandReprojectionCost(cam.model_id, {300, 200}, offset));
      ASSERT_NE(cost, nullptr);
      EXPECT_LT(
          WorstJacobianError(*cost, {cam.params, q, t, w}, {nullptr, &quaternion, nullptr, &wand}),
          1e-5)
          << "offset " << offset;
    }
    std::unique_ptr<ceres::CostFunction> known(
        MakeKnownPointReprojectionCost(cam.model_id, {250, 260}, {0.35, 0, 0.03}));
    EXPECT_LT(WorstJacobianError(*known, {cam.params, q, t}, {nullptr, &quaternion, nullptr}),
              1e-5);
  }
}

TEST(CalibrationResiduals, UnknownModelHasNoCost) {
  EXPECT_EQ(MakeWandReprojectionCost(99, {0, 0}, 0.1), nullptr);
  EXPECT_EQ(MakeKnownPointReprojectionCost(99, {0, 0}, {0, 0, 0}), nullptr);
}

TEST(CalibrationTools, ReadFromTheMarkerSetFile) {
  const CalibrationTools tools = Tools();
  EXPECT_DOUBLE_EQ(tools.wand_length_m(), 0.5);
  EXPECT_DOUBLE_EQ(tools.wand_offsets_m[1], 0.18);
  EXPECT_DOUBLE_EQ(tools.lframe_m[2].x(), 0.8);
  EXPECT_DOUBLE_EQ(tools.lframe_m[3].y(), 0.5);
  MarkerSet bad = MarkerSet::Load(sim::RepoRoot() + "/models/calibration_tools.yaml");
  bad.markers.erase(bad.markers.begin() + 1);
  try {
    CalibrationTools::FromMarkerSet(bad, "tools.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tools.yaml: calibration tools need marker W1"),
              std::string::npos)
        << e.what();
  }
}

std::vector<ImagePoint> Points(std::vector<Eigen::Vector2d> px) {
  std::vector<ImagePoint> out;
  for (const auto& p : px) out.push_back({p, false});
  return out;
}

TEST(CalibrationTools, LabelsTheWandWhateverTheOrderAndRejectsWhatIsNotIt) {
  const CalibrationTools tools = Tools();
  const Eigen::Vector2d a(100, 100), dir = Eigen::Vector2d(3, 1).normalized();
  const Eigen::Vector2d w0 = a, w1 = a + 0.18 / 0.5 * 80 * dir, w2 = a + 80 * dir;
  for (const auto& order :
       std::vector<std::vector<Eigen::Vector2d>>{{w0, w1, w2}, {w2, w1, w0}, {w1, w2, w0}}) {
    const auto labels = LabelWand(Points(order), tools);
    ASSERT_TRUE(labels);
    EXPECT_LT(((*labels)[0] - w0).norm(), 1e-12);
    EXPECT_LT(((*labels)[1] - w1).norm(), 1e-12);
    EXPECT_LT(((*labels)[2] - w2).norm(), 1e-12);
  }
  EXPECT_FALSE(LabelWand(Points({w0, w2}), tools));                               // two points
  EXPECT_FALSE(LabelWand(Points({w0, w1, w2, {400, 400}}), tools));               // a fourth
  EXPECT_FALSE(LabelWand(Points({w0, w1 + Eigen::Vector2d(-3, 9), w2}), tools));  // bent
  EXPECT_FALSE(LabelWand(Points({w0, a + 40 * dir, w2}), tools));  // symmetric: which end?
  EXPECT_FALSE(
      LabelWand(Points({w0, a + 0.36 * 15 * dir, a + 15 * dir}), tools));  // too short to trust
  std::vector<ImagePoint> merged = Points({w0, w1, w2});
  merged[1].merged = true;
  EXPECT_FALSE(LabelWand(merged, tools));
}

TEST(CalibrationTools, LabelsTheLFrame) {
  const CalibrationTools tools = Tools();
  // The L-frame seen from above, turned and scaled (pixels = 200 px per metre).
  const double c = std::cos(0.7), s = std::sin(0.7);
  std::vector<Eigen::Vector2d> px;
  for (const Eigen::Vector3d& p : tools.lframe_m)
    px.push_back(Eigen::Vector2d(250, 250) +
                 200 * Eigen::Vector2d(c * p.x() - s * p.y(), s * p.x() + c * p.y()));
  const auto labels = LabelLFrame(Points({px[2], px[3], px[0], px[1]}), tools);
  ASSERT_TRUE(labels);
  for (int k = 0; k < 4; ++k) EXPECT_LT(((*labels)[k] - px[k]).norm(), 1e-12) << k;
  EXPECT_FALSE(LabelLFrame(Points({px[0], px[1], px[2]}), tools));
  EXPECT_FALSE(LabelLFrame(Points({px[0], px[1], px[2], px[1] + Eigen::Vector2d(1, 1)}), tools));
}

TEST(Triangulation, ExactForNoiselessViewsAndRefusesOneViewOrOneLine) {
  const recon::Rig rig = sim::MakeRingRig({});
  const Eigen::Vector3d x(0.3, -0.4, 1.2);
  std::vector<PointView> views;
  for (const RigCamera& c : rig.cameras) views.push_back({&c, *c.Project(x)});
  const auto p = TriangulateDlt(views);
  ASSERT_TRUE(p);
  EXPECT_LT((*p - x).norm(), 1e-9);
  EXPECT_FALSE(TriangulateDlt({views[0]}));
  // Two rays along one line (the same camera twice) leave the point anywhere on it.
  EXPECT_FALSE(TriangulateDlt({views[0], views[0]}));
  EXPECT_NEAR(RayDistance(rig.cameras[0], views[0].pixel, x), 0, 1e-9);
  EXPECT_NEAR(RayDistance(rig.cameras[0], views[0].pixel, x + Eigen::Vector3d(0, 0, 0.01)), 0.01,
              0.003);
}

// A synthetic session: the L-frame for 20 frames, then `wand_frames` random wand poses in the
// volume, projected by `truth` with Gaussian pixel noise.
std::vector<ObservationFrame> Synthesize(const Rig& truth, const CalibrationTools& tools,
                                         int wand_frames, double noise_px, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<ObservationFrame> frames;
  auto add = [&](const std::vector<Eigen::Vector3d>& points) {
    ObservationFrame f;
    f.frame_id = static_cast<int64_t>(frames.size());
    f.cameras.resize(truth.cameras.size());
    for (size_t c = 0; c < truth.cameras.size(); ++c) {
      const Camera& cam = truth.cameras[c].intrinsics;
      std::vector<ImagePoint> seen;
      for (const Eigen::Vector3d& p : points) {
        const auto px = truth.cameras[c].Project(p);
        if (!px || px->x() < 2 || px->y() < 2 || px->x() > cam.width - 3 ||
            px->y() > cam.height - 3)
          continue;
        seen.push_back({*px + noise_px * Draw2(g, rng), false});
      }
      if (seen.size() == points.size()) f.cameras[c] = seen;
    }
    frames.push_back(f);
  };
  for (int i = 0; i < 20; ++i) add({tools.lframe_m.begin(), tools.lframe_m.end()});
  for (int i = 0; i < wand_frames; ++i) {
    const double r = 1.25 * std::sqrt(u(rng)), a = 2 * M_PI * u(rng);
    const Eigen::Vector3d centre(r * std::cos(a), r * std::sin(a), 0.3 + 1.4 * u(rng));
    const double az = 2 * M_PI * u(rng), el = (u(rng) - 0.5) * 2.0;
    const Eigen::Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    std::vector<Eigen::Vector3d> markers;
    for (double o : tools.wand_offsets_m) markers.push_back(centre + (o - 0.25) * d);
    add(markers);
  }
  return frames;
}

sim::RingRigOptions SpreadRig() {
  sim::RingRigOptions o;
  o.focal_spread = 0.01;
  o.principal_spread_px = 3;
  o.k1_spread = 0.1;
  o.aim_spread_m = 0.1;
  o.seed = 3;
  return o;
}

// A synthetic session of `truth`, to be calibrated from `initial`.
CalibrationInput SyntheticInput(const Rig& initial, const Rig& truth, int wand_frames,
                                uint64_t seed) {
  CalibrationInput in;
  in.initial = initial;
  in.tools = Tools();
  in.frames = Synthesize(truth, in.tools, wand_frames, 0.02, seed);
  return in;
}

void ExpectAccurate(const CalibrationResult& r, const Rig& truth, size_t expected_cameras) {
  ASSERT_EQ(r.rig.cameras.size(), expected_cameras);
  EXPECT_EQ(r.world_frame, "lframe");
  for (const CameraError& e : CompareWithTruth(r.rig, truth)) {
    SCOPED_TRACE(e.name);
    EXPECT_LE(e.center_error_mm, 2.0);
    EXPECT_LE(e.rotation_error_deg, 0.05);
    EXPECT_LE(e.focal_error_pct, 0.1);
    EXPECT_LE(e.distortion_error_pct, 5.0);
  }
}

// A rig moved as a whole: the turn and the shift come back, and the shape is exact. One camera
// of a ring of n moved on its own shows in the shape, never beyond how far it moved, and no
// less than 1 - 3/n of it: the similarity's shift takes up 1/n of the move; of an up-down move
// the tilts about the ring's two level axes take 2/n more (the worst), of one along or across
// the ring the turn about the vertical or the scale 1/n more (the worst of 200 draws per n, 4
// to 16 cameras, was 1 - 3/n to the third digit).
TEST(CompareWorldPlacement, SeparatesTheRigsPlaceInTheWorldFromItsShape) {
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> unit(-1, 1);
  auto random_vector = [&] {  // drawn in order: the same on every compiler
    const double x = unit(rng), y = unit(rng), z = unit(rng);
    return Eigen::Vector3d(x, y, z);
  };
  for (int trial = 0; trial < 26; ++trial) {
    SCOPED_TRACE(trial);
    sim::RingRigOptions o = SpreadRig();
    o.seed = trial;
    o.cameras = 4 + trial % 13;
    const Rig truth = sim::MakeRingRig(o);
    const double angle_deg = 0.01 + 0.99 * std::abs(unit(rng));
    Rigid3d world_moved;  // true world from the estimated rig's world
    world_moved.rotation = Eigen::AngleAxisd(angle_deg * M_PI / 180, random_vector().normalized());
    world_moved.translation = 0.005 * random_vector();
    Rig estimated = truth;
    for (RigCamera& c : estimated.cameras) c.cam_from_world = c.cam_from_world * world_moved;
    const std::optional<WorldPlacementError> placed = CompareWorldPlacement(estimated, truth);
    ASSERT_TRUE(placed.has_value());
    EXPECT_NEAR(placed->rotation_deg, angle_deg, 1e-6);
    EXPECT_NEAR(placed->translation_mm, 1000 * world_moved.translation.norm(), 1e-6);
    EXPECT_NEAR(placed->scale_error_pct, 0, 1e-9);
    EXPECT_LT(placed->shape_error_mm_max, 1e-6);

    const Eigen::Vector3d moved_mm = 3 * random_vector();
    RigCamera& one = estimated.cameras[trial % estimated.cameras.size()];
    one.cam_from_world.translation -= one.cam_from_world.rotation * (moved_mm / 1000);
    const double shape = CompareWorldPlacement(estimated, truth)->shape_error_mm_max;
    EXPECT_GE(shape, (1 - 3.0 / o.cameras - 0.01) * moved_mm.norm());
    EXPECT_LE(shape, moved_mm.norm() + 1e-6);
  }
  Rig two = sim::MakeRingRig(SpreadRig());
  two.cameras.resize(2);
  EXPECT_FALSE(CompareWorldPlacement(two, two).has_value());
}

TEST(WandCalibrationSynthetic, RecoversAnExactlyKnownRig) {
  const Rig truth = sim::MakeRingRig(SpreadRig());
  CalibrationInput in = SyntheticInput(sim::MakeRingRig({}), truth, 500, 1);
  const CalibrationResult r = CalibrateRig(in);
  ExpectAccurate(r, truth, 6);
  EXPECT_NEAR(r.reprojection_rms_px, 0.02 * std::sqrt(2.0), 0.005);  // 2D RMS of the noise
  EXPECT_NEAR(r.wand_length_mean_mm, 500, 0.1);
  EXPECT_LT(r.lframe_residual_mm, 0.5);
}

TEST(WandCalibrationSynthetic, CalibratesBrownConradyCameras) {
  Rig truth = sim::MakeRingRig(SpreadRig());
  Rig initial = sim::MakeRingRig({});
  for (size_t c = 0; c < truth.cameras.size(); ++c) {
    truth.cameras[c].intrinsics = BrownConrady(512, 512);
    truth.cameras[c].intrinsics.params[4] *= 1 + 0.05 * static_cast<double>(c);
    initial.cameras[c].intrinsics = {
        BrownConradyModel::kId, 512, 512, {750, 750, 255.5, 255.5, 0, 0, 0, 0, 0}};
  }
  CalibrationInput in = SyntheticInput(initial, truth, 800, 2);
  const CalibrationResult r = CalibrateRig(in);
  ASSERT_EQ(r.rig.cameras.size(), 6u);
  for (const CameraError& e : CompareWithTruth(r.rig, truth)) {
    SCOPED_TRACE(e.name);
    EXPECT_LE(e.center_error_mm, 2.0);
    EXPECT_LE(e.rotation_error_deg, 0.05);
    EXPECT_LE(e.focal_error_pct, 0.1);
  }
  // k1 is what a user checks; k2, k3 and the tangential terms trade off against each other.
  for (size_t c = 0; c < truth.cameras.size(); ++c) {
    EXPECT_NEAR(r.rig.cameras[c].intrinsics.params[4] / truth.cameras[c].intrinsics.params[4], 1.0,
                0.05);
  }
}

TEST(WandCalibrationSynthetic, CameraWhoseViewsDisagreeIsNamedAsDiverged) {
  const CalibrationTools tools = Tools();
  const Rig truth = sim::MakeRingRig(SpreadRig());
  CalibrationInput in = SyntheticInput(truth, truth, 400, 4);
  in.use_initial_poses = true;
  // cam3 sees another session's wand (its images match none of the others' frames).
  const std::vector<ObservationFrame> other = Synthesize(truth, tools, 400, 0.02, 99);
  for (size_t f = 0; f < in.frames.size(); ++f) in.frames[f].cameras[3] = other[f].cameras[3];
  const CalibrationResult r = CalibrateRig(in);
  EXPECT_FALSE(r.cameras[3].calibrated);
  EXPECT_NE(r.cameras[3].problem.find("diverged"), std::string::npos) << r.cameras[3].problem;
  ExpectAccurate(r, truth, 5);
}

TEST(WandCalibrationSynthetic, CameraThatSharesTooFewFramesWithAnyOtherIsNamed) {
  const Rig truth = sim::MakeRingRig(SpreadRig());
  CalibrationInput in = SyntheticInput(sim::MakeRingRig({}), truth, 500, 5);
  // cam5 keeps the wand in 100 frames, but in each of them only one other camera keeps it too,
  // a different one each time: no pair reaches 30 shared frames.
  int kept = 0;
  for (size_t f = 20; f < in.frames.size(); ++f) {
    ObservationFrame& fr = in.frames[f];
    if (fr.cameras[5].empty()) continue;
    if (kept >= 100 || f % 2 != 0) {
      fr.cameras[5].clear();
      continue;
    }
    const int partner = kept % 5;
    if (fr.cameras[partner].empty()) {
      fr.cameras[5].clear();
      continue;
    }
    for (int c = 0; c < 5; ++c) {
      if (c != partner) fr.cameras[c].clear();
    }
    ++kept;
  }
  ASSERT_EQ(kept, 100);
  const CalibrationResult r = CalibrateRig(in);
  EXPECT_FALSE(r.cameras[5].calibrated);
  EXPECT_NE(r.cameras[5].problem.find("shares too few wand frames"), std::string::npos)
      << r.cameras[5].problem;
  ExpectAccurate(r, truth, 5);
}

TEST(WandCalibrationSynthetic, BadInputIsAClearError) {
  const Rig truth = sim::MakeRingRig({});
  CalibrationInput in = SyntheticInput(truth, truth, 50, 6);
  auto error_of = [](const CalibrationInput& input,
                     const CalibrationOptions& options = {}) -> std::string {
    try {
      CalibrateRig(input, options);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error_of(in).find(
                "too few wand frames: the wand was seen by two or more cameras in 50 of 70 frames"),
            std::string::npos)
      << error_of(in);
  CalibrationOptions bad;
  bad.threads = 0;
  EXPECT_NE(error_of(in, bad).find("threads"), std::string::npos);
  in.initial.cameras[1].intrinsics.params.pop_back();
  EXPECT_NE(error_of(in).find("camera cam1: model PIXEL_RADIAL needs 5 parameters"),
            std::string::npos)
      << error_of(in);
  in.initial.cameras.clear();
  EXPECT_NE(error_of(in).find("no cameras"), std::string::npos);
}

}  // namespace
}  // namespace mocap::recon
