#include "capture/analytic_observer.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "core/error.h"
#include "core/random_draws.h"
#include "sim/image_formation.h"

namespace mocap::capture {
namespace {

// A ring just inside the rim and a few lines over the disk decide whether a marker is whole,
// hidden, or needs the fine lines (the twin's truth uses 48 and 37: the ring's gaps hide at most
// a 0.1 mm sagitta, far inside the unsampled 3% band at the rim).
constexpr int kCoarseSightLines = 7;
constexpr int kRimSightLines = 24;
constexpr double kRimRadius = 0.97;
// A sight line is clear unless something is hit this far before it enters the sphere (as in the
// twin's truth and in image formation).
constexpr double kHitToleranceM = 0.002;
// Time samples are spread one per this much of the image's sweep.
constexpr double kTimeStepPx = 0.5;
// Sweeps longer than this are checked for occluding edges at their ends too.
constexpr double kLongSweepPx = 1.0;

// `n` points spread evenly over the unit disk, equal area each (sunflower pattern).
std::vector<Eigen::Vector2d> Sunflower(int n) {
  std::vector<Eigen::Vector2d> out(n);
  for (int s = 0; s < n; ++s) {
    const double rho = std::sqrt((s + 0.5) / n);
    const double angle = s * 2.39996322972865332;  // the golden angle
    out[s] = rho * Eigen::Vector2d(std::cos(angle), std::sin(angle));
  }
  return out;
}

}  // namespace

// Area-weighted moments of an image region: weight (px^2), mean (px), covariance (px^2). Not in
// the anonymous namespace: AnalyticObserver::Image, of external linkage, holds one.
struct ImageMoments {
  double weight = 0;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
};

namespace {

ImageMoments Combine(const std::vector<const ImageMoments*>& parts) {
  ImageMoments out;
  for (const ImageMoments* p : parts) {
    out.weight += p->weight;
    out.mean += p->weight * p->mean;
  }
  if (out.weight <= 0) return out;
  out.mean /= out.weight;
  for (const ImageMoments* p : parts) {
    const Eigen::Vector2d d = p->mean - out.mean;
    out.cov += p->weight * (p->cov + d * d.transpose());
  }
  out.cov /= out.weight;
  return out;
}

// The detector's view of a covariance widened by `extra` on both axes (the PSF, the pixels).
BlobMoments AsDetected(const Eigen::Matrix2d& cov, double extra) {
  return {cov(0, 0) + extra, cov(0, 1), cov(1, 1) + extra};
}

// Light points standing for an image in the join test: (pixel, area in px^2).
struct Splat {
  Eigen::Vector2d pixel;
  double area;
};

}  // namespace

// One marker's image in one camera, before merging.
struct AnalyticObserver::Image {
  int marker = -1;
  double radius_px = 0;                               // projected radius
  double share = 0;                                   // visible share of the disk
  ImageMoments moments;                               // of the visible part
  Eigen::Vector2d sweep = Eigen::Vector2d::Zero();    // of its centre over the exposure, px
  Eigen::Matrix2d jac = Eigen::Matrix2d::Identity();  // disk coordinates (radii) to pixels
  bool whole = false;                   // the whole disk, on the sensor: `points` is empty
  std::vector<Eigen::Vector2d> points;  // image points of the clear sight lines (partial only)
};

// Whether the detector's blob of `a` would take in `b`: the two images' light, spread by the PSF
// and the pixels, on the pixel grid round them, and an 8-connected path of pixels over the grow
// threshold from one centroid's pixel to the other's. (A gap between disks alone does not
// decide it: whether the tails meet over the threshold depends on where the pixels fall, and
// the rendered frames join pairs 3.0-3.5 px apart about half the time.)
bool AnalyticObserver::Joined(const Image& a, const Image& b) const {
  constexpr int kSplatPoints = 64;
  std::vector<Splat> splats;
  auto add = [&](const Image& im) {
    const double area = im.moments.weight;
    if (im.whole) {
      // The disk swept over the exposure: each point at its own time.
      for (int s = 0; s < kSplatPoints; ++s) {
        const double t = std::fmod(s * 0.6180339887, 1.0) - 0.5;
        splats.push_back(
            {im.moments.mean + im.jac * splat_[s] + t * im.sweep, area / kSplatPoints});
      }
    } else {
      const size_t stride = std::max<size_t>(1, im.points.size() / kSplatPoints);
      const size_t used = (im.points.size() + stride - 1) / stride;
      for (size_t s = 0; s < im.points.size(); s += stride)
        splats.push_back({im.points[s], area / used});
    }
  };
  add(a);
  add(b);
  Eigen::Vector2d lo = splats.front().pixel, hi = lo;
  for (const Splat& s : splats) {
    lo = lo.cwiseMin(s.pixel);
    hi = hi.cwiseMax(s.pixel);
  }
  const double sigma2 = options_.psf_sigma_px * options_.psf_sigma_px + 1.0 / 12.0;
  const double reach = 3 * std::sqrt(sigma2) + 1;
  const int u0 = static_cast<int>(std::floor(lo.x() - reach)),
            v0 = static_cast<int>(std::floor(lo.y() - reach));
  const int w = static_cast<int>(std::ceil(hi.x() + reach)) - u0 + 1,
            h = static_cast<int>(std::ceil(hi.y() + reach)) - v0 + 1;
  if (w * h > 4096) return false;  // images this far apart do not join
  // Separable Gaussian per point: signal(u, v) = level sum_s area_s gx_s(u) gy_s(v).
  std::vector<double> gx(splats.size() * w), gy(splats.size() * h),
      signal(static_cast<size_t>(w) * h, 0.0);
  const double norm = options_.marker_level_dn / (2 * M_PI * sigma2);
  for (size_t s = 0; s < splats.size(); ++s) {
    for (int i = 0; i < w; ++i) {
      const double d = u0 + i - splats[s].pixel.x();
      gx[s * w + i] = std::exp(-0.5 * d * d / sigma2);
    }
    for (int j = 0; j < h; ++j) {
      const double d = v0 + j - splats[s].pixel.y();
      gy[s * h + j] = norm * splats[s].area * std::exp(-0.5 * d * d / sigma2);
    }
  }
  for (size_t s = 0; s < splats.size(); ++s) {
    for (int j = 0; j < h; ++j) {
      const double y = gy[s * h + j];
      if (y < 1e-3) continue;
      for (int i = 0; i < w; ++i) signal[static_cast<size_t>(j) * w + i] += y * gx[s * w + i];
    }
  }
  // The sensor rounds black + signal + noise to DN: a pixel reaches the grow threshold from half
  // a DN below it, and the noise lets a path through a little lower still.
  const double threshold =
      options_.detector.grow_threshold - options_.black_level_dn - 0.5 - options_.join_noise_dn;
  auto index = [&](const Eigen::Vector2d& p) {
    const int i = std::clamp(static_cast<int>(std::lround(p.x())) - u0, 0, w - 1);
    const int j = std::clamp(static_cast<int>(std::lround(p.y())) - v0, 0, h - 1);
    return j * w + i;
  };
  const int from = index(a.moments.mean), to = index(b.moments.mean);
  if (signal[from] < threshold || signal[to] < threshold) return false;
  std::vector<char> seen(signal.size(), 0);
  std::vector<int> stack = {from};
  seen[from] = 1;
  while (!stack.empty()) {
    const int at = stack.back();
    stack.pop_back();
    if (at == to) return true;
    const int i = at % w, j = at / w;
    for (int dj = -1; dj <= 1; ++dj) {
      for (int di = -1; di <= 1; ++di) {
        const int ni = i + di, nj = j + dj;
        if (ni < 0 || nj < 0 || ni >= w || nj >= h) continue;
        const int n = nj * w + ni;
        if (seen[n] || signal[n] < threshold) continue;
        seen[n] = 1;
        stack.push_back(n);
      }
    }
  }
  return false;
}

const OptionTable<AnalyticObserverOptions>& AnalyticObservationKeys() {
  using O = AnalyticObserverOptions;
  static const OptionTable<O> kKeys = {
      {"centroid_noise_px", &O::centroid_noise_px, Closed(0, 5), "px"},
      {"min_visible_share", &O::min_visible_share, Closed(0, 1)},
  };
  return kKeys;
}

std::string AnalyticObserverOptions::Validate() const {
  if (const std::string r = CheckRanges(AnalyticObservationKeys(), *this); !r.empty()) return r;
  if (!(exposure_s >= 0 && exposure_s <= 0.1)) return "exposure_s must be 0 .. 0.1";
  if (!(centroid_noise_px >= 0 && centroid_noise_px <= 5))
    return "centroid_noise_px must be 0 .. 5";
  if (!(min_visible_share >= 0 && min_visible_share <= 1))
    return "min_visible_share must be 0 .. 1";
  if (!(merge_gap_px >= 0 && merge_gap_px <= 20)) return "merge_gap_px must be 0 .. 20";
  if (!(join_noise_dn >= 0 && join_noise_dn <= 10)) return "join_noise_dn must be 0 .. 10";
  if (!(marker_level_dn > 0 && marker_level_dn <= 1000))
    return "marker_level_dn must be in (0, 1000]";
  if (!(black_level_dn >= 0 && black_level_dn < detector.grow_threshold)) {
    return "black_level_dn must be 0 .. below the detector's grow_threshold";
  }
  if (!(psf_sigma_px >= 0 && psf_sigma_px <= 5)) return "psf_sigma_px must be 0 .. 5";
  if (!(grow_px >= 0 && grow_px <= 10)) return "grow_px must be 0 .. 10";
  if (sight_lines < 16 || sight_lines > 10000) return "sight_lines must be 16 .. 10000";
  if (max_time_samples < 1 || max_time_samples > 64) return "max_time_samples must be 1 .. 64";
  const std::string detector_problem = detector.Validate();
  if (!detector_problem.empty()) return "detector: " + detector_problem;
  return "";
}

AnalyticObserver::AnalyticObserver(const sim::HumanoidModel& model, const recon::Rig& rig,
                                   const AnalyticObserverOptions& options)
    : model_(model), rig_(rig), options_(options) {
  const std::string problem = options.Validate();
  if (!problem.empty()) throw InputError("analytic observer: " + problem);
  coarse_ = Sunflower(kCoarseSightLines);
  splat_ = Sunflower(64);
  for (int steps = 1; steps <= options.max_time_samples; ++steps) {
    fine_.push_back(Sunflower((options.sight_lines + steps - 1) / steps));
  }
  for (int s = 0; s < kRimSightLines; ++s) {
    const double angle = 2 * M_PI * s / kRimSightLines;
    rim_.push_back(kRimRadius * Eigen::Vector2d(std::cos(angle), std::sin(angle)));
  }
}

// One marker's sweep over the exposure as one camera sees it.
struct AnalyticObserver::Sweep {
  Eigen::Vector3d eye;                 // the camera's centre (world)
  Eigen::Vector3d centre, start, end;  // world: mid-exposure, and the sweep's ends
  double half_sweep_m = 0;
  Eigen::Vector2d c_mid, c_start;  // pixels: the centre's image at mid-exposure and start
  Eigen::Vector2d sweep;           // of the centre's image over the exposure, px
  double radius_m = 0, radius_px = 0;
  bool inside = false;     // the swept disk lies wholly on the sensor
  int steps = 1;           // time samples
  Eigen::Vector3d e1, e2;  // the disk facing the eye: its axes (world)
  Eigen::Matrix2d jac;     // disk coordinates (radii) to pixels
  Eigen::Vector3d CentreAt(int t) const {
    return steps == 1
               ? centre
               : Eigen::Vector3d(start + (end - start) * (static_cast<double>(t) / (steps - 1)));
  }
  Eigen::Vector2d PixelAt(int t) const {
    return steps == 1 ? c_mid
                      : Eigen::Vector2d(c_start + sweep * (static_cast<double>(t) / (steps - 1)));
  }
};

std::optional<AnalyticObserver::Sweep> AnalyticObserver::SweepIn(
    const recon::RigCamera& cam, const Eigen::Vector3d& eye, const Eigen::Matrix3d& world_from_cam,
    const Eigen::Vector3d& marker, double r, const Eigen::Vector3d& half_sweep) const {
  const recon::Camera& intr = cam.intrinsics;
  Sweep v;
  v.radius_m = r;
  v.eye = eye;
  v.centre = marker;
  v.start = marker - half_sweep;
  v.end = marker + half_sweep;
  v.half_sweep_m = half_sweep.norm();
  const Eigen::Vector3d p_mid = cam.cam_from_world * marker;
  const Eigen::Vector3d p_start = cam.cam_from_world * v.start, p_end = cam.cam_from_world * v.end;
  if (std::min(p_start.z(), p_end.z()) < r + 0.05) return std::nullopt;  // at or behind the lens
  v.c_mid = recon::ImgFromCam(intr, p_mid);
  v.c_start = recon::ImgFromCam(intr, p_start);
  v.sweep = recon::ImgFromCam(intr, p_end) - v.c_start;
  v.radius_px = intr.fx() * r / p_mid.z();
  const double reach = v.radius_px + 0.5 * v.sweep.norm();
  const double u_max = intr.width - 0.5, v_max = intr.height - 0.5;
  if (v.c_mid.x() < -0.5 - reach || v.c_mid.y() < -0.5 - reach || v.c_mid.x() > u_max + reach ||
      v.c_mid.y() > v_max + reach) {
    return std::nullopt;  // wholly off the sensor
  }
  v.inside = v.c_mid.x() - reach >= -0.5 && v.c_mid.y() - reach >= -0.5 &&
             v.c_mid.x() + reach <= u_max && v.c_mid.y() + reach <= v_max;
  v.steps = std::clamp(static_cast<int>(std::lround(v.sweep.norm() / kTimeStepPx)) + 1, 1,
                       options_.max_time_samples);
  // The disk facing the eye (perpendicular to the line of sight, basis as in the twin's truth).
  const Eigen::Vector3d axis = (marker - eye).normalized();
  v.e1 = axis.cross(world_from_cam.col(1)).normalized();
  v.e2 = axis.cross(v.e1);
  // The lens maps the disk's (e1, e2) coordinates (in marker radii) to pixels affinely: across a
  // marker's few pixels the distortion's curvature moves a point by under 1e-3 px.
  v.jac.col(0) = (recon::ImgFromCam(intr, cam.cam_from_world * (marker + r * v.e1)) -
                  recon::ImgFromCam(intr, cam.cam_from_world * (marker - r * v.e1))) /
                 2;
  v.jac.col(1) = (recon::ImgFromCam(intr, cam.cam_from_world * (marker + r * v.e2)) -
                  recon::ImgFromCam(intr, cam.cam_from_world * (marker - r * v.e2))) /
                 2;
  return v;
}

namespace {

// Sight lines from the eye through points of a marker's disk (q: disk coordinates, radii):
// whether one reaches the sphere before anything of the body.
class SightLines {
 public:
  SightLines(const mjModel* m, const mjData* data, const Eigen::Vector3d& eye,
             const Eigen::Vector3d& centre, double radius_m, double half_sweep_m,
             const Eigen::Vector3d& e1, const Eigen::Vector3d& e2)
      // Every ray of this marker ends inside the sweep's bounding sphere.
      : cone_(m, data, eye, centre, radius_m + half_sweep_m),
        eye_(eye),
        r_(radius_m),
        e1_(e1),
        e2_(e2) {}
  bool Clear(const Eigen::Vector3d& centre, const Eigen::Vector2d& q) const {
    if (cone_.clear()) return true;  // nothing near any of them
    const Eigen::Vector3d to_centre = centre - eye_;
    const Eigen::Vector3d unit = (to_centre + r_ * (q.x() * e1_ + q.y() * e2_)).normalized();
    const double b = unit.dot(to_centre);
    const double entry = b - std::sqrt(std::max(0.0, b * b - (to_centre.squaredNorm() - r_ * r_)));
    const double hit = cone_.FirstHit(eye_, unit);
    return hit < 0 || hit > entry - kHitToleranceM;
  }

 private:
  sim::SightCone cone_;
  Eigen::Vector3d eye_;
  double r_;
  Eigen::Vector3d e1_, e2_;
};

}  // namespace

void AnalyticObserver::ObserveCamera(const mjData* data, int camera,
                                     const std::vector<Eigen::Vector3d>& markers,
                                     const std::vector<Eigen::Vector3d>& velocities,
                                     std::vector<Image>* images) const {
  const recon::RigCamera& cam = rig_.cameras[camera];
  const Eigen::Vector3d eye = cam.CenterInWorld();
  const Eigen::Matrix3d world_from_cam = cam.cam_from_world.rotation.conjugate().toRotationMatrix();
  for (size_t k = 0; k < markers.size(); ++k) {
    const Eigen::Vector3d half_sweep =
        velocities.empty() ? Eigen::Vector3d::Zero()
                           : Eigen::Vector3d(velocities[k] * (0.5 * options_.exposure_s));
    const std::optional<Sweep> v = SweepIn(cam, eye, world_from_cam, markers[k],
                                           model_.marker_radius(static_cast<int>(k)), half_sweep);
    if (!v) continue;
    std::optional<Image> image = ImageOf(data, cam, *v);
    if (!image) continue;
    image->marker = static_cast<int>(k);
    images->push_back(std::move(*image));
  }
}

std::optional<AnalyticObserver::Image> AnalyticObserver::ImageOf(const mjData* data,
                                                                 const recon::RigCamera& cam,
                                                                 const Sweep& v) const {
  const double r = v.radius_m;
  const SightLines sight(model_.model(), data, v.eye, v.centre, r, v.half_sweep_m, v.e1, v.e2);
  // Whole or hidden: the rim ring and a few inner lines at the middle of the sweep (and at its
  // ends when it is longer than a pixel: an edge that reaches into the disk only at the ends of
  // a shorter one hides under 0.5 px of it for part of the exposure). Occluders are convex and
  // larger than a marker's disk, so one that enters the disk crosses the ring.
  int clear_lines = 0, lines = 0;
  std::vector<int> checked = {v.steps / 2};
  if (v.sweep.norm() > kLongSweepPx) checked = {0, v.steps / 2, v.steps - 1};
  for (int t : checked) {
    for (const std::vector<Eigen::Vector2d>* pattern : {&coarse_, &rim_}) {
      for (const Eigen::Vector2d& q : *pattern) {
        clear_lines += sight.Clear(v.CentreAt(t), q) ? 1 : 0;
        ++lines;
      }
    }
  }
  if (clear_lines == 0) return std::nullopt;  // hidden
  Image image;
  image.radius_px = v.radius_px;
  image.sweep = v.sweep;
  image.jac = v.jac;
  if (clear_lines == lines && v.inside) {
    // Whole: the disk's moments through the lens's local linear map, plus the sweep's.
    image.whole = true;
    image.share = 1;
    image.moments.weight = M_PI * v.radius_px * v.radius_px;
    image.moments.mean = v.c_mid;
    image.moments.cov = 0.25 * v.jac * v.jac.transpose() + v.sweep * v.sweep.transpose() / 12.0;
    return image;
  }
  // Partly hidden, or cut by the sensor's edge: the fine lines, shared out over the time
  // samples, the pattern turned from one sample to the next so that their edges do not line up.
  const bool rays_needed = clear_lines != lines;
  const std::vector<Eigen::Vector2d>& fine = fine_[v.steps - 1];
  const double u_max = cam.intrinsics.width - 0.5, v_max = cam.intrinsics.height - 0.5;
  int total = 0;
  for (int t = 0; t < v.steps; ++t) {
    const Eigen::Vector3d centre = v.CentreAt(t);
    const Eigen::Vector2d pixel_centre = v.PixelAt(t);
    const double angle = M_PI * t / v.steps;
    const double ca = std::cos(angle), sa = std::sin(angle);
    for (const Eigen::Vector2d& f : fine) {
      ++total;
      const Eigen::Vector2d q(ca * f.x() - sa * f.y(), sa * f.x() + ca * f.y());
      const Eigen::Vector2d pixel = pixel_centre + v.jac * q;
      if (!(pixel.x() >= -0.5 && pixel.y() >= -0.5 && pixel.x() <= u_max && pixel.y() <= v_max))
        continue;
      if (rays_needed && !sight.Clear(centre, q)) continue;
      image.points.push_back(pixel);
    }
  }
  if (image.points.empty()) return std::nullopt;
  image.share = static_cast<double>(image.points.size()) / total;
  ImageMoments& mo = image.moments;
  mo.weight = image.share * M_PI * v.radius_px * v.radius_px;
  for (const Eigen::Vector2d& p : image.points) mo.mean += p;
  mo.mean /= static_cast<double>(image.points.size());
  for (const Eigen::Vector2d& p : image.points) mo.cov += (p - mo.mean) * (p - mo.mean).transpose();
  mo.cov /= static_cast<double>(image.points.size());
  return image;
}

recon::ObservationFrame AnalyticObserver::Observe(
    const mjData* data, int64_t frame_id, const std::vector<Eigen::Vector3d>& markers,
    const std::vector<Eigen::Vector3d>& velocities,
    std::vector<std::vector<AnalyticView>>* views) const {
  MOCAP_CHECK(static_cast<int>(markers.size()) == model_.num_markers());
  MOCAP_CHECK(velocities.empty() || velocities.size() == markers.size());
  const int num_cameras = static_cast<int>(rig_.cameras.size());
  recon::ObservationFrame out;
  out.frame_id = frame_id;
  out.cameras.resize(num_cameras);
  if (views != nullptr) views->assign(num_cameras, std::vector<AnalyticView>(markers.size()));
  const double extra_var = options_.psf_sigma_px * options_.psf_sigma_px + 1.0 / 12.0;
  const DetectorOptions& gates = options_.detector;
  std::vector<Image> images;
  for (int c = 0; c < num_cameras; ++c) {
    images.clear();
    ObserveCamera(data, c, markers, velocities, &images);
    if (views != nullptr) {
      for (const Image& im : images) {
        AnalyticView& v = (*views)[c][im.marker];
        v.visible_share = static_cast<float>(im.share);
        v.centroid = im.moments.mean;
        v.roundness = AsDetected(im.moments.cov, extra_var).Roundness();
      }
    }
    const int n = static_cast<int>(images.size());
    // Images whose visible parts come within the merge gap join (union-find over pairs).
    std::vector<int> parent(n);
    std::iota(parent.begin(), parent.end(), 0);
    auto root = [&](int i) {
      while (parent[i] != i) i = parent[i] = parent[parent[i]];
      return i;
    };
    // Pairs whose disks come within the reach of the PSF's tails are tested on the pixel grid.
    for (int a = 0; a < n; ++a) {
      for (int b = a + 1; b < n; ++b) {
        const Image &ia = images[a], &ib = images[b];
        const double gap = (ia.moments.mean - ib.moments.mean).norm() - ia.radius_px -
                           ib.radius_px - 0.5 * (ia.sweep.norm() + ib.sweep.norm());
        if (gap < options_.merge_gap_px && root(a) != root(b) && Joined(ia, ib))
          parent[root(a)] = root(b);
      }
    }
    std::mt19937_64 rng(sim::FrameNoiseSeed(options_.seed, frame_id, c));
    std::normal_distribution<double> noise(0.0, options_.centroid_noise_px);
    for (int i = 0; i < n; ++i) {
      if (root(i) != i) continue;
      std::vector<const ImageMoments*> parts;
      std::vector<int> members;
      double area_px = 0, visible_px = 0;
      bool seen = false;
      for (int j = 0; j < n; ++j) {
        if (root(j) != i) continue;
        // Too little of a disk in sight gives no blob of its own, but its light joins a blob it
        // touches.
        seen = seen || images[j].share >= options_.min_visible_share;
        parts.push_back(&images[j].moments);
        members.push_back(images[j].marker);
        visible_px += images[j].moments.weight;
        // The blob's pixels: the visible part's equivalent disk grown by the PSF's reach.
        const double equivalent_radius = std::sqrt(images[j].moments.weight / M_PI);
        area_px +=
            M_PI * (equivalent_radius + options_.grow_px) * (equivalent_radius + options_.grow_px);
      }
      if (!seen) continue;
      const ImageMoments blob = Combine(parts);
      const BlobMoments shape = AsDetected(blob.cov, extra_var);
      const double roundness = shape.Roundness();
      // The detector's gates (capture/blob_detector.h).
      if (area_px < gates.min_area_px || area_px > gates.max_area_px) continue;
      bool merged = false;
      if (roundness < gates.min_roundness) {
        if (area_px < gates.merged_min_area_px || roundness < gates.streak_roundness) continue;
        merged = true;
      }
      recon::ImagePoint point;
      point.pixel = blob.mean;
      if (options_.centroid_noise_px > 0) point.pixel += Draw2(noise, rng);
      point.merged = merged;
      if (merged) point.split_px = shape.Split().cast<float>();
      point.roundness = static_cast<float>(roundness);
      point.intensity =
          static_cast<float>(visible_px * (options_.marker_level_dn - options_.black_level_dn));
      if (views != nullptr) {
        for (int marker : members)
          (*views)[c][marker].point = static_cast<int>(out.cameras[c].size());
      }
      out.cameras[c].push_back(point);
    }
  }
  return out;
}

}  // namespace mocap::capture
