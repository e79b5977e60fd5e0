#include "io/calibration_file.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <set>

#include "core/error.h"
#include "core/yaml_util.h"

namespace mocap::io {

void WriteCalibration(const recon::Rig& rig, const std::string& path) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap << YAML::Key << "format" << YAML::Value << "mocap-calibration";
  out << YAML::Key << "version" << YAML::Value << 1;
  out << YAML::Key << "fps" << YAML::Value << rig.fps;
  out << YAML::Key << "cameras" << YAML::Value << YAML::BeginSeq;
  for (const recon::RigCamera& cam : rig.cameras) {
    const Eigen::Quaterniond& q = cam.cam_from_world.rotation;
    const Eigen::Vector3d& t = cam.cam_from_world.translation;
    out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << cam.name;
    out << YAML::Key << "model" << YAML::Value << recon::CameraModelName(cam.intrinsics.model_id);
    out << YAML::Key << "width" << YAML::Value << cam.intrinsics.width;
    out << YAML::Key << "height" << YAML::Value << cam.intrinsics.height;
    out << YAML::Key << "params" << YAML::Value << YAML::Flow << cam.intrinsics.params;
    out << YAML::Key << "cam_from_world" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "rotation_wxyz" << YAML::Value << YAML::Flow
        << std::vector<double>{q.w(), q.x(), q.y(), q.z()};
    out << YAML::Key << "translation_m" << YAML::Value << YAML::Flow
        << std::vector<double>{t.x(), t.y(), t.z()};
    out << YAML::EndMap << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  std::ofstream file(path);
  file << "# mocap calibration: see io/calibration_file.h for the format\n" << out.c_str() << "\n";
  if (!file) throw RuntimeFailure(path + ": cannot write calibration file");
}

recon::Rig ReadCalibration(const std::string& path) {
  const YamlNode root = YamlNode::LoadFile(path);
  root.RequireKeys({"format", "version", "fps", "cameras"});
  if (root["format"].AsString() != "mocap-calibration")
    root["format"].Fail("expected 'mocap-calibration'");
  if (root["version"].AsInt() != 1)
    root["version"].Fail("unsupported version (this build reads 1)");
  recon::Rig rig;
  rig.fps = root["fps"].AsDouble();
  if (!(rig.fps > 0)) root["fps"].Fail("must be positive");
  std::set<std::string> names;
  for (const YamlNode& c : root["cameras"].Elements()) {
    c.RequireKeys({"name", "model", "width", "height", "params", "cam_from_world"});
    recon::RigCamera cam;
    cam.name = c["name"].AsString();
    if (!names.insert(cam.name).second) c["name"].Fail("duplicate camera name '" + cam.name + "'");
    const std::string model = c["model"].AsString();
    const std::optional<int> id = recon::CameraModelIdFromName(model);
    if (!id)
      c["model"].Fail("unknown camera model '" + model + "' (known: " + recon::CameraModelNames() +
                      ")");
    cam.intrinsics.model_id = *id;
    cam.intrinsics.width = static_cast<int>(c["width"].AsInt());
    cam.intrinsics.height = static_cast<int>(c["height"].AsInt());
    if (cam.intrinsics.width < 1 || cam.intrinsics.height < 1)
      c["width"].Fail("image size must be positive");
    cam.intrinsics.params = c["params"].AsDoubles();
    const int expected = recon::CameraModelNumParams(*id);
    if (static_cast<int>(cam.intrinsics.params.size()) != expected) {
      c["params"].Fail(model + " takes " + std::to_string(expected) + " parameters (" +
                       recon::CameraModelParamNames(*id) + "), got " +
                       std::to_string(cam.intrinsics.params.size()));
    }
    if (!(cam.intrinsics.fx() > 0 && cam.intrinsics.fy() > 0))
      c["params"].Fail("focal lengths must be positive");
    const YamlNode pose = c["cam_from_world"];
    pose.RequireKeys({"rotation_wxyz", "translation_m"});
    const std::vector<double> q = pose["rotation_wxyz"].AsDoubles();
    if (q.size() != 4) pose["rotation_wxyz"].Fail("expected 4 numbers w, x, y, z");
    cam.cam_from_world.rotation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    if (std::abs(cam.cam_from_world.rotation.norm() - 1) > 1e-6) {
      pose["rotation_wxyz"].Fail("not a unit quaternion");
    }
    cam.cam_from_world.translation = pose["translation_m"].AsVector3();
    rig.cameras.push_back(std::move(cam));
  }
  if (rig.cameras.empty()) root["cameras"].Fail("no cameras");
  return rig;
}

}  // namespace mocap::io
