#include "ik/subject.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <optional>
#include <sstream>

#include "core/error.h"
#include "core/yaml_util.h"

namespace mocap::ik {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr int kSubjectFileVersion = 1;

// Rigid fit (no scale) of `from` onto `to` over the points with weight, world_from_local.
std::optional<std::pair<Matrix3d, Vector3d>> RigidFit(const std::vector<Vector3d>& from,
                                                      const MarkerFrame& frame,
                                                      const std::vector<int>& markers) {
  Eigen::Matrix3Xd a(3, markers.size()), b(3, markers.size());
  int n = 0;
  for (int m : markers) {
    if (frame.weight[m] < 1) continue;
    a.col(n) = from[m];
    b.col(n) = frame.position[m];
    ++n;
  }
  if (n < 3) return std::nullopt;
  const Eigen::Matrix4d t = Eigen::umeyama(a.leftCols(n), b.leftCols(n), false);
  return std::make_pair(Matrix3d(t.topLeftCorner<3, 3>()), Vector3d(t.topRightCorner<3, 1>()));
}

struct Sphere {
  Vector3d centre;
  double rms = 0;
  double centre_sigma = 0;     // standard error of the centre, m (its worst direction)
  double narrow_turn_rad = 0;  // spread (1 sigma) of the directions from the centre, narrower way
};

// Linear least-squares sphere: |p|^2 = 2 c.p + (r^2 - |c|^2).
std::optional<Sphere> FitSphere(const std::vector<Vector3d>& points) {
  if (points.size() < 10) return std::nullopt;
  Eigen::MatrixXd a(points.size(), 4);
  Eigen::VectorXd b(points.size());
  Vector3d mean = Vector3d::Zero();
  for (const Vector3d& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const Vector3d p = points[i] - mean;  // centred for conditioning
    a.row(i) << 2 * p.x(), 2 * p.y(), 2 * p.z(), 1.0;
    b[i] = p.squaredNorm();
  }
  const Eigen::Vector4d x = a.colPivHouseholderQr().solve(b);
  Sphere s;
  s.centre = mean + x.head<3>();
  const double r = std::sqrt(std::max(0.0, x[3] + x.head<3>().squaredNorm()));
  double sum = 0;
  for (const Vector3d& p : points) sum += std::pow((p - s.centre).norm() - r, 2);
  s.rms = std::sqrt(sum / static_cast<double>(points.size()));
  // The centre's covariance from the linear system's own residuals: an arc in one plane leaves
  // the centre free along the plane's normal, and this says so.
  const double dof = static_cast<double>(points.size()) - 4;
  const double variance = (a * x - b).squaredNorm() / dof;
  const Eigen::Matrix4d covariance = variance * (a.transpose() * a).inverse();
  const Eigen::SelfAdjointEigenSolver<Matrix3d> eig(covariance.topLeftCorner<3, 3>());
  s.centre_sigma = std::sqrt(std::max(0.0, eig.eigenvalues()[2]));
  // How far the path turns about the centre, in its narrower direction: the directions to the
  // points spread over two tangent directions; a short arc that way leaves the centre's depth
  // to the curvature alone, which a small systematic error in the path bends.
  Matrix3d directions = Matrix3d::Zero();
  Vector3d direction_mean = Vector3d::Zero();
  for (const Vector3d& p : points) direction_mean += (p - s.centre).normalized();
  direction_mean /= static_cast<double>(points.size());
  for (const Vector3d& p : points) {
    const Vector3d u = (p - s.centre).normalized() - direction_mean;
    directions += u * u.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Matrix3d> turn(directions /
                                                     static_cast<double>(points.size()));
  s.narrow_turn_rad = std::sqrt(std::max(0.0, turn.eigenvalues()[1]));
  return s;
}

std::string Fmt(const Vector3d& v) {
  std::ostringstream out;
  out << std::setprecision(9) << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return out.str();
}

}  // namespace

std::string SubjectOptions::Validate() const {
  if (min_tpose_frames < 1) return "min_tpose_frames must be at least 1";
  if (!(max_tpose_fit_rms_m > 0)) return "max_tpose_fit_rms_m must be positive";
  if (!(max_tpose_motion_rms_m > 0)) return "max_tpose_motion_rms_m must be positive";
  if (!(anchor_radius_m > 0)) return "anchor_radius_m must be positive";
  if (!(max_sphere_rms_m > 0) || !(max_centre_sigma_m > 0) || !(min_turn_rad > 0))
    return "sphere limits must be positive";
  return "";
}

namespace {

// The start pose, averaged over the frames each marker was measured in.
struct StartPose {
  std::vector<Vector3d> mean;  // per marker; for an unseen one, placed from the fit later
  std::vector<bool> unseen;    // measured in fewer than half the frames
  int unseen_count = 0;
};

StartPose AverageStartPose(const Figure& reference, const std::vector<MarkerFrame>& tpose,
                           const SubjectOptions& options) {
  const int nm = static_cast<int>(reference.markers.size());
  StartPose p;
  p.mean.assign(nm, Vector3d::Zero());
  std::vector<int> seen(nm, 0);
  for (const MarkerFrame& f : tpose) {
    MOCAP_CHECK(static_cast<int>(f.position.size()) == nm);
    for (int m = 0; m < nm; ++m) {
      if (f.weight[m] >= 1) {
        p.mean[m] += f.position[m];
        ++seen[m];
      }
    }
  }
  // A marker the start pose hardly saw is placed from the fitted reference: a few may be, one
  // per segment (its other markers still place the segment), or the measurement fails.
  p.unseen.assign(nm, false);
  std::vector<int> unseen_on_segment(reference.segments.size(), 0);
  for (int m = 0; m < nm; ++m) {
    if (seen[m] * 2 < static_cast<int>(tpose.size())) {
      p.unseen[m] = true;
      ++p.unseen_count;
      if (p.unseen_count > options.max_unseen_markers ||
          ++unseen_on_segment[reference.markers[m].segment] > 1) {
        throw InputError("subject calibration: marker " + reference.markers[m].name +
                         " measured in only " + std::to_string(seen[m]) + " of " +
                         std::to_string(tpose.size()) + " start-pose frames");
      }
      continue;
    }
    p.mean[m] /= seen[m];
  }
  return p;
}

// The start pose is held still: a window that the subject moved through is not a start pose,
// however well its average resembles one.
void CheckHeldStill(const std::vector<MarkerFrame>& tpose, const StartPose& p,
                    const SubjectOptions& options) {
  double motion_sq = 0;
  int motion_samples = 0;
  for (const MarkerFrame& f : tpose) {
    for (size_t m = 0; m < p.mean.size(); ++m) {
      if (f.weight[m] < 1 || p.unseen[m]) continue;
      motion_sq += (f.position[m] - p.mean[m]).squaredNorm();
      ++motion_samples;
    }
  }
  const double motion_rms = std::sqrt(motion_sq / std::max(1, motion_samples));
  if (motion_rms > options.max_tpose_motion_rms_m) {
    std::ostringstream msg;
    msg << "subject calibration: the subject does not hold the start pose still (the markers move "
        << motion_rms * 1000 << " mm RMS about their mean, limit "
        << options.max_tpose_motion_rms_m * 1000 << " mm)";
    throw InputError(msg.str());
  }
}

// The reference figure in its start pose fitted to the measured one by a similarity.
struct ReferenceFit {
  Matrix3d scaled_rotation;  // world_from_figure times the scale
  Vector3d translation;
  double scale = 1;
  Matrix3d attitude;  // world_from_figure in the start pose
  double rms_m = 0;
};

// Fits the reference's markers (`ref`) to the start pose's and places the unseen markers from
// the fit; an InputError when the markers do not stand in the start pose.
ReferenceFit FitReference(const PoseInWorld& ref, const SubjectOptions& options, StartPose* p) {
  const int nm = static_cast<int>(p->mean.size());
  const int measured = nm - p->unseen_count;
  Eigen::Matrix3Xd a(3, measured), b(3, measured);
  for (int m = 0, k = 0; m < nm; ++m) {
    if (p->unseen[m]) continue;
    a.col(k) = ref.marker[m];
    b.col(k++) = p->mean[m];
  }
  const Eigen::Matrix4d sim = Eigen::umeyama(a, b, true);
  ReferenceFit fit;
  fit.scaled_rotation = sim.topLeftCorner<3, 3>();
  fit.translation = sim.topRightCorner<3, 1>();
  fit.scale = std::cbrt(fit.scaled_rotation.determinant());
  fit.attitude = fit.scaled_rotation / fit.scale;
  double sum = 0;
  for (int m = 0; m < nm; ++m) {
    if (!p->unseen[m])
      sum += (fit.scaled_rotation * ref.marker[m] + fit.translation - p->mean[m]).squaredNorm();
  }
  fit.rms_m = std::sqrt(sum / measured);
  for (int m = 0; m < nm; ++m) {
    if (p->unseen[m]) p->mean[m] = fit.scaled_rotation * ref.marker[m] + fit.translation;
  }
  if (fit.rms_m > options.max_tpose_fit_rms_m) {
    std::ostringstream msg;
    msg << "subject calibration: the markers do not stand in the start pose (the reference figure "
           "fits them within "
        << fit.rms_m * 1000 << " mm RMS, limit " << options.max_tpose_fit_rms_m * 1000 << " mm)";
    throw InputError(msg.str());
  }
  return fit;
}

// Joint centres from the markers around each (within the anchor radius in the reference, or
// else the segment's own), carried over from the reference by the fit.
std::vector<Vector3d> JointCentresFromMarkers(const Figure& reference, const PoseInWorld& ref,
                                              const std::vector<Vector3d>& mean,
                                              const Matrix3d& scaled_rotation,
                                              const SubjectOptions& options) {
  const int nm = static_cast<int>(reference.markers.size()),
            ns = static_cast<int>(reference.segments.size());
  std::vector<Vector3d> centre(ns);
  for (int s = 0; s < ns; ++s) {
    std::vector<int> anchors;
    for (int m = 0; m < nm; ++m) {
      if ((ref.marker[m] - ref.joint_centre[s]).norm() <= options.anchor_radius_m)
        anchors.push_back(m);
    }
    if (anchors.empty()) {
      for (int m = 0; m < nm; ++m) {
        if (reference.markers[m].segment == s) anchors.push_back(m);
      }
    }
    MOCAP_CHECK(!anchors.empty());  // FigureSolver's checks guarantee markers on every segment
    Vector3d ref_mean = Vector3d::Zero(), mean_here = Vector3d::Zero();
    for (int m : anchors) {
      ref_mean += ref.marker[m];
      mean_here += mean[m];
    }
    ref_mean /= static_cast<double>(anchors.size());
    mean_here /= static_cast<double>(anchors.size());
    centre[s] = mean_here + scaled_rotation * (ref.joint_centre[s] - ref_mean);
  }
  return centre;
}

// Functional hip and shoulder centres from the range of motion: the marker on the limb's upper
// segment, followed in its parent's frame (as the start pose saw it), stays on a sphere. Sure
// fits replace `centre`'s; returns the joints they were found for.
std::vector<std::string> FunctionalCentres(const Figure& reference,
                                           const std::vector<Vector3d>& mean,
                                           const std::vector<MarkerFrame>& range_of_motion,
                                           const SubjectOptions& options,
                                           std::vector<Vector3d>* centre) {
  const int nm = static_cast<int>(reference.markers.size()),
            ns = static_cast<int>(reference.segments.size());
  std::vector<std::string> functional;
  for (int s = 0; s < ns; ++s) {
    const Segment& seg = reference.segments[s];
    if (seg.kind != JointKind::kBall || seg.parent < 0) continue;
    std::vector<int> own, parent_markers;
    for (int m = 0; m < nm; ++m) {
      if (reference.markers[m].segment == s) own.push_back(m);
      if (reference.markers[m].segment == seg.parent) parent_markers.push_back(m);
    }
    if (own.size() != 1 || parent_markers.size() < 3) continue;  // trunk joints: not a limb's
    std::vector<Vector3d> path;
    for (const MarkerFrame& f : range_of_motion) {
      if (f.weight[own[0]] < 1) continue;
      const auto fit = RigidFit(mean, f, parent_markers);
      if (!fit) continue;
      path.push_back(fit->first.transpose() * (f.position[own[0]] - fit->second));
    }
    const auto sphere = FitSphere(path);
    if (sphere && sphere->rms <= options.max_sphere_rms_m &&
        sphere->centre_sigma <= options.max_centre_sigma_m &&
        sphere->narrow_turn_rad >= options.min_turn_rad) {
      (*centre)[s] = sphere->centre;
      functional.push_back(seg.joint);
    }
  }
  // The pelvis origin is midway between the hips.
  const int hips[2] = {reference.Find("thigh_l"), reference.Find("thigh_r")};
  if (hips[0] >= 0 && hips[1] >= 0) (*centre)[0] = 0.5 * ((*centre)[hips[0]] + (*centre)[hips[1]]);
  return functional;
}

}  // namespace

SubjectCalibration CalibrateSubject(const Figure& reference, const std::vector<MarkerFrame>& tpose,
                                    const std::vector<MarkerFrame>& range_of_motion,
                                    const SubjectOptions& options) {
  if (const std::string why = options.Validate(); !why.empty())
    throw InputError("subject options: " + why);
  const int nm = static_cast<int>(reference.markers.size());
  const int ns = static_cast<int>(reference.segments.size());
  if (static_cast<int>(tpose.size()) < options.min_tpose_frames) {
    throw InputError("subject calibration: " + std::to_string(tpose.size()) +
                     " start-pose frames, needs " + std::to_string(options.min_tpose_frames));
  }
  StartPose start = AverageStartPose(reference, tpose, options);
  CheckHeldStill(tpose, start, options);
  const PoseInWorld ref = reference.Place(reference.ZeroPose(reference.segments[0].offset));
  const ReferenceFit fit = FitReference(ref, options, &start);
  std::vector<Vector3d> centre =
      JointCentresFromMarkers(reference, ref, start.mean, fit.scaled_rotation, options);
  SubjectCalibration out;
  for (int m = 0; m < nm; ++m) {
    if (start.unseen[m]) out.placed_from_reference.push_back(reference.markers[m].name);
  }
  if (!range_of_motion.empty())
    out.functional = FunctionalCentres(reference, start.mean, range_of_motion, options, &centre);
  // The subject's figure: offsets in the (start-pose) segment frames.
  out.figure = reference;
  out.scale = fit.scale;
  out.tpose_frames = static_cast<int>(tpose.size());
  out.tpose_fit_rms_m = fit.rms_m;
  for (int s = 0; s < ns; ++s) {
    Segment& seg = out.figure.segments[s];
    seg.offset = seg.parent < 0
                     ? Vector3d(0, 0, fit.scale * reference.segments[s].offset.z())
                     : Vector3d(fit.attitude.transpose() * (centre[s] - centre[seg.parent]));
  }
  for (int m = 0; m < nm; ++m) {
    FigureMarker& fm = out.figure.markers[m];
    fm.offset = fit.attitude.transpose() * (start.mean[m] - centre[fm.segment]);
  }
  return out;
}

void SaveSubject(const SubjectCalibration& subject, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw RuntimeFailure("cannot write subject file " + path);
  out << "# mocap subject file: the figure's dimensions for one person (see ik/subject.h)\n";
  out << "version: " << kSubjectFileVersion << "\n";
  out << "marker_set: " << subject.figure.marker_set << "\n";
  out << std::setprecision(9) << "scale: " << subject.scale << "\n";
  out << "tpose_frames: " << subject.tpose_frames << "\n";
  out << "tpose_fit_rms_m: " << subject.tpose_fit_rms_m << "\n";
  out << "functional: [";
  for (size_t i = 0; i < subject.functional.size(); ++i)
    out << (i ? ", " : "") << subject.functional[i];
  out << "]\n";
  out << "# offset: the segment's joint centre in its parent's frame, metres (the root's: its "
         "height)\n";
  out << "segments:\n";
  for (const Segment& s : subject.figure.segments)
    out << "  - {name: " << s.name << ", offset: " << Fmt(s.offset) << "}\n";
  out << "# offset: the marker's centre in its segment's frame, metres\n";
  out << "markers:\n";
  for (const FigureMarker& m : subject.figure.markers) {
    out << "  - {name: " << m.name << ", segment: " << subject.figure.segments[m.segment].name
        << ", offset: " << Fmt(m.offset) << "}\n";
  }
  if (!out) throw RuntimeFailure("cannot write subject file " + path);
}

SubjectCalibration LoadSubject(const std::string& path, const MarkerSet& markers) {
  const YamlNode root = YamlNode::LoadFile(path);
  root.RequireKeys({"version", "marker_set", "scale", "tpose_frames", "tpose_fit_rms_m",
                    "functional", "segments", "markers"});
  if (root["version"].AsInt() != kSubjectFileVersion)
    root["version"].Fail("unsupported version (this build reads 1)");
  const std::string set = root["marker_set"].AsString();
  if (set != markers.name)
    root["marker_set"].Fail("the subject was measured with marker set '" + set + "', not '" +
                            markers.name + "'");
  SubjectCalibration out;
  out.figure = Figure::Reference(markers);
  out.scale = root["scale"].AsDouble();
  out.tpose_frames = static_cast<int>(root["tpose_frames"].AsInt());
  out.tpose_fit_rms_m = root["tpose_fit_rms_m"].AsDouble();
  for (const YamlNode& j : root["functional"].Elements()) out.functional.push_back(j.AsString());
  const std::vector<YamlNode> segments = root["segments"].Elements();
  if (segments.size() != out.figure.segments.size()) {
    root["segments"].Fail(std::to_string(segments.size()) + " segments; the figure has " +
                          std::to_string(out.figure.segments.size()));
  }
  for (size_t i = 0; i < segments.size(); ++i) {
    segments[i].RequireKeys({"name", "offset"});
    const std::string name = segments[i]["name"].AsString();
    if (name != out.figure.segments[i].name) {
      segments[i]["name"].Fail("segment '" + name + "' where the figure has '" +
                               out.figure.segments[i].name + "'");
    }
    out.figure.segments[i].offset = segments[i]["offset"].AsVector3();
  }
  std::vector<int> given(markers.size(), 0);
  for (const YamlNode& m : root["markers"].Elements()) {
    m.RequireKeys({"name", "segment", "offset"});
    const std::string name = m["name"].AsString();
    const int index = markers.Find(name);
    if (index < 0)
      m["name"].Fail("marker '" + name + "' is not in marker set '" + markers.name + "'");
    const std::string segment = m["segment"].AsString();
    if (segment != markers.markers[index].body) {
      m["segment"].Fail("marker '" + name + "' is on '" + segment + "' here but on '" +
                        markers.markers[index].body + "' in the marker set");
    }
    out.figure.markers[index].offset = m["offset"].AsVector3();
    given[index] = 1;
  }
  for (int i = 0; i < markers.size(); ++i) {
    if (!given[i])
      root["markers"].Fail("no offset for marker '" + markers.markers[i].name +
                           "' of marker set '" + markers.name + "'");
  }
  return out;
}

}  // namespace mocap::ik
