#include "sim/humanoid_model.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <regex>
#include <sstream>

#include "core/error.h"
#include "sim/mujoco_util.h"

namespace mocap::sim {
namespace {

std::string Fmt(double v) {
  std::ostringstream s;
  s.precision(9);
  s << v;
  return s.str();
}

// Multiplies every number of the length-carrying attributes (pos, fromto, size) by `s`: a
// uniform scale of the figure keeps joint axes and ranges, and masses follow from density.
std::string ScaleLengths(const std::string& xml, double s) {
  if (s == 1.0) return xml;
  static const std::regex attr(R"re(\b(pos|fromto|size)="([^"]*)")re");
  std::string out;
  auto it = std::sregex_iterator(xml.begin(), xml.end(), attr);
  size_t last = 0;
  for (; it != std::sregex_iterator(); ++it) {
    const std::smatch& m = *it;
    out += xml.substr(last, m.position(0) - last);
    std::istringstream in(m[2].str());
    std::string scaled;
    double v;
    while (in >> v) scaled += (scaled.empty() ? "" : " ") + Fmt(v * s);
    out += m[1].str() + "=\"" + scaled + "\"";
    last = m.position(0) + m.length(0);
  }
  return out + xml.substr(last);
}

// Text between <tag ...> and </tag> (exclusive), or throws naming the file.
std::string InnerOf(const std::string& xml, const std::string& tag, const std::string& file) {
  const size_t open = xml.find("<" + tag);
  const size_t open_end = open == std::string::npos ? open : xml.find('>', open);
  const size_t close = xml.rfind("</" + tag + ">");
  if (open == std::string::npos || open_end == std::string::npos || close == std::string::npos ||
      close < open_end) {
    throw InputError(file + ": expected a <" + tag + "> element");
  }
  return xml.substr(open_end + 1, close - open_end - 1);
}

void ReplaceOnce(std::string& text, const std::string& what, const std::string& with,
                 const std::string& file) {
  const size_t at = text.find(what);
  if (at == std::string::npos) throw InputError(file + ": missing placeholder " + what);
  text.replace(at, what.size(), with);
}

std::string PropXml(const Prop& p) {
  if (p.shape != "cylinder" && p.shape != "box") {
    throw InputError("prop '" + p.name + "': unknown shape '" + p.shape + "' (cylinder, box)");
  }
  std::ostringstream s;
  s << "<geom name=\"prop_" << p.name << "\" type=\"" << p.shape << "\" pos=\""
    << Fmt(p.position.x()) << " " << Fmt(p.position.y()) << " " << Fmt(p.position.z())
    << "\" size=\"" << Fmt(p.size.x()) << " " << Fmt(p.size.y()) << " " << Fmt(p.size.z())
    << "\" rgba=\"0.12 0.12 0.12 1\" contype=\"0\" conaffinity=\"0\" group=\"2\"/>\n";
  return s.str();
}

// A rigid body: a mocap body, placed by the twin each frame (below the floor until then),
// carrying its marker spheres; its frame (the bar between them) is not modelled.
std::string RigidBodyXml(const RigidBodyModel& body) {
  std::ostringstream s;
  s << "<body name=\"rigid_" << body.name << "\" mocap=\"true\" pos=\"0 0 -5\">";
  for (size_t m = 0; m < body.markers.size(); ++m) {
    const Eigen::Vector3d& p = body.markers[m];
    s << "<geom name=\"marker_rigid_" << body.name << "_M" << m + 1 << "\" type=\"sphere\" size=\""
      << Fmt(body.diameter_m / 2) << "\" pos=\"" << Fmt(p.x()) << " " << Fmt(p.y()) << " "
      << Fmt(p.z()) << "\" material=\"marker_ir\" contype=\"0\" conaffinity=\"0\" group=\""
      << kMarkerGeomGroup << "\"/>";
  }
  s << "</body>\n";
  return s.str();
}

// The calibration tools: a bare wand (its rod is IR-dark and thinner than the markers; not
// modelled) and an L-frame whose two dark arms lie on the floor under its markers. Both are
// free bodies that the calibration motion places; markers are added to them like any other.
std::string CalibrationToolsXml() {
  return "<body name=\"wand\" pos=\"0 0 -2\"><freejoint name=\"wand_free\"/>"
         "<geom type=\"sphere\" size=\"0.005\" mass=\"0.1\" contype=\"0\" conaffinity=\"0\" "
         "group=\"3\"/></body>\n"
         "<body name=\"lframe\"><freejoint name=\"lframe_free\"/>"
         "<geom name=\"lframe_long_arm\" type=\"box\" pos=\"0.4 0 0.008\" size=\"0.43 0.015 "
         "0.008\" "
         "rgba=\"0.12 0.12 0.12 1\" contype=\"0\" conaffinity=\"0\" group=\"2\"/>"
         "<geom name=\"lframe_short_arm\" type=\"box\" pos=\"0 0.25 0.008\" size=\"0.015 0.265 "
         "0.008\" "
         "rgba=\"0.12 0.12 0.12 1\" contype=\"0\" conaffinity=\"0\" group=\"2\"/></body>\n";
}

// Every name="..." of an MJCF fragment prefixed (a further subject's humanoid: its bodies,
// joints, geoms and sites; humanoid.xml refers to nothing by name, classes aside).
std::string PrefixNames(const std::string& xml, const std::string& prefix) {
  if (prefix.empty()) return xml;
  static const std::regex name_attr(R"re(\bname=")re");
  return std::regex_replace(xml, name_attr, "name=\"" + prefix);
}

// One subject's humanoid: humanoid.xml scaled to its height, one sphere per marker inserted
// right after its body's opening tag.
std::string SubjectHumanoidXml(std::string humanoid, double scale, const MarkerSet& markers,
                               const std::string& humanoid_path) {
  humanoid = ScaleLengths(humanoid, scale);
  for (const MarkerSpec& m : markers.markers) {
    const std::regex body_tag("<body\\s+name=\"" + m.body + "\"[^>]*>");
    std::smatch match;
    if (!std::regex_search(humanoid, match, body_tag)) {
      throw InputError("marker " + m.name + ": body '" + m.body + "' does not exist in " +
                       humanoid_path);
    }
    const Eigen::Vector3d p = m.offset * scale;
    const std::string geom = "\n<geom name=\"marker_" + m.name + "\" type=\"sphere\" size=\"" +
                             Fmt(markers.diameter_m / 2) + "\" pos=\"" + Fmt(p.x()) + " " +
                             Fmt(p.y()) + " " + Fmt(p.z()) +
                             "\" material=\"marker_ir\" contype=\"0\" conaffinity=\"0\" "
                             "density=\"0\" group=\"" +
                             std::to_string(kMarkerGeomGroup) + "\"/>";
    humanoid.insert(match.position(0) + match.length(0), geom);
  }
  return humanoid;
}

// MuJoCo's model compiled from MJCF text in memory (its virtual file system).
mjModel* CompileFromMemory(const std::string& mjcf, const std::string& what) {
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* kName = "mocap_scene.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), kName, static_cast<int>(mjcf.size())) != 0) {
    throw RuntimeFailure("MuJoCo VFS: cannot hold the composed model");
  }
  const int slot = mj_findFileVFS(vfs.get(), kName);
  std::memcpy(vfs->filedata[slot], mjcf.data(), mjcf.size());
  char error[1024] = "";
  mjModel* m = mj_loadXML(kName, vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (m == nullptr) {
    std::string one_line = error;
    std::replace(one_line.begin(), one_line.end(), '\n', ' ');
    throw InputError(what + ": " + one_line);
  }
  return m;
}

}  // namespace

std::string ReadTextFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::unique_ptr<HumanoidModel> HumanoidModel::Build(const ModelOptions& options) {
  InstallMujocoHandlers();
  std::vector<double> heights = {options.height_m};
  heights.insert(heights.end(), options.more_subjects_height_m.begin(),
                 options.more_subjects_height_m.end());
  for (size_t k = 0; k < heights.size(); ++k) {
    if (!(heights[k] >= 1.0 && heights[k] <= 2.5)) {
      throw InputError((k == 0 ? std::string("subject") : "subject S" + std::to_string(k + 1)) +
                       " height " + Fmt(heights[k]) + " m is outside 1.0 .. 2.5 m");
    }
  }
  const std::string studio_path = options.models_dir + "/studio.xml";
  const std::string humanoid_path = options.models_dir + "/humanoid.xml";
  std::string studio = ReadTextFile(studio_path);
  const bool tools = options.subject == Subject::kCalibrationTools;
  if (tools && heights.size() > 1)
    throw InputError("the calibration tools are filmed without subjects");
  // The tools are not scaled with a subject; they keep the humanoid file's defaults only.
  const std::string humanoid_file = ReadTextFile(humanoid_path);
  const size_t worldbody = studio.find("<worldbody>");
  if (worldbody == std::string::npos) throw InputError(studio_path + ": no <worldbody>");
  std::vector<SubjectParts> subjects(heights.size());
  std::string figures, welds;
  for (size_t k = 0; k < heights.size(); ++k) {
    SubjectParts& part = subjects[k];
    part.prefix = k == 0 ? "" : "S" + std::to_string(k + 1) + "_";
    part.scale = tools ? 1.0 : heights[k] / kReferenceHeightM;
    std::string humanoid = humanoid_file;
    if (tools) {
      const size_t wb = humanoid.find("<worldbody>");
      const size_t we = humanoid.rfind("</worldbody>");
      if (wb == std::string::npos || we == std::string::npos)
        throw InputError(humanoid_path + ": no <worldbody>");
      humanoid =
          humanoid.substr(0, wb) + "<worldbody>\n" + CalibrationToolsXml() + humanoid.substr(we);
    }
    humanoid = SubjectHumanoidXml(humanoid, part.scale, options.markers, humanoid_path);
    if (k == 0)
      studio.insert(worldbody,
                    "<default>" + InnerOf(humanoid, "default", humanoid_path) + "</default>\n");
    figures += PrefixNames(InnerOf(humanoid, "worldbody", humanoid_path), part.prefix);
    if (tools) continue;
    // The root follows a mocap body through a soft weld in physics mode (it keeps the figure up
    // without scripting balance); in kinematic mode nothing is stepped and the weld is inert.
    figures += "<body name=\"" + part.prefix + "root_target\" mocap=\"true\" pos=\"0 0 " +
               Fmt(0.90 * part.scale) + "\"/>\n";
    welds += "<weld name=\"" + part.prefix + "root_hold\" body1=\"" + part.prefix +
             "pelvis\" body2=\"" + part.prefix + "root_target\" solref=\"0.004 1\"/>";
  }

  std::string props;
  for (const Prop& p : options.props) props += PropXml(p);
  for (const RigidBodyModel& b : options.rigid_bodies) props += RigidBodyXml(b);
  ReplaceOnce(studio, "<!--HUMANOID-->", figures, studio_path);
  ReplaceOnce(studio, "<!--PROPS-->", props, studio_path);
  const size_t end = studio.rfind("</mujoco>");
  if (end == std::string::npos) throw InputError(studio_path + ": no </mujoco>");
  if (!tools) studio.insert(end, "<equality>" + welds + "</equality>\n");

  mjModel* m = CompileFromMemory(studio, humanoid_path + " (composed with " + studio_path + ")");
  auto out = std::unique_ptr<HumanoidModel>(new HumanoidModel());
  out->model_ = m;
  out->markers_ = options.markers;
  out->mjcf_ = studio;
  out->subject_ = options.subject;
  for (SubjectParts& part : subjects) {
    part.first_marker = static_cast<int>(out->marker_geoms_.size());
    for (const MarkerSpec& spec : options.markers.markers) {
      out->marker_geoms_.push_back(
          mj_name2id(m, mjOBJ_GEOM, (part.prefix + "marker_" + spec.name).c_str()));
    }
  }
  out->AddRigidBodies(options.rigid_bodies);
  if (!tools) out->FindSubjects(&subjects, humanoid_path);
  out->subjects_ = std::move(subjects);
  if (tools) return out;
  const int pelvis = mj_name2id(m, mjOBJ_BODY, "pelvis");
  for (int b = 1; b < m->nbody; ++b) {
    int a = b;
    while (a > 0 && a != pelvis) a = m->body_parentid[a];
    if (a == pelvis) out->link_bodies_.push_back(b);
  }
  return out;
}

void HumanoidModel::FindSubjects(std::vector<SubjectParts>* subjects,
                                 const std::string& humanoid_path) const {
  const mjModel* m = model_;
  for (SubjectParts& part : *subjects) {
    const int pelvis = mj_name2id(m, mjOBJ_BODY, (part.prefix + "pelvis").c_str());
    if (pelvis < 0) throw InputError(humanoid_path + ": no body named 'pelvis'");
    const int root = m->body_jntadr[pelvis];
    if (m->body_jntnum[pelvis] != 1 || m->jnt_type[root] != mjJNT_FREE) {
      throw InputError(humanoid_path + ": the pelvis must hang on one free joint (the root)");
    }
    part.qpos_adr = m->jnt_qposadr[root];
    part.dof_adr = m->jnt_dofadr[root];
    part.root_target_body = mj_name2id(m, mjOBJ_BODY, (part.prefix + "root_target").c_str());
  }
  // Each subject's joints run from its root to the next subject's (nothing else has joints).
  for (size_t k = 0; k < subjects->size(); ++k) {
    SubjectParts& part = (*subjects)[k];
    const bool last = k + 1 == subjects->size();
    part.nq = (last ? m->nq : (*subjects)[k + 1].qpos_adr) - part.qpos_adr;
    part.nv = (last ? m->nv : (*subjects)[k + 1].dof_adr) - part.dof_adr;
  }
}

void HumanoidModel::AddRigidBodies(const std::vector<RigidBodyModel>& bodies) {
  rigid_bodies_ = bodies;
  for (const RigidBodyModel& b : bodies) {
    const int body = mj_name2id(model_, mjOBJ_BODY, ("rigid_" + b.name).c_str());
    MOCAP_CHECK(body >= 0 && model_->body_mocapid[body] >= 0);
    rigid_body_mocaps_.push_back(model_->body_mocapid[body]);
    rigid_body_first_markers_.push_back(static_cast<int>(marker_geoms_.size()));
    for (size_t k = 0; k < b.markers.size(); ++k)
      marker_geoms_.push_back(mj_name2id(
          model_, mjOBJ_GEOM, ("marker_rigid_" + b.name + "_M" + std::to_string(k + 1)).c_str()));
  }
}

std::vector<Eigen::Vector3d> StartPoseMarkerTemplate(const std::string& models_dir,
                                                     const MarkerSet& markers) {
  ModelOptions o;
  o.models_dir = models_dir;
  o.height_m = kReferenceHeightM;
  o.markers = markers;
  const auto model = HumanoidModel::Build(o);
  const mjModel* m = model->model();
  mjData* d = mj_makeData(m);
  mju_copy(d->qpos, m->qpos0, m->nq);
  d->qpos[0] = d->qpos[1] = 0;  // the root over the origin
  mj_kinematics(m, d);
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < markers.size(); ++i) {
    const int g = model->marker_geom(i);
    out.emplace_back(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
  }
  mj_deleteData(d);
  return out;
}

HumanoidModel::~HumanoidModel() {
  if (model_ != nullptr) mj_deleteModel(model_);
}

}  // namespace mocap::sim
