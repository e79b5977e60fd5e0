#include "plan/room.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

#include "core/error.h"
#include "core/yaml_util.h"
#include "plan/pinhole.h"
#include "scenarios/scenario.h"

namespace mocap::plan {
namespace {

constexpr double kWallInsetM = 0.05;  // a camera's centre stands this far in from its wall

std::string Point(const Eigen::Vector3d& p) {
  std::ostringstream s;
  s.precision(3);
  s << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return s.str();
}

double SignedArea(const std::vector<Eigen::Vector2d>& poly) {
  double a = 0;
  for (size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d& p = poly[i];
    const Eigen::Vector2d& q = poly[(i + 1) % poly.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return a / 2;
}

// Distance from p to the segment a-b.
double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-12), 0.0, 1.0);
  return (a + t * ab - p).norm();
}

void LoadFloor(const YamlNode& r, Room* room) {
  r.RequireKeys({"size_m", "floor_m", "height_m"});
  if (r.Has("size_m") == r.Has("floor_m"))
    r.Fail("give size_m: [x, y, z] (a box) or floor_m and height_m");
  if (r.Has("size_m")) {
    const std::vector<double> s = r["size_m"].AsDoubles();
    if (s.size() != 3) r["size_m"].Fail("expected [x, y, z] in metres");
    for (double v : s) {
      if (!(v > 0.5 && v < 200)) r["size_m"].Fail("each size must be in (0.5, 200) m");
    }
    if (r.Has("height_m")) r["height_m"].Fail("size_m gives the height already");
    const double hx = s[0] / 2, hy = s[1] / 2;
    room->floor = {{-hx, -hy}, {hx, -hy}, {hx, hy}, {-hx, hy}};
    room->height_m = s[2];
    return;
  }
  for (const YamlNode& p : r["floor_m"].Elements()) {
    const std::vector<double> xy = p.AsDoubles();
    if (xy.size() != 2) p.Fail("expected a floor point [x, y]");
    room->floor.emplace_back(xy[0], xy[1]);
  }
  if (room->floor.size() < 3) r["floor_m"].Fail("a floor needs at least 3 points");
  if (std::abs(SignedArea(room->floor)) < 0.25)
    r["floor_m"].Fail("the floor encloses less than 0.25 m^2");
  if (SignedArea(room->floor) < 0) std::reverse(room->floor.begin(), room->floor.end());
  if (!r.Has("height_m")) r.Fail("floor_m needs height_m");
  room->height_m = r["height_m"].AsDouble();
  if (!(room->height_m > 0.5 && room->height_m < 100))
    r["height_m"].Fail("must be in (0.5, 100) m");
}

std::pair<double, double> HeightRange(const YamlNode& m, const Room& room) {
  const std::vector<double> h = m["height_m"].AsDoubles();
  if (h.size() != 1 && h.size() != 2)
    m["height_m"].Fail("expected a height or [low, high] in metres");
  const double low = h[0], high = h.size() == 2 ? h[1] : h[0];
  if (!(low > 0 && low <= high && high < room.height_m)) {
    m["height_m"].Fail("heights must lie between the floor and the ceiling (" +
                       std::to_string(room.height_m) + " m), low before high");
  }
  return {low, high};
}

Mount LoadMount(const YamlNode& m, const Room& room) {
  m.RequireKeys({"type", "height_m", "walls", "rectangle_m"});
  const std::string type = m["type"].AsString();
  Mount mount;
  if (type == "walls") {
    mount.kind = Mount::Kind::kWalls;
    std::tie(mount.low_m, mount.high_m) = HeightRange(m, room);
    if (m.Has("walls")) {
      for (const YamlNode& w : m["walls"].Elements()) {
        const int64_t i = w.AsInt();
        if (i < 0 || i >= static_cast<int64_t>(room.floor.size())) {
          w.Fail("no such wall (wall i runs from floor point i to the next; " +
                 std::to_string(room.floor.size()) + " walls)");
        }
        mount.walls.push_back(static_cast<int>(i));
      }
      if (mount.walls.empty())
        m["walls"].Fail("an empty list mounts nothing (leave the key out for every wall)");
    }
  } else if (type == "ceiling") {
    mount.kind = Mount::Kind::kCeiling;
    if (m.Has("height_m")) m["height_m"].Fail("a ceiling mount hangs at the room's height");
    mount.low_m = mount.high_m = room.height_m - kWallInsetM;
  } else if (type == "truss") {
    mount.kind = Mount::Kind::kTruss;
    std::tie(mount.low_m, mount.high_m) = HeightRange(m, room);
    if (mount.low_m != mount.high_m) m["height_m"].Fail("a truss hangs at one height");
    if (!m.Has("rectangle_m")) m.Fail("a truss needs rectangle_m: [x0, y0, x1, y1]");
    const std::vector<double> r = m["rectangle_m"].AsDoubles();
    if (r.size() != 4 || !(r[0] < r[2] && r[1] < r[3]))
      m["rectangle_m"].Fail("expected [x0, y0, x1, y1] with x0 < x1, y0 < y1");
    mount.rectangle = Eigen::Vector4d(r[0], r[1], r[2], r[3]);
    for (const Eigen::Vector2d& corner :
         {Eigen::Vector2d(r[0], r[1]), Eigen::Vector2d(r[2], r[3]), Eigen::Vector2d(r[0], r[3]),
          Eigen::Vector2d(r[2], r[1])}) {
      if (!InsideFloor(room, corner)) m["rectangle_m"].Fail("the truss reaches outside the room");
    }
  } else if (type == "tripods") {
    mount.kind = Mount::Kind::kTripods;
    std::tie(mount.low_m, mount.high_m) = HeightRange(m, room);
  } else {
    m["type"].Fail("expected walls, ceiling, truss or tripods");
  }
  if (mount.kind != Mount::Kind::kTruss && m.Has("rectangle_m"))
    m["rectangle_m"].Fail("only a truss has a rectangle");
  if (mount.kind != Mount::Kind::kWalls && m.Has("walls"))
    m["walls"].Fail("only a walls mount names walls");
  if ((mount.kind == Mount::Kind::kWalls || mount.kind == Mount::Kind::kTripods) &&
      !m.Has("height_m")) {
    m.Fail(type + " need height_m: [low, high]");
  }
  return mount;
}

CaptureVolume LoadVolume(const YamlNode& v) {
  v.RequireKeys({"shape", "centre_m", "size_m", "radius_m", "height_m"});
  CaptureVolume volume;
  const std::string shape = v.Get("shape", "box");
  if (shape == "box") {
    if (!v.Has("size_m")) v.Fail("a box volume needs size_m: [x, y, z]");
    if (v.Has("radius_m") || v.Has("height_m"))
      v.Fail("a box volume takes size_m, not radius_m or height_m");
    const std::vector<double> s = v["size_m"].AsDoubles();
    if (s.size() != 3) v["size_m"].Fail("expected [x, y, z] in metres");
    for (double x : s) {
      if (!(x > 0.05 && x < 200)) v["size_m"].Fail("each size must be in (0.05, 200) m");
    }
    volume.half_size = Eigen::Vector3d(s[0], s[1], s[2]) / 2;
  } else if (shape == "cylinder") {
    if (!v.Has("radius_m") || !v.Has("height_m"))
      v.Fail("a cylinder volume needs radius_m and height_m");
    if (v.Has("size_m")) v["size_m"].Fail("a cylinder volume takes radius_m and height_m");
    const double r = v["radius_m"].AsDouble(), h = v["height_m"].AsDouble();
    if (!(r > 0.05 && r < 100)) v["radius_m"].Fail("must be in (0.05, 100) m");
    if (!(h > 0.05 && h < 100)) v["height_m"].Fail("must be in (0.05, 100) m");
    volume.shape = CaptureVolume::Shape::kCylinder;
    volume.half_size = Eigen::Vector3d(r, r, h / 2);
  } else {
    v["shape"].Fail("expected box or cylinder");
  }
  volume.centre =
      v.Has("centre_m") ? v["centre_m"].AsVector3() : Eigen::Vector3d(0, 0, volume.half_size.z());
  return volume;
}

Lens LoadLens(const YamlNode& l, int index) {
  l.RequireKeys({"name", "width", "height", "focal_px", "focal_mm", "pixel_um", "fov_deg",
                 "centroid_sigma_px"});
  Lens lens;
  lens.name = l.Get("name", ("lens" + std::to_string(index)).c_str());
  lens.width = l.Get("width", lens.width);
  lens.height = l.Get("height", lens.height);
  if (!(lens.width >= 16 && lens.width <= 20000)) l["width"].Fail("must be 16 to 20000 px");
  if (!(lens.height >= 16 && lens.height <= 20000)) l["height"].Fail("must be 16 to 20000 px");
  lens.pixel_um = l.Get("pixel_um", 0.0);
  if (l.Has("pixel_um") && !(lens.pixel_um > 0.3 && lens.pixel_um < 100))
    l["pixel_um"].Fail("must be in (0.3, 100) um");
  const int given = l.Has("focal_px") + l.Has("focal_mm") + l.Has("fov_deg");
  if (given != 1)
    l.Fail("give one of focal_px, focal_mm (with pixel_um) or fov_deg (across the width)");
  if (l.Has("focal_px")) {
    lens.focal_px = l["focal_px"].AsDouble();
  } else if (l.Has("focal_mm")) {
    if (!l.Has("pixel_um")) l["focal_mm"].Fail("needs pixel_um to give the focal length in pixels");
    lens.focal_px = l["focal_mm"].AsDouble() * 1000 / lens.pixel_um;
  } else {
    const double fov = l["fov_deg"].AsDouble();
    if (!(fov > 1 && fov < 170)) l["fov_deg"].Fail("must be in (1, 170) degrees");
    lens.focal_px = lens.width / 2.0 / std::tan(fov * M_PI / 360);
  }
  if (!(lens.focal_px > 10 && lens.focal_px < 100000))
    l.Fail("the focal length must come to 10 to 100000 px");
  lens.centroid_sigma_px = l.Get("centroid_sigma_px", lens.centroid_sigma_px);
  if (!(lens.centroid_sigma_px > 0 && lens.centroid_sigma_px < 5))
    l["centroid_sigma_px"].Fail("must be in (0, 5) px");
  return lens;
}

std::vector<Lens> LoadLensList(const YamlNode& list) {
  std::vector<Lens> lenses;
  const std::vector<YamlNode> items = list.Elements();
  if (items.empty()) list.Fail("needs at least one lens");
  for (size_t i = 0; i < items.size(); ++i) {
    lenses.push_back(LoadLens(items[i], static_cast<int>(i)));
    for (size_t j = 0; j < i; ++j) {
      if (lenses[j].name == lenses[i].name) items[i].Fail("a second lens named " + lenses[i].name);
    }
  }
  return lenses;
}

// Points on the volume's boundary (its corners and rim).
std::vector<Eigen::Vector3d> VolumeOutline(const CaptureVolume& v) {
  std::vector<Eigen::Vector3d> points;
  for (double z : {-1.0, 1.0}) {
    if (v.shape == CaptureVolume::Shape::kBox) {
      for (double x : {-1.0, 1.0}) {
        for (double y : {-1.0, 1.0})
          points.push_back(v.centre + v.half_size.cwiseProduct(Eigen::Vector3d(x, y, z)));
      }
    } else {
      for (int k = 0; k < 32; ++k) {
        const double a = 2 * M_PI * k / 32;
        points.push_back(v.centre + Eigen::Vector3d(v.half_size.x() * std::cos(a),
                                                    v.half_size.y() * std::sin(a),
                                                    z * v.half_size.z()));
      }
    }
  }
  return points;
}

// A coarse grid of the volume: enough to tell whether a lens sees any of it.
std::vector<Eigen::Vector3d> CoarseVolume(const CaptureVolume& v) {
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d p =
            v.centre + v.half_size.cwiseProduct(Eigen::Vector3d(i / 2.0 - 1, j / 2.0 - 1, k - 1.0));
        if (v.Contains(p, 1e-6)) points.push_back(p);
      }
    }
  }
  return points;
}

// Throws when no mount lets the lens, aimed at the volume's centre, image a marker of the room
// at the size the plan needs anywhere in the volume.
void CheckLensSeesVolume(const Room& room, const Lens& lens) {
  const std::vector<Eigen::Vector3d> targets = CoarseVolume(room.volume);
  double best_px = 0;
  int in_image = 0;
  for (const Mount& mount : room.mounts) {
    for (int iu = 0; iu < 24; ++iu) {
      for (int iv = 0; iv < 5; ++iv) {
        for (int iw = 0; iw < 3; ++iw) {
          const Eigen::Vector3d eye =
              MountPoint(room, mount, Eigen::Vector3d((iu + 0.5) / 24, iv / 4.0, iw / 2.0));
          if (!CameraPlaceAllowed(room, eye)) continue;
          const Pinhole cam(lens, eye, room.volume.centre);
          for (const Eigen::Vector3d& p : targets) {
            const std::optional<Eigen::Vector2d> px = cam.Pixel(p);
            if (!px || !cam.InImage(*px, 0)) continue;
            ++in_image;
            const double span = cam.MarkerSpanPx(p, room.marker_diameter_m);
            if (span >= room.min_marker_px) return;
            best_px = std::max(best_px, span);
          }
        }
      }
    }
  }
  std::ostringstream why;
  why.precision(3);
  why << room.file << ": lens '" << lens.name << "' (" << lens.width << " x " << lens.height
      << ", f = " << lens.focal_px << " px) cannot see the volume from any mount: ";
  if (in_image == 0) {
    why << "from every mount, aimed at the volume's centre, no part of the volume falls in its "
           "image";
  } else {
    why << "a " << 1000 * room.marker_diameter_m << " mm marker spans at most " << best_px
        << " px of the " << room.min_marker_px << " px needed (a longer lens or more pixels)";
  }
  throw InputError(why.str());
}

}  // namespace

bool CaptureVolume::Contains(const Eigen::Vector3d& p, double margin_m) const {
  const Eigen::Vector3d d = (p - centre).cwiseAbs();
  if (d.z() > half_size.z() + margin_m) return false;
  if (shape == Shape::kBox)
    return d.x() <= half_size.x() + margin_m && d.y() <= half_size.y() + margin_m;
  return d.head<2>().norm() <= half_size.x() + margin_m;
}

const char* MountKindName(Mount::Kind kind) {
  switch (kind) {
    case Mount::Kind::kWalls:
      return "walls";
    case Mount::Kind::kCeiling:
      return "ceiling";
    case Mount::Kind::kTruss:
      return "truss";
    case Mount::Kind::kTripods:
      return "tripods";
  }
  return "?";
}

bool InsideFloor(const Room& room, const Eigen::Vector2d& p, double margin_m) {
  bool inside = false;
  const std::vector<Eigen::Vector2d>& f = room.floor;
  for (size_t i = 0, j = f.size() - 1; i < f.size(); j = i++) {
    if ((f[i].y() > p.y()) != (f[j].y() > p.y()) &&
        p.x() < (f[j].x() - f[i].x()) * (p.y() - f[i].y()) / (f[j].y() - f[i].y()) + f[i].x()) {
      inside = !inside;
    }
  }
  return inside && (margin_m <= 0 || DistanceToWalls(room, p) >= margin_m);
}

double DistanceToWalls(const Room& room, const Eigen::Vector2d& p) {
  double d = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < room.floor.size(); ++i) {
    d = std::min(d, SegmentDistance(p, room.floor[i], room.floor[(i + 1) % room.floor.size()]));
  }
  return d;
}

bool InsideObstacle(const std::vector<sim::Prop>& obstacles, const Eigen::Vector3d& p,
                    double margin_m) {
  for (const sim::Prop& o : obstacles) {
    const Eigen::Vector3d d = (p - o.position).cwiseAbs();
    const bool inside = o.shape == "cylinder" ? d.head<2>().norm() <= o.size.x() + margin_m &&
                                                    d.z() <= o.size.y() + margin_m
                                              : (d.array() <= o.size.array() + margin_m).all();
    if (inside) return true;
  }
  return false;
}

Eigen::Vector3d MountPoint(const Room& room, const Mount& mount, const Eigen::Vector3d& uvw) {
  const Eigen::Vector3d t = uvw.cwiseMax(0).cwiseMin(1);
  const double z = mount.low_m + t.y() * (mount.high_m - mount.low_m);
  // Walls and a truss: u runs along their length.
  auto along = [&](const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& edges) {
    double total = 0;
    for (const auto& [a, b] : edges) total += (b - a).norm();
    double s = std::min(t.x(), 1 - 1e-9) * total;
    for (const auto& [a, b] : edges) {
      const double len = (b - a).norm();
      if (s <= len) {
        const Eigen::Vector2d dir = (b - a) / std::max(len, 1e-12);
        const Eigen::Vector2d inward(-dir.y(), dir.x());  // the floor is counter-clockwise
        const Eigen::Vector2d p = a + s * dir + kWallInsetM * inward;
        return Eigen::Vector3d(p.x(), p.y(), z);
      }
      s -= len;
    }
    const Eigen::Vector2d p = edges.back().second;
    return Eigen::Vector3d(p.x(), p.y(), z);
  };
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> edges;
  switch (mount.kind) {
    case Mount::Kind::kWalls: {
      const int n = static_cast<int>(room.floor.size());
      for (int i = 0; i < n; ++i) {
        if (mount.walls.empty() || std::count(mount.walls.begin(), mount.walls.end(), i) > 0) {
          edges.emplace_back(room.floor[i], room.floor[(i + 1) % n]);
        }
      }
      return along(edges);
    }
    case Mount::Kind::kTruss: {
      const Eigen::Vector4d& r = mount.rectangle;
      // Counter-clockwise, so that "inward" of along() points into the rectangle: the camera
      // hangs just inside the truss.
      edges = {{{r[0], r[1]}, {r[2], r[1]}},
               {{r[2], r[1]}, {r[2], r[3]}},
               {{r[2], r[3]}, {r[0], r[3]}},
               {{r[0], r[3]}, {r[0], r[1]}}};
      return along(edges);
    }
    case Mount::Kind::kCeiling:
    case Mount::Kind::kTripods: {
      Eigen::Vector2d lo = room.floor[0], hi = room.floor[0];
      for (const Eigen::Vector2d& p : room.floor) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
      lo.array() += kWallInsetM;
      hi.array() -= kWallInsetM;
      const Eigen::Vector2d p = lo + Eigen::Vector2d(t.x(), t.y()).cwiseProduct(hi - lo);
      const double height = mount.kind == Mount::Kind::kCeiling
                                ? mount.low_m
                                : mount.low_m + t.z() * (mount.high_m - mount.low_m);
      return Eigen::Vector3d(p.x(), p.y(), height);
    }
  }
  return Eigen::Vector3d::Zero();
}

bool CameraPlaceAllowed(const Room& room, const Eigen::Vector3d& p) {
  if (!InsideFloor(room, p.head<2>(), kWallInsetM / 2) || p.z() <= 0 || p.z() >= room.height_m)
    return false;
  // Out of the volume, with room for a subject's arm.
  return !room.volume.Contains(p, 0.3) && !InsideObstacle(room.obstacles, p, 0.05);
}

bool Blocked(const std::vector<sim::Prop>& obstacles, const Eigen::Vector3d& a,
             const Eigen::Vector3d& b) {
  const Eigen::Vector3d d = b - a;
  for (const sim::Prop& o : obstacles) {
    double t0 = 0, t1 = 1;
    if (o.shape == "cylinder") {
      // The upright cylinder's circle in plan, then its height over the chord.
      const Eigen::Vector2d f = a.head<2>() - o.position.head<2>(), dd = d.head<2>();
      const double A = dd.squaredNorm(), B = 2 * f.dot(dd),
                   C = f.squaredNorm() - o.size.x() * o.size.x();
      if (A < 1e-12) {
        if (C > 0) continue;
      } else {
        const double disc = B * B - 4 * A * C;
        if (disc <= 0) continue;
        const double s = std::sqrt(disc);
        t0 = std::max(t0, (-B - s) / (2 * A));
        t1 = std::min(t1, (-B + s) / (2 * A));
      }
      if (std::abs(d.z()) < 1e-12) {
        if (std::abs(a.z() - o.position.z()) > o.size.y()) continue;
      } else {
        double z0 = (o.position.z() - o.size.y() - a.z()) / d.z(),
               z1 = (o.position.z() + o.size.y() - a.z()) / d.z();
        if (z0 > z1) std::swap(z0, z1);
        t0 = std::max(t0, z0);
        t1 = std::min(t1, z1);
      }
    } else {
      for (int k = 0; k < 3; ++k) {
        const double lo = o.position[k] - o.size[k], hi = o.position[k] + o.size[k];
        if (std::abs(d[k]) < 1e-12) {
          if (a[k] < lo || a[k] > hi) t0 = 2;
          continue;
        }
        double s0 = (lo - a[k]) / d[k], s1 = (hi - a[k]) / d[k];
        if (s0 > s1) std::swap(s0, s1);
        t0 = std::max(t0, s0);
        t1 = std::min(t1, s1);
      }
    }
    if (t0 < t1) return true;
  }
  return false;
}

void CheckRoom(const Room& room) {
  const std::string& f = room.file;
  if (room.mounts.empty()) {
    throw InputError(
        f +
        ": mounts: no mounting surface: a camera needs at least one of walls, ceiling, truss or "
        "tripods");
  }
  for (const Eigen::Vector3d& p : VolumeOutline(room.volume)) {
    if (!InsideFloor(room, p.head<2>())) {
      throw InputError(f + ": volume: point " + Point(p) +
                       " of the capture volume lies outside the room's floor");
    }
    if (p.z() < -1e-9 || p.z() > room.height_m + 1e-9) {
      throw InputError(f + ": volume: point " + Point(p) + " of the capture volume lies " +
                       (p.z() < 0 ? "below the floor"
                                  : "above the ceiling (" + std::to_string(room.height_m) + " m)"));
    }
  }
  bool any_place = false;
  for (const Mount& mount : room.mounts) {
    for (int iu = 0; iu < 48 && !any_place; ++iu) {
      for (int iv = 0; iv < 5 && !any_place; ++iv) {
        any_place = CameraPlaceAllowed(
            room, MountPoint(room, mount, Eigen::Vector3d((iu + 0.5) / 48, iv / 4.0, 0.5)));
      }
    }
  }
  if (!any_place) {
    throw InputError(
        f +
        ": mounts: every mount point lies in the capture volume (with 0.3 m to spare) or in an "
        "obstacle: no camera can be placed");
  }
  if (room.lenses.empty())
    throw InputError(f + ": lenses: no lens on offer (give lenses in the room or --lenses)");
  for (const Lens& lens : room.lenses) CheckLensSeesVolume(room, lens);
}

Room LoadRoom(const std::string& path, const std::vector<Lens>& lenses) {
  const YamlNode root = YamlNode::LoadFile(path);
  root.RequireKeys({"name", "room", "mounts", "obstacles", "volume", "marker_diameter_m",
                    "subject_heights_m", "fps", "grid_step_m", "min_views", "min_marker_px",
                    "lenses"});
  Room room;
  room.file = path;
  room.name = root.Get("name", std::filesystem::path(path).stem().string().c_str());
  if (!root.Has("room"))
    root.Fail("needs room: {size_m: [x, y, z]} or {floor_m: [[x, y], ...], height_m}");
  LoadFloor(root["room"], &room);
  if (!root.Has("mounts")) {
    throw InputError(
        path +
        ": no mounts: no mounting surface: a camera needs at least one of walls, ceiling, truss "
        "or tripods");
  }
  for (const YamlNode& m : root["mounts"].Elements()) room.mounts.push_back(LoadMount(m, room));
  if (root.Has("obstacles")) {
    for (const YamlNode& o : root["obstacles"].Elements())
      room.obstacles.push_back(scenarios::LoadProp(o));
  }
  if (!root.Has("volume"))
    root.Fail("needs volume: {shape: box, centre_m, size_m} or {shape: cylinder, ...}");
  room.volume = LoadVolume(root["volume"]);
  room.marker_diameter_m = root.Get("marker_diameter_m", room.marker_diameter_m);
  if (!(room.marker_diameter_m > 0.002 && room.marker_diameter_m < 0.2)) {
    root["marker_diameter_m"].Fail("must be in (0.002, 0.2) m");
  }
  if (root.Has("subject_heights_m")) {
    room.subject_heights_m = root["subject_heights_m"].AsDoubles();
    if (room.subject_heights_m.empty()) root["subject_heights_m"].Fail("needs at least one height");
    for (double h : room.subject_heights_m) {
      if (!(h > 0.5 && h < 2.5)) root["subject_heights_m"].Fail("heights must be in (0.5, 2.5) m");
    }
  }
  room.fps = root.Get("fps", room.fps);
  if (!(room.fps > 0 && room.fps <= 10000)) root["fps"].Fail("must be in (0, 10000]");
  room.grid_step_m = root.Get("grid_step_m", room.grid_step_m);
  if (!(room.grid_step_m >= 0.05 && room.grid_step_m <= 2))
    root["grid_step_m"].Fail("must be in [0.05, 2] m");
  room.min_views = root.Get("min_views", room.min_views);
  if (room.min_views < 2 || room.min_views > 16) root["min_views"].Fail("must be 2 to 16");
  room.min_marker_px = root.Get("min_marker_px", room.min_marker_px);
  if (!(room.min_marker_px >= 1 && room.min_marker_px <= 50))
    root["min_marker_px"].Fail("must be in [1, 50] px");
  if (!lenses.empty()) {
    room.lenses = lenses;
  } else if (root.Has("lenses")) {
    room.lenses = LoadLensList(root["lenses"]);
  }
  if (room.lenses.empty()) room.lenses.push_back(Lens{.name = "paper_512"});
  CheckRoom(room);
  return room;
}

std::vector<Lens> LoadLenses(const std::string& path) {
  const YamlNode root = YamlNode::LoadFile(path);
  root.RequireKeys({"lenses"});
  if (!root.Has("lenses"))
    root.Fail("needs lenses: [{name, width, height, focal_px | focal_mm | fov_deg}, ...]");
  return LoadLensList(root["lenses"]);
}

}  // namespace mocap::plan
