#include "solve/define_body.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "core/error.h"
#include "core/random_draws.h"
#include "recon/test_rigid_bodies.h"

namespace mocap::solve {
namespace {

// A take of a random four-marker body turning and moving, beside a subject's marker, labeled
// B1..B4 and LASI; a tenth of the body's samples filled (not measured), a tenth missing.
struct Take {
  recon::RigidBodyDefinition body;
  io::MarkerRecording recording;
};

Take RandomTake(std::mt19937& rng, double slip_m_per_s = 0) {
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0, 0.0002);
  Take take;
  take.body = recon::RandomRigidBody(rng, 4, "prop", 0.0);
  take.recording.rate_hz = 100;
  take.recording.labels = {"B1", "B2", "LASI", "B3", "B4"};
  for (int f = 0; f < 300; ++f) {
    const double t = f / take.recording.rate_hz;
    const Eigen::Quaterniond turn(
        Eigen::AngleAxisd(1.5 * t, Eigen::Vector3d(std::sin(t), 1, 0.3).normalized()));
    const Eigen::Vector3d at(std::sin(0.7 * t), 0.3 * t, 1.0);
    io::MarkerRecordingFrame frame;
    for (const std::string& label : take.recording.labels) {
      io::MarkerSample s;
      const Eigen::Vector3d slip(slip_m_per_s * t, 0, 0);
      s.position_m = label == "LASI"
                         ? Eigen::Vector3d(0.2 * t, 0.5, 1.0)
                         : at +
                               turn * (take.body.markers[label[1] - '1'] +
                                       (label == "B4" ? slip : Eigen::Vector3d::Zero())) +
                               Draw3(noise, rng);
      const double draw = u(rng);
      s.state = draw < 0.1   ? io::MarkerSampleState::kMissing
                : draw < 0.2 ? io::MarkerSampleState::kFilled
                             : io::MarkerSampleState::kMeasured;
      if (s.state == io::MarkerSampleState::kFilled)
        s.position_m += Eigen::Vector3d(0.01, 0, 0);  // a poor fill
      frame.markers.push_back(s);
    }
    take.recording.Append(f, frame);
  }
  return take;
}

std::string ErrorOf(const io::MarkerRecording& recording, const DefineBodyOptions& options) {
  try {
    DefineBody(recording, "take.c3d", options);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(DefineBody, MeasuresARandomBodysLayoutFromItsMeasuredSamplesOnly) {
  std::mt19937 rng(17);
  for (int trial = 0; trial < 5; ++trial) {
    const Take take = RandomTake(rng);
    DefineBodyOptions options;
    options.name = "prop";
    options.labels = {"B1", "B2", "B3", "B4"};
    const recon::MeasuredBody measured = DefineBody(take.recording, "take.c3d", options);
    EXPECT_LT(measured.spread_mm, 0.3);  // the poor fills were left out
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j)
        EXPECT_NEAR((measured.body.markers[i] - measured.body.markers[j]).norm(),
                    (take.body.markers[i] - take.body.markers[j]).norm(), 0.0002);
  }
}

TEST(DefineBody, RefusesMissingLabelsTooFewMarkersAndMarkersThatDidNotHoldRigid) {
  std::mt19937 rng(18);
  const Take take = RandomTake(rng);
  DefineBodyOptions options;
  options.name = "prop";
  options.labels = {"B1", "B2", "B5"};
  EXPECT_NE(
      ErrorOf(take.recording, options)
          .find("take.c3d: body 'prop': no marker 'B5' (the file's markers: B1, B2, LASI, B3, B4)"),
      std::string::npos);
  options.labels = {"B1", "B2"};
  EXPECT_NE(ErrorOf(take.recording, options).find("body 'prop' would have 2 marker(s)"),
            std::string::npos);
  // All five: the subject's marker does not move with the body.
  options.labels.clear();
  EXPECT_NE(ErrorOf(take.recording, options).find("its markers did not hold rigid"),
            std::string::npos)
      << ErrorOf(take.recording, options);
  // A marker slipping 2 cm over the take.
  const Take slipping = RandomTake(rng, 0.02 / 3.0);
  options.labels = {"B1", "B2", "B3", "B4"};
  EXPECT_NE(ErrorOf(slipping.recording, options).find("did not hold rigid"), std::string::npos)
      << ErrorOf(slipping.recording, options);
}

}  // namespace
}  // namespace mocap::solve
