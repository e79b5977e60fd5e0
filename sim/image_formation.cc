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

// xoshiro256+ : fast, and plenty for sensor noise.
struct Xoshiro {
  uint64_t s[4];
  explicit Xoshiro(uint64_t seed) {
    for (uint64_t& v : s) v = SplitMix64(&seed);
  }
  uint64_t Next() {
    const uint64_t result = s[0] + s[3];
    const uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = (s[3] << 45) | (s[3] >> 19);
    return result;
  }
  // Standard normal approximated by the Irwin-Hall sum of four uniforms (one 64-bit draw):
  // exact mean and variance, tails cut at 3.46 sigma, which a sensor's noise never reaches
  // usefully anyway.
  float Gaussian() {
    const uint64_t r = Next();
    const uint32_t sum = static_cast<uint32_t>(r & 0xFFFF) + static_cast<uint32_t>((r >> 16) & 0xFFFF) +
                         static_cast<uint32_t>((r >> 32) & 0xFFFF) + static_cast<uint32_t>(r >> 48);
    constexpr float kScale = 1.7320508f / 65536.0f;  // sqrt(3) / 2^16
    return (static_cast<float>(sum) - 2.0f * 65535.0f) * kScale;
  }
};

}  // namespace

std::string ImageFormationOptions::Validate() const {
  if (supersampling < 1 || supersampling > 16) return "supersampling must be 1 .. 16";
  if (!(psf_sigma_px >= 0 && psf_sigma_px <= 5)) return "psf_sigma_px must be 0 .. 5";
  if (!(marker_level_dn > 0 && marker_level_dn <= 1000)) return "marker_level_dn must be in (0, 1000]";
  if (!(body_gain >= 0 && body_gain <= 1)) return "body_gain must be 0 .. 1";
  if (!(black_level_dn >= 0 && black_level_dn < 128)) return "black_level_dn must be 0 .. 127";
  if (!(read_noise_dn >= 0 && read_noise_dn <= 50)) return "read_noise_dn must be 0 .. 50";
  if (!(shot_noise_dn2_per_dn >= 0 && shot_noise_dn2_per_dn <= 10)) {
    return "shot_noise_dn2_per_dn must be 0 .. 10";
  }
  return "";
}

uint64_t FrameNoiseSeed(uint64_t scenario_seed, int64_t frame_id, int camera_index) {
  uint64_t s = scenario_seed * 0x100000001B3ull ^ static_cast<uint64_t>(frame_id) * 0x9E3779B97F4A7C15ull;
  s ^= static_cast<uint64_t>(camera_index + 1) * 0xD1B54A32D192ED03ull;
  return SplitMix64(&s);
}

ImageFormer::ImageFormer(const recon::RigCamera& camera, const ImageFormationOptions& options)
    : camera_(camera), options_(options), geometry_(GlViewFor(camera)) {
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
      psf_.push_back(static_cast<float>(std::exp(-0.5 * k * k / (options.psf_sigma_px * options.psf_sigma_px))));
      total += psf_.back();
    }
    for (float& t : psf_) t = static_cast<float>(t / total);
  } else {
    psf_ = {1.0f};
  }
}

void ImageFormer::AddMarker(const GlView& gl, const MarkerExposure& m, const OcclusionOracle* oracle,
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
  const int steps = std::clamp(static_cast<int>(std::ceil(sweep_px / 0.2)) + 1, 1, 24);
  std::vector<Eigen::Vector3d> centres(steps);
  for (int k = 0; k < steps; ++k) {
    const double a = steps == 1 ? 0.5 : static_cast<double>(k) / (steps - 1);
    centres[k] = c0 + (c1 - c0) * a;
  }
  const int S = options_.supersampling;
  const float weight = 1.0f / static_cast<float>(S * S * steps);
  const Eigen::Vector2d seg = p1 - p0;
  const double seg2 = std::max(seg.squaredNorm(), 1e-12);
  const double reach = radius_px + 0.75;  // a pixel further than this from the sweep is dark

  auto gl_depth = [&gl](const Eigen::Vector2d& ray) {
    int gi, gj;
    return gl.PixelOf(ray.x(), ray.y(), &gi, &gj) ? gl.depth_m[static_cast<size_t>(gj) * gl.width + gi]
                                                  : GlView::kFarM;
  };
  const Eigen::Matrix3d world_from_cam = camera_.cam_from_world.rotation.conjugate().toRotationMatrix();
  const Eigen::Vector3d eye = camera_.CenterInWorld();
  const double z_front = std::min(c0.z(), c1.z()) - r, z_back = std::max(c0.z(), c1.z()) + r;
  std::vector<float> cover(static_cast<size_t>(pw) * ph, 0.0f);
  for (int v = v_lo; v <= v_hi; ++v) {
    for (int u = u_lo; u <= u_hi; ++u) {
      const Eigen::Vector2d q(u, v);
      const double a = std::clamp((q - p0).dot(seg) / seg2, 0.0, 1.0);
      if ((q - (p0 + a * seg)).norm() > reach) continue;
      // An occluding edge near this pixel (GL depth in front of the marker at some of its
      // corners or neighbours, not at all): resolve it with exact rays.
      bool exact = false;
      if (oracle != nullptr) {
        int in_front = 0, samples = 0;
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const float z = gl_depth(recon::CamFromImg(cam, Eigen::Vector2d(u + 0.75 * dx, v + 0.75 * dy)));
            in_front += z < z_front ? 1 : 0;
            ++samples;
            if (z >= z_front && z <= z_back) exact = true;  // a surface at the marker's depth
          }
        }
        exact = exact || (in_front > 0 && in_front < samples);
      }
      float acc = 0;
      for (int sy = 0; sy < S; ++sy) {
        for (int sx = 0; sx < S; ++sx) {
          const Eigen::Vector2d sub(u + (sx + 0.5) / S - 0.5, v + (sy + 0.5) / S - 0.5);
          const Eigen::Vector2d ray = recon::CamFromImg(cam, sub);
          const Eigen::Vector3d d(ray.x(), ray.y(), 1.0);
          double occluder = gl_depth(ray);
          if (exact) {
            const Eigen::Vector3d dir_world = (world_from_cam * d).normalized();
            const double hit = oracle->FirstHit(eye, dir_world);
            occluder = hit < 0 ? GlView::kFarM : hit / d.norm();  // as depth along the axis
          }
          const double dd = d.squaredNorm();
          for (const Eigen::Vector3d& c : centres) {
            const double b = d.dot(c);
            const double disc = b * b - dd * (c.squaredNorm() - r * r);
            if (disc < 0) continue;
            const double z_hit = (b - std::sqrt(disc)) / dd;  // d.z = 1: parameter is depth
            // The body hides the marker where GL saw a surface in front of the sphere's hit.
            if (occluder < z_hit - 0.002) continue;
            acc += weight;
          }
        }
      }
      cover[static_cast<size_t>(v - v_lo) * pw + (u - u_lo)] = acc;
    }
  }

  // Lens PSF (separable), then add the marker light to the signal.
  std::vector<float> tmp(cover.size(), 0.0f);
  for (int y = 0; y < ph; ++y) {
    for (int x = 0; x < pw; ++x) {
      float s = 0;
      for (int k = -psf_r; k <= psf_r; ++k) {
        const int xx = x + k;
        if (xx >= 0 && xx < pw) s += psf_[k + psf_r] * cover[static_cast<size_t>(y) * pw + xx];
      }
      tmp[static_cast<size_t>(y) * pw + x] = s;
    }
  }
  const float level = static_cast<float>(options_.marker_level_dn);
  for (int y = 0; y < ph; ++y) {
    for (int x = 0; x < pw; ++x) {
      float s = 0;
      for (int k = -psf_r; k <= psf_r; ++k) {
        const int yy = y + k;
        if (yy >= 0 && yy < ph) s += psf_[k + psf_r] * tmp[static_cast<size_t>(yy) * pw + x];
      }
      (*signal)[static_cast<size_t>(v_lo + y) * w + (u_lo + x)] += level * s;
    }
  }
}

void ImageFormer::Form(const GlView& gl, const std::vector<MarkerExposure>& markers,
                       uint64_t noise_seed, Image* out, const OcclusionOracle* oracle) const {
  MOCAP_CHECK(gl.width == geometry_.width && gl.height == geometry_.height);
  const int w = camera_.intrinsics.width, h = camera_.intrinsics.height;
  const size_t n = static_cast<size_t>(w) * h;
  std::vector<float> signal(n);
  const float body_gain = static_cast<float>(options_.body_gain);
  for (size_t i = 0; i < n; ++i) {
    const int32_t g = background_index_[i];
    signal[i] = g >= 0 ? body_gain * gl.shade[g] : 0.0f;
  }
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
  Xoshiro rng(noise_seed);
  const float read2 = static_cast<float>(options_.read_noise_dn * options_.read_noise_dn);
  const float shot = static_cast<float>(options_.shot_noise_dn2_per_dn);
  for (size_t i = 0; i < n; ++i) {
    const float sigma = std::sqrt(read2 + shot * signal[i]);
    const float x = black + signal[i] + sigma * rng.Gaussian() + 0.5f;
    out->pixels[i] = static_cast<uint8_t>(std::clamp(x, 0.0f, 255.0f));
  }
}

}  // namespace mocap::sim
