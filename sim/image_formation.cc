#include "sim/image_formation.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"

namespace mocap::sim {
namespace {

uint64_t SplitMix64(uint64_t* state) {
  uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// A 32-bit integer hash with good avalanche (Wellons' "lowbias32"). Noise is a pure function
// of (frame seed, pixel index), so it vectorizes and needs no generator state.
inline uint32_t Hash32(uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return x;
}

// The per-pixel loops, compiled for AVX2 too (chosen at run time) and, with GCC, at -O3 whatever
// the build's level (Clang has no per-function optimize attribute).
#if defined(__clang__)
#define MOCAP_HOT_LOOP __attribute__((target_clones("avx2", "default")))
#else
#define MOCAP_HOT_LOOP __attribute__((target_clones("avx2", "default"), optimize("O3")))
#endif

// Adds sensor noise to `signal` and quantizes: value = black + s + sigma(s) * N(0, 1), where
// sigma(s)^2 = read^2 + shot * s, and N(0, 1) is the Irwin-Hall sum of four 16-bit uniforms from
// two hashes (exact mean and variance; tails cut at 3.46 sigma, beyond what matters for 8 bits).
// Compiled for AVX2 too, chosen at run time: this loop touches every pixel of every frame.
MOCAP_HOT_LOOP void NoiseAndQuantize(const float* signal, uint8_t* out, size_t n, uint32_t seed,
                                     float black, float read2, float shot) {
  constexpr float kScale = 1.7320508f / 65536.0f;  // sqrt(3) / 2^16
  for (size_t i = 0; i < n; ++i) {
    const uint32_t key = seed + 2u * static_cast<uint32_t>(i);
    const uint32_t a = Hash32(key), b = Hash32(key + 1u);
    const float sum = static_cast<float>(a & 0xFFFFu) + static_cast<float>(a >> 16) +
                      static_cast<float>(b & 0xFFFFu) + static_cast<float>(b >> 16);
    const float gaussian = (sum - 2.0f * 65535.0f) * kScale;
    const float s = signal[i];
    const float x = black + s + std::sqrt(read2 + shot * s) * gaussian + 0.5f;
    out[i] = static_cast<uint8_t>(std::min(std::max(x, 0.0f), 255.0f));
  }
}

// The faint body and studio: each sensor pixel takes the GL shade behind it (index -1: none).
MOCAP_HOT_LOOP void GatherBackground(const int32_t* index, const uint8_t* shade, float gain,
                                     float* signal, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    const int32_t g = index[i];
    signal[i] = g >= 0 ? gain * static_cast<float>(shade[g]) : 0.0f;
  }
}

}  // namespace

const OptionTable<ImageFormationOptions>& RenderOptionKeys() {
  using O = ImageFormationOptions;
  static const OptionTable<O> kKeys = {
      {"supersampling", &O::supersampling, Closed(1, 16)},
      {"gl_scale", &O::gl_scale, Closed(0.25, 1)},
      {"psf_sigma_px", &O::psf_sigma_px, Closed(0, 5), "px"},
      {"marker_level_dn", &O::marker_level_dn, AboveUpTo(0, 1000), "DN"},
      {"body_gain", &O::body_gain, Closed(0, 1)},
  };
  return kKeys;
}

const OptionTable<ImageFormationOptions>& SensorNoiseOptionKeys() {
  using O = ImageFormationOptions;
  static const OptionTable<O> kKeys = {
      {"enabled", &O::noise},
      {"read_noise_dn", &O::read_noise_dn, Closed(0, 50), "DN"},
      {"shot_noise_dn2_per_dn", &O::shot_noise_dn2_per_dn, Closed(0, 10), "DN^2 per DN"},
      {"black_level_dn", &O::black_level_dn, FromBelow(0, 128), "DN"},
  };
  return kKeys;
}

std::string ImageFormationOptions::Validate() const {
  if (const std::string r = CheckRanges(RenderOptionKeys(), *this); !r.empty()) return r;
  return CheckRanges(SensorNoiseOptionKeys(), *this);
}

uint64_t FrameNoiseSeed(uint64_t scenario_seed, int64_t frame_id, int camera_index) {
  uint64_t s =
      scenario_seed * 0x100000001B3ull ^ static_cast<uint64_t>(frame_id) * 0x9E3779B97F4A7C15ull;
  s ^= static_cast<uint64_t>(camera_index + 1) * 0xD1B54A32D192ED03ull;
  return SplitMix64(&s);
}

ImageFormer::ImageFormer(const recon::RigCamera& camera, const ImageFormationOptions& options)
    : camera_(camera), options_(options), geometry_(GlViewFor(camera, options.gl_scale)) {
  const std::string problem = options.Validate();
  if (!problem.empty()) throw InputError("image formation: " + problem);
  const int w = camera.intrinsics.width, h = camera.intrinsics.height;
  background_index_.assign(static_cast<size_t>(w) * h, -1);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const Eigen::Vector2d ray = recon::CamFromImg(camera.intrinsics, Eigen::Vector2d(u, v));
      int i, j;
      if (geometry_.PixelOf(ray.x(), ray.y(), &i, &j)) {
        background_index_[static_cast<size_t>(v) * w + u] = j * geometry_.width + i;
      }
    }
  }
  if (options.psf_sigma_px > 0) {
    const int radius = static_cast<int>(std::ceil(3 * options.psf_sigma_px));
    double total = 0;
    for (int k = -radius; k <= radius; ++k) {
      psf_.push_back(static_cast<float>(
          std::exp(-0.5 * k * k / (options.psf_sigma_px * options.psf_sigma_px))));
      total += psf_.back();
    }
    for (float& t : psf_) t = static_cast<float>(t / total);
  } else {
    psf_ = {1.0f};
  }
}

namespace {

constexpr int kMaxTimeSamples = 24;

// One marker's sweep over the exposure, in the camera's frame, as a pixel's coverage needs it.
struct Sweep {
  const std::vector<Eigen::Vector3d>* centres = nullptr;  // the time samples
  int steps = 0;
  double px_per_m[kMaxTimeSamples];  // pixels per metre at each time sample's depth
  double radius_m = 0;
  int supersampling = 1;
  float weight = 0;               // of one sub-sample at one time sample
  double z_front = 0, z_mid = 0;  // a GL surface in front of the sphere, or cutting into its
                                  // front half, may hide part of it
  double edge_reach = 0;          // how far round a pixel to look for an occluding edge
};

// Exact rays for the pixels near an occluding edge: the oracle, told about the marker at its
// first ray.
struct ExactRays {
  OcclusionOracle* oracle = nullptr;
  Eigen::Vector3d eye;
  Eigen::Matrix3d world_from_cam;
  Eigen::Vector3d sweep_centre;  // the sweep's bounding sphere: every exact ray ends inside it
  double sweep_radius = 0;
  bool focused = false;
  // The first surface's depth along the camera's axis on ray d (camera frame, d.z = 1).
  double Depth(const Eigen::Vector3d& d) {
    if (!focused) {
      oracle->Focus(eye, sweep_centre, sweep_radius);
      focused = true;
    }
    const double hit = oracle->FirstHit(eye, (world_from_cam * d).normalized());
    return hit < 0 ? GlView::kFarM : hit / std::sqrt(d.squaredNorm());
  }
};

// An occluding edge near the pixel whose centre's ray is n0 (du, dv: its axes): GL depth in
// front of the marker at some of its neighbours, not at all, or a surface cutting into it.
bool NearOccludingEdge(const GlView& gl, const Sweep& sweep, const Eigen::Vector2d& n0,
                       const Eigen::Vector2d& du, const Eigen::Vector2d& dv) {
  int in_front = 0;
  bool cutting = false;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const Eigen::Vector2d n = n0 + sweep.edge_reach * (dx * du + dy * dv);
      const float z = gl.DepthAt(n.x(), n.y());
      in_front += z < sweep.z_front ? 1 : 0;
      if (z >= sweep.z_front && z <= sweep.z_mid) cutting = true;
    }
  }
  return cutting || (in_front > 0 && in_front < 9);
}

// The share of pixel q that the marker's sweep lights: over its sub-samples and the time
// samples, what the sphere covers and nothing hides. `exact`: null without an oracle.
float CoverPixel(const recon::Camera& cam, const GlView& gl, const Sweep& sweep,
                 const Eigen::Vector2d& q, ExactRays* exact) {
  // Undistortion is smooth: across one pixel it is affine to 1e-7 px, so sub-sample rays come
  // from the pixel centre's ray and two differences.
  const Eigen::Vector2d n0 = recon::CamFromImg(cam, q);
  const Eigen::Vector2d du = (recon::CamFromImg(cam, q + Eigen::Vector2d(0.5, 0)) -
                              recon::CamFromImg(cam, q - Eigen::Vector2d(0.5, 0)));
  const Eigen::Vector2d dv = (recon::CamFromImg(cam, q + Eigen::Vector2d(0, 0.5)) -
                              recon::CamFromImg(cam, q - Eigen::Vector2d(0, 0.5)));
  const bool use_exact = exact != nullptr && NearOccludingEdge(gl, sweep, n0, du, dv);
  const int S = sweep.supersampling;
  const double r = sweep.radius_m;
  double z_hits[kMaxTimeSamples];
  float coverages[kMaxTimeSamples];
  float acc = 0;
  for (int sy = 0; sy < S; ++sy) {
    for (int sx = 0; sx < S; ++sx) {
      const Eigen::Vector2d ray = n0 + ((sx + 0.5) / S - 0.5) * du + ((sy + 0.5) / S - 0.5) * dv;
      const Eigen::Vector3d d(ray.x(), ray.y(), 1.0);
      const double dd = d.squaredNorm();
      // How much of this sub-sample the sphere covers at each time sample: the signed distance
      // of the ray from the sphere's silhouette, in pixels, ramped over one sub-sample
      // (analytic anti-aliasing: few sub-samples give the exact area).
      int n_hits = 0;
      for (int k = 0; k < sweep.steps; ++k) {
        const Eigen::Vector3d& c = (*sweep.centres)[k];
        const double b = d.dot(c);
        const double perp2 = std::max(0.0, c.squaredNorm() - b * b / dd);
        const double inside_px = (r - std::sqrt(perp2)) * sweep.px_per_m[k];
        const double coverage = std::clamp(0.5 + inside_px * S, 0.0, 1.0);
        if (coverage <= 0) continue;
        // Depth where the ray enters the sphere (or passes closest, on the ramp outside).
        const double disc = std::max(0.0, b * b - dd * (c.squaredNorm() - r * r));
        z_hits[n_hits] = (b - std::sqrt(disc)) / dd;  // d.z = 1: the parameter is depth
        coverages[n_hits++] = static_cast<float>(coverage);
      }
      if (n_hits == 0) continue;
      // What hides it: the GL depth, or the exact first surface near an edge.
      const double occluder = use_exact ? exact->Depth(d) : gl.DepthAt(ray.x(), ray.y());
      for (int i = 0; i < n_hits; ++i)
        acc += occluder < z_hits[i] - 0.002 ? 0.0f : sweep.weight * coverages[i];
    }
  }
  return acc;
}

// The lens PSF (separable, `psf` centred) over a patch of coverage (pw x ph), its light added
// to the signal (w wide) at (u_lo, v_lo).
void AddBlurred(const std::vector<float>& psf, const std::vector<float>& cover, int pw, int ph,
                float level, int u_lo, int v_lo, int w, std::vector<float>* tmp,
                std::vector<float>* signal) {
  const int psf_r = static_cast<int>(psf.size() / 2);
  tmp->assign(cover.size(), 0.0f);
  for (int y = 0; y < ph; ++y) {
    for (int x = 0; x < pw; ++x) {
      float s = 0;
      for (int k = -psf_r; k <= psf_r; ++k) {
        const int xx = x + k;
        if (xx >= 0 && xx < pw) s += psf[k + psf_r] * cover[static_cast<size_t>(y) * pw + xx];
      }
      (*tmp)[static_cast<size_t>(y) * pw + x] = s;
    }
  }
  for (int y = 0; y < ph; ++y) {
    for (int x = 0; x < pw; ++x) {
      float s = 0;
      for (int k = -psf_r; k <= psf_r; ++k) {
        const int yy = y + k;
        if (yy >= 0 && yy < ph) s += psf[k + psf_r] * (*tmp)[static_cast<size_t>(yy) * pw + x];
      }
      (*signal)[static_cast<size_t>(v_lo + y) * w + (u_lo + x)] += level * s;
    }
  }
}

}  // namespace

void ImageFormer::AddMarker(const GlView& gl, const MarkerExposure& m, OcclusionOracle* oracle,
                            std::vector<float>* signal) const {
  const recon::Camera& cam = camera_.intrinsics;
  const int w = cam.width, h = cam.height;
  const Eigen::Vector3d c0 = camera_.cam_from_world * m.start;
  const Eigen::Vector3d c1 = camera_.cam_from_world * m.end;
  const double r = m.radius_m;
  if (c0.z() < r + 0.05 || c1.z() < r + 0.05) return;  // at or behind the lens
  const Eigen::Vector2d p0 = recon::ImgFromCam(cam, c0), p1 = recon::ImgFromCam(cam, c1);
  const double radius_px = std::max(cam.fx(), cam.fy()) * r / std::min(c0.z(), c1.z()) * 1.05 + 0.5;
  if (radius_px > 100) return;  // a marker touching the lens is not a marker image
  const int psf_r = static_cast<int>(psf_.size() / 2);
  const int pad = static_cast<int>(std::ceil(radius_px)) + psf_r + 1;
  const int u_lo = std::max(0, static_cast<int>(std::floor(std::min(p0.x(), p1.x()))) - pad);
  const int u_hi = std::min(w - 1, static_cast<int>(std::ceil(std::max(p0.x(), p1.x()))) + pad);
  const int v_lo = std::max(0, static_cast<int>(std::floor(std::min(p0.y(), p1.y()))) - pad);
  const int v_hi = std::min(h - 1, static_cast<int>(std::ceil(std::max(p0.y(), p1.y()))) + pad);
  if (u_lo > u_hi || v_lo > v_hi) return;
  const int pw = u_hi - u_lo + 1, ph = v_hi - v_lo + 1;

  // Time samples over the exposure: enough that the sweep is smooth at sub-pixel scale.
  const double sweep_px = (p1 - p0).norm();
  Sweep sweep;
  sweep.steps = std::clamp(static_cast<int>(std::ceil(sweep_px / 0.2)) + 1, 1, kMaxTimeSamples);
  std::vector<Eigen::Vector3d>& centres = scratch_centres_;
  centres.resize(sweep.steps);
  for (int k = 0; k < sweep.steps; ++k) {
    const double a = sweep.steps == 1 ? 0.5 : static_cast<double>(k) / (sweep.steps - 1);
    centres[k] = c0 + (c1 - c0) * a;
    sweep.px_per_m[k] = std::max(cam.fx(), cam.fy()) / centres[k].z();
  }
  sweep.centres = &centres;
  sweep.radius_m = r;
  sweep.supersampling = options_.supersampling;
  sweep.weight = 1.0f / static_cast<float>(sweep.supersampling * sweep.supersampling * sweep.steps);
  sweep.z_front = std::min(c0.z(), c1.z()) - r;
  sweep.z_mid = std::max(c0.z(), c1.z());
  sweep.edge_reach = 0.75 / gl.scale;  // to the neighbouring GL pixels
  ExactRays exact;
  if (oracle != nullptr) {
    exact.oracle = oracle;
    exact.eye = camera_.CenterInWorld();
    exact.world_from_cam = camera_.cam_from_world.rotation.conjugate().toRotationMatrix();
    exact.sweep_centre = 0.5 * (m.start + m.end);
    exact.sweep_radius = r + 0.5 * (m.end - m.start).norm();
  }

  const Eigen::Vector2d seg = p1 - p0;
  const double seg2 = std::max(seg.squaredNorm(), 1e-12);
  const double reach = radius_px + 0.75;  // a pixel further than this from the sweep is dark
  std::vector<float>& cover = scratch_cover_;
  cover.assign(static_cast<size_t>(pw) * ph, 0.0f);
  for (int v = v_lo; v <= v_hi; ++v) {
    for (int u = u_lo; u <= u_hi; ++u) {
      const Eigen::Vector2d q(u, v);
      const double a = std::clamp((q - p0).dot(seg) / seg2, 0.0, 1.0);
      if ((q - (p0 + a * seg)).norm() > reach) continue;
      cover[static_cast<size_t>(v - v_lo) * pw + (u - u_lo)] =
          CoverPixel(cam, gl, sweep, q, oracle != nullptr ? &exact : nullptr);
    }
  }
  AddBlurred(psf_, cover, pw, ph, static_cast<float>(options_.marker_level_dn), u_lo, v_lo, w,
             &scratch_tmp_, signal);
}

void ImageFormer::Form(const GlView& gl, const std::vector<MarkerExposure>& markers,
                       uint64_t noise_seed, Image* out, OcclusionOracle* oracle) const {
  MOCAP_CHECK(gl.width == geometry_.width && gl.height == geometry_.height);
  const int w = camera_.intrinsics.width, h = camera_.intrinsics.height;
  const size_t n = static_cast<size_t>(w) * h;
  std::vector<float>& signal = signal_;
  signal.resize(n);
  GatherBackground(background_index_.data(), gl.shade.data(),
                   static_cast<float>(options_.body_gain), signal.data(), n);
  for (const MarkerExposure& m : markers) AddMarker(gl, m, oracle, &signal);

  out->width = w;
  out->height = h;
  out->pixels.resize(n);
  const float black = static_cast<float>(options_.black_level_dn);
  if (!options_.noise) {
    for (size_t i = 0; i < n; ++i) {
      out->pixels[i] = static_cast<uint8_t>(std::min(255.0f, black + signal[i] + 0.5f));
    }
    return;
  }
  NoiseAndQuantize(signal.data(), out->pixels.data(), n,
                   static_cast<uint32_t>(noise_seed ^ (noise_seed >> 32)), black,
                   static_cast<float>(options_.read_noise_dn * options_.read_noise_dn),
                   static_cast<float>(options_.shot_noise_dn2_per_dn));
}

}  // namespace mocap::sim
