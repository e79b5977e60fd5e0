#include "scenarios/centroid_score.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mocap::scenarios {
namespace {

constexpr double kMatchPx = 2.0;
constexpr double kNoScore = std::numeric_limits<double>::quiet_NaN();

}  // namespace

void CentroidScorer::Add(const sim::GroundTruthFrame& truth,
                         const recon::ObservationFrame& points) {
  const size_t cameras = std::min(truth.views.size(), points.cameras.size());
  for (const auto& camera_points : points.cameras)
    points_ += static_cast<int64_t>(camera_points.size());
  for (size_t c = 0; c < truth.views.size(); ++c) {
    for (const sim::MarkerView& v : truth.views[c]) {
      if (!v.visible || v.merged) continue;
      ++views_;
      if (c >= cameras) continue;
      const recon::ImagePoint* best = nullptr;
      double best_d = kMatchPx;
      for (const recon::ImagePoint& p : points.cameras[c]) {
        const double d = (p.pixel - v.pixel).norm();
        if (!p.merged && d < best_d) {
          best_d = d;
          best = &p;
        }
      }
      if (!best) continue;
      ++matched_;
      const Eigen::Vector2d e = best->pixel - v.pixel;
      if (v.visible_fraction < 1) {
        partial_sum_sq_ += e.squaredNorm();
        continue;
      }
      ++whole_;
      sum_x_ += e.x();
      sum_y_ += e.y();
      sum_sq_ += e.squaredNorm();
    }
  }
}

CentroidMetrics CentroidScorer::Metrics() const {
  CentroidMetrics m;
  m.views = views_;
  m.matched = matched_;
  m.points = points_;
  m.whole = whole_;
  m.recall = views_ > 0 ? static_cast<double>(matched_) / views_ : kNoScore;
  const int64_t partial = matched_ - whole_;
  m.rmse_px_partly_hidden = partial > 0 ? std::sqrt(partial_sum_sq_ / partial) : kNoScore;
  if (whole_ == 0) {
    m.rmse_px = m.bias_px = m.sigma_px = kNoScore;
    return m;
  }
  const Eigen::Vector2d mean(sum_x_ / whole_, sum_y_ / whole_);
  m.rmse_px = std::sqrt(sum_sq_ / whole_);
  m.bias_px = mean.norm();
  m.sigma_px = std::sqrt(std::max(0.0, sum_sq_ / whole_ - mean.squaredNorm()) / 2);
  return m;
}

}  // namespace mocap::scenarios
