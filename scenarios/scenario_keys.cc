#include "scenarios/scenario_keys.h"

#include <stdexcept>

#include "io/rigid_body_file.h"

namespace mocap::scenarios {

const OptionTable<CalibrationSettings>& CalibrationKeys() {
  using C = CalibrationSettings;
  static const OptionTable<C> kKeys = {
      {"lframe_s", &C::lframe_s, AboveUpTo(0, 10), "s"},
      {"wand_s", &C::wand_s, Closed(1, 120), "s"},
  };
  return kKeys;
}

const OptionTable<IkSettings>& IkSettingKeys() {
  static const OptionTable<IkSettings> kKeys = {
      {"tpose_s", &IkSettings::tpose_s, AboveUpTo(0, 5), "s"},
      {"range_of_motion_s", &IkSettings::range_of_motion_s, Closed(0, 60), "s"},
  };
  return kKeys;
}

const OptionTable<Stressors>& StressorKeys() {
  using S = Stressors;
  static const OptionTable<S> kKeys = {
      {"blob_dropout", &S::blob_dropout, FromBelow(0, 1)},
      {"ghost_blobs", &S::ghost_blobs, Closed(0, 1)},
      {"centroid_noise_px", &S::centroid_noise_px, Closed(0, 5), "px"},
      {"dropped_frames", &S::dropped_frames, FromBelow(0, 0.5)},
      {"dropped_frame_burst", &S::dropped_frame_burst, Closed(1, 1000), "frame sets"},
  };
  return kKeys;
}

const OptionTable<Stressors::CalibrationError>& CalibrationErrorKeys() {
  using E = Stressors::CalibrationError;
  static const OptionTable<E> kKeys = {
      {"position_mm", &E::position_mm, Closed(0, 100), "mm"},
      {"rotation_deg", &E::rotation_deg, Closed(0, 5), "deg"},
      {"focal_percent", &E::focal_percent, Closed(0, 10), "%"},
  };
  return kKeys;
}

std::vector<std::string_view> ScenarioBlock::Keys() const {
  std::vector<std::string_view> keys;
  for (const TableKey& k : tabled) keys.push_back(k.key);
  keys.insert(keys.end(), by_hand.begin(), by_hand.end());
  return keys;
}

namespace {

template <class Options>
void AddTable(const OptionTable<Options>& table, const Options& defaults, ScenarioBlock* block) {
  for (const OptionKey<Options>& k : table) {
    block->tabled.push_back({k.key, ValueText(k, defaults), k.range,
                             std::holds_alternative<bool Options::*>(k.member),
                             std::holds_alternative<int Options::*>(k.member)});
  }
}

template <class Options>
ScenarioBlock Block(std::string_view path, const OptionTable<Options>& table,
                    const Options& defaults, std::vector<std::string_view> by_hand = {}) {
  ScenarioBlock block{path, {}, std::move(by_hand)};
  AddTable(table, defaults, &block);
  return block;
}

std::vector<ScenarioBlock> MakeScenarioBlocks() {
  const Scenario d;
  std::vector<ScenarioBlock> blocks;
  blocks.push_back(
      Block("rig", sim::RingRigKeys(), d.rig, {"aim", "camera_list", "calibration_file"}));
  blocks.push_back(Block("sim", sim::TwinStepKeys(), d.source.twin, {"mode"}));
  // exposure_s by hand: its range is one frame period of the rig's rate.
  blocks.push_back(
      Block("render", sim::RenderOptionKeys(), d.source.image, {"backend", "exposure_s"}));
  blocks.push_back(Block("noise", sim::SensorNoiseOptionKeys(), d.source.image));
  blocks.push_back(Block("detection", capture::DetectorThresholdKeys(), d.detection.options));
  blocks.push_back(
      Block("observation", capture::AnalyticObservationKeys(), d.observation.analytic, {"path"}));
  blocks.push_back(Block("calibration", CalibrationKeys(), d.calibration, {"source", "file"}));
  // timing_jitter_us and camera_time_offsets_us by hand: their range is one frame period.
  blocks.push_back(
      Block("stressors", StressorKeys(), d.stressors,
            {"blackouts", "camera_failures", "camera_bumps", "reflections", "timing_jitter_us",
             "camera_time_offsets_us", "calibration_error", "soft_tissue"}));
  blocks.push_back(
      Block("stressors.calibration_error", CalibrationErrorKeys(), d.stressors.calibration_error));
  blocks.push_back(
      Block("stressors.soft_tissue", sim::SoftTissueOptionKeys(), d.source.twin.soft_tissue));
  blocks.push_back(Block("tracker", recon::TrackerOptionKeys(), d.tracker));
  ScenarioBlock ik = Block("ik", ik::IkOptionKeys(), d.ik.options, {"subject_file"});
  AddTable(IkSettingKeys(), d.ik, &ik);
  blocks.push_back(std::move(ik));
  // Blocks read by hand (names, lists, places), their keys listed here once; a list's are each
  // entry's.
  blocks.push_back({"rig.camera_list",
                    {},
                    {"name", "position_m", "look_at_m", "up", "width", "height", "focal_px",
                     "principal_px", "model", "distortion"}});
  blocks.push_back({"subject",
                    {},
                    {"kind", "height_m", "models_dir", "marker_set", "start_xy_m", "heading_deg"}});
  blocks.push_back(
      {"subjects", {}, {"name", "height_m", "start_xy_m", "heading_deg", "mark_xy_m", "motion"}});
  blocks.push_back({"motion", {}, {"type", "duration_s", "speed", "seed", "file", "bvh_scale"}});
  blocks.push_back({"calibration_session", {}, {"lframe_s", "wand_s", "speed", "seed"}});
  blocks.push_back({"props", {}, {"name", "shape", "position_m", "size_m"}});
  blocks.push_back({"stressors.camera_failures", {}, {"camera", "start_s", "duration_s"}});
  blocks.push_back({"stressors.camera_bumps", {}, {"camera", "start_s", "angle_deg", "axis"}});
  blocks.push_back({"stressors.blackouts", {}, {"start_s", "duration_s"}});
  // With a `subjects` list, the subject block says only what they are made of.
  blocks.push_back({"subject", {}, {"kind", "models_dir", "marker_set"}, "listed"});
  // A rigid body inline (as a rigid body file writes it) or a file's by name, and its path.
  ScenarioBlock inline_body{"rigid_bodies", {}, io::RigidBodyKeys()};
  inline_body.by_hand.push_back("path");
  blocks.push_back(std::move(inline_body));
  blocks.push_back({"rigid_bodies", {}, {"file", "name", "path"}, "file"});
  blocks.push_back({"rigid_bodies.path", {}, {"type", "position_m", "rotation_deg"}, "still"});
  blocks.push_back({"rigid_bodies.path",
                    {},
                    {"type", "centre_m", "size_m", "height_m", "speed_mps"},
                    "figure_eight"});
  blocks.push_back({"rigid_bodies.path",
                    {},
                    {"type", "subject", "segment", "offset_m", "rotation_deg"},
                    "carried"});
  // The top level: the scenario's name and seed, and its blocks.
  blocks.push_back({"",
                    {},
                    {"name", "seed", "rig", "subject", "subjects", "motion", "calibration_session",
                     "props", "rigid_bodies", "sim", "render", "noise", "detection", "observation",
                     "calibration", "stressors", "tracker", "ik", "thresholds"}});
  return blocks;
}

}  // namespace

const std::vector<ScenarioBlock>& ScenarioBlocks() {
  static const std::vector<ScenarioBlock> kBlocks = MakeScenarioBlocks();
  return kBlocks;
}

const ScenarioBlock& ScenarioBlockAt(std::string_view path, std::string_view shape) {
  for (const ScenarioBlock& b : ScenarioBlocks()) {
    if (b.path == path && b.shape == shape) return b;
  }
  throw std::logic_error("no scenario block '" + std::string(path) +
                         (shape.empty() ? "" : "' (" + std::string(shape) + ")") +
                         "' in ScenarioBlocks");
}

}  // namespace mocap::scenarios
