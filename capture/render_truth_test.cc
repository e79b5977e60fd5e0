#include "capture/sim_source.h"

// The foundation issue's acceptance test of the render against the ground truth.
#include <gtest/gtest.h>

#include <map>

#include "capture/blob_detector.h"
#include "capture/sim_source_test_support.h"
#include "sim/studio.h"
#include "sim/test_support.h"

namespace mocap::capture {
namespace {

// Image area in pixels of a whole sphere of radius r at `p_world`: its cone of half-angle
// asin(r/D) meets the image plane in an ellipse of area pi (r/z)^2 / cos(theta) (normalized
// units; theta off the optical axis), scaled by the lens mapping's Jacobian there.
double SphereImageArea(const recon::RigCamera& cam, const Eigen::Vector3d& p_world, double r) {
  const Eigen::Vector3d p = cam.cam_from_world * p_world;
  const double cos_theta = p.z() / p.norm();
  const double normalized_area = M_PI * (r / p.z()) * (r / p.z()) / cos_theta;
  const double h = 1e-4;
  const Eigen::Vector2d x(p.x() / p.z(), p.y() / p.z());
  auto img = [&](double dx, double dy) {
    return recon::ImgFromCam(cam.intrinsics, Eigen::Vector3d(x.x() + dx, x.y() + dy, 1.0));
  };
  Eigen::Matrix2d jac;
  jac.col(0) = (img(h, 0) - img(-h, 0)) / (2 * h);
  jac.col(1) = (img(0, h) - img(0, -h)) / (2 * h);
  return normalized_area * std::abs(jac.determinant());
}

// Light of one marker: sum of (value - black) over a window round its true pixel, as a share of
// what the whole sphere would give (level x its image area; the PSF keeps the total).
double LitShare(const Image& img, const sim::MarkerView& v, const sim::ImageFormationOptions& o,
                double full_area_px) {
  const int half = static_cast<int>(std::ceil(v.diameter_px / 2)) + 2;
  const int u0 = static_cast<int>(std::round(v.pixel.x())),
            v0 = static_cast<int>(std::round(v.pixel.y()));
  double flux = 0;
  for (int y = std::max(0, v0 - half); y <= std::min(img.height - 1, v0 + half); ++y) {
    for (int x = std::max(0, u0 - half); x <= std::min(img.width - 1, u0 + half); ++x) {
      flux += img.at(x, y) - o.black_level_dn;
    }
  }
  return flux / (o.marker_level_dn * full_area_px);
}

// With noise off, over 300 frames of walking and reaching across (the body hides markers from
// some cameras): unoccluded markers' blob centroids lie within 0.1 px of the truth, markers
// hidden from a camera give no light there, and the visibility truth agrees with the render in
// at least 99.9% of (frame, camera, marker) cases whose image does not touch another marker's.
TEST(SimSource, RenderedMarkersMatchTheGroundTruth) {
  // The faint body is switched off so that a marker's light can be measured by summing a window.
  SimFixture f({{"walk", 1.0, 1.0, 3}, {"reach_across", 2.0, 1.2, 3}}, /*noise=*/false, 1.2,
               /*body_gain=*/0);
  const sim::ImageFormationOptions image_options;
  int frames = 0, accurate_cases = 0, hidden_cases = 0, agree = 0, cases = 0;
  double worst_error = 0, sum_sq = 0;
  int hidden_with_light = 0;
  std::map<int, int> disagree_by_fraction;
  while (frames < 300) {
    const std::optional<FrameSet> set = f.source->Next();
    ASSERT_TRUE(set.has_value());
    const sim::GroundTruthFrame& truth = f.source->truth();
    for (const Frame& frame : set->frames) {
      const std::vector<Blob> blobs = DetectBlobs(frame.image);
      const auto& views = truth.views[frame.camera];
      for (const sim::MarkerView& v : views) {
        if (!v.in_view || v.merged) continue;
        ++cases;
        const size_t k = static_cast<size_t>(&v - views.data());
        const double area = SphereImageArea(f.rig.cameras[frame.camera], truth.marker_world[k],
                                            f.model->marker_radius());
        const bool lit = LitShare(frame.image, v, image_options, area) > 0.5;
        agree += lit == v.visible ? 1 : 0;
        if (lit != v.visible)
          ++disagree_by_fraction[static_cast<int>(std::round(v.visible_fraction * 9))];
        if (lit != v.visible && cases - agree < 5) {
          std::printf("disagree frame %lld cam %d marker %d: visible %d fraction %.2f lit %.2f\n",
                      static_cast<long long>(truth.frame_id), frame.camera,
                      static_cast<int>(&v - views.data()), v.visible, v.visible_fraction,
                      LitShare(frame.image, v, image_options, area));
        }
        const bool inside =
            v.pixel.x() > 4 && v.pixel.y() > 4 && v.pixel.x() < 507 && v.pixel.y() < 507;
        if (v.visible_fraction == 1.0f && !v.merged && inside) {
          const Blob* nearest = nullptr;
          for (const Blob& b : blobs) {
            if (!nearest || (b.centroid - v.pixel).norm() < (nearest->centroid - v.pixel).norm())
              nearest = &b;
          }
          ASSERT_NE(nearest, nullptr);
          const double err = (nearest->centroid - v.pixel).norm();
          if (err > 0.1 && worst_error <= 0.1) {
            std::printf("frame %lld cam %d marker %d: truth %.2f %.2f blob %.2f %.2f area %d\n",
                        static_cast<long long>(truth.frame_id), frame.camera,
                        static_cast<int>(&v - views.data()), v.pixel.x(), v.pixel.y(),
                        nearest->centroid.x(), nearest->centroid.y(), nearest->area_px);
          }
          worst_error = std::max(worst_error, err);
          sum_sq += err * err;
          ++accurate_cases;
        }
        if (v.visible_fraction == 0.0f && !v.merged) {
          ++hidden_cases;
          // No light of this marker: no blob near its true pixel unless another marker is there.
          bool other_near = false;
          for (const sim::MarkerView& o : views) {
            if (&o != &v && o.visible_fraction > 0 &&
                (o.pixel - v.pixel).norm() < 0.5 * (o.diameter_px + v.diameter_px) + 3) {
              other_near = true;
            }
          }
          if (other_near) continue;
          for (const Blob& b : blobs) {
            if ((b.centroid - v.pixel).norm() < v.diameter_px / 2 + 1) {
              ++hidden_with_light;
              std::printf(
                  "light at hidden marker: frame %lld cam %d marker %d truth %.2f %.2f blob %.2f "
                  "%.2f area %d peak %d\n",
                  static_cast<long long>(truth.frame_id), frame.camera,
                  static_cast<int>(&v - views.data()), v.pixel.x(), v.pixel.y(), b.centroid.x(),
                  b.centroid.y(), b.area_px, b.peak);
            }
          }
        }
      }
    }
    ++frames;
  }
  RecordProperty("centroid_rmse_px", std::to_string(std::sqrt(sum_sq / accurate_cases)));
  std::printf("cases %d, unoccluded %d (worst %.4f px, rmse %.4f px), hidden %d, agreement %.5f\n",
              cases, accurate_cases, worst_error, std::sqrt(sum_sq / accurate_cases), hidden_cases,
              static_cast<double>(agree) / cases);
  for (auto [k, n] : disagree_by_fraction) std::printf("disagree at fraction %d/9: %d\n", k, n);
  EXPECT_GT(accurate_cases, 20000);
  EXPECT_GT(hidden_cases, 200);  // the motion does hide markers
  EXPECT_LE(worst_error, 0.1);
  EXPECT_EQ(hidden_with_light, 0);
  EXPECT_GE(static_cast<double>(agree) / cases, 0.999);
}

}  // namespace
}  // namespace mocap::capture
