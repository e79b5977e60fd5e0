#include "scenarios/reconstruction_score.h"

#include <cmath>
#include <limits>

#include "recon/correspondence.h"
#include "recon/triangulation.h"

namespace mocap::scenarios {
namespace {

constexpr double kMatchM = 0.010;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double Share(int64_t part, int64_t whole) {
  return whole > 0 ? static_cast<double>(part) / whole : kNaN;
}

}  // namespace

ReconstructionScorer::ReconstructionScorer(const recon::Rig& true_rig, int num_markers, double fps,
                                           int first_marker, int subject_markers)
    : rig_(true_rig),
      n_(num_markers),
      first_(first_marker),
      subject_markers_(subject_markers > 0 ? subject_markers : num_markers),
      fps_(fps),
      tp_(num_markers + 1),
      fp_(num_markers + 1),
      fn_(num_markers + 1),
      last_identity_(num_markers, -1),
      gap_errors_(num_markers) {}

void ReconstructionScorer::Add(const sim::GroundTruthFrame& truth,
                               const recon::ObservationFrame& detections,
                               const recon::TrackedFrame& tracked) {
  ++m_.frames;
  const int ghost = n_;
  const int cams = static_cast<int>(rig_.cameras.size());
  auto true_class = [&](const Eigen::Vector3d& p) {
    int best = ghost;
    double best_d = kMatchM;
    for (int i = 0; i < n_; ++i) {
      const double d = (truth.marker_world[first_ + i] - p).norm();
      if (d <= best_d) {
        best_d = d;
        best = i;
      }
    }
    return best;
  };
  auto classify = [&](int predicted, int actual) {
    ++m_.points;
    if (actual == ghost) ++m_.ghosts;
    if (predicted == actual) {
      ++correct_;
      ++tp_[actual];
    } else {
      ++fp_[predicted];
      ++fn_[actual];
    }
  };
  // The oracle's views of every marker: the detection nearest its true image in each camera.
  recon::PreparedFrame prepared(rig_, detections);
  for (int i = 0; i < n_; ++i) {
    int seen_by = 0;
    for (int c = 0; c < cams; ++c) seen_by += truth.views[c][first_ + i].visible;
    const recon::TrackedMarker& tm = tracked.markers[i];
    const bool measured = tm.state == recon::MarkerState::kMeasured;
    const int identity = measured ? true_class(tm.position) : -1;
    if (measured) {
      classify(i, identity);
      if (identity != i && identity != ghost && identity != last_identity_[i]) {
        ++m_.swaps;
        if (identity / subject_markers_ != i / subject_markers_) ++m_.cross_subject_swaps;
      }
      last_identity_[i] = identity;
    } else {
      last_identity_[i] = -1;
    }
    if (seen_by >= 2) {
      ++m_.eligible;
      if (measured && identity == i) ++m_.recalled;
      if (tm.state == recon::MarkerState::kMissing) ++m_.missing;
    }
    if (measured && identity == i) {
      // Oracle: true correspondences, true calibration.
      std::vector<recon::RayView> views;
      std::vector<const recon::RigCamera*> seeing;  // the bound's cameras: every one that sees it
      for (int c = 0; c < cams; ++c) {
        const sim::MarkerView& v = truth.views[c][first_ + i];
        if (v.visible && !v.merged) seeing.push_back(&rig_.cameras[c]);
        if (!v.visible || v.merged || c >= static_cast<int>(detections.cameras.size())) continue;
        int best = -1;
        double best_d = 2.0;
        for (size_t k = 0; k < detections.cameras[c].size(); ++k) {
          const double d = (detections.cameras[c][k].pixel - v.pixel).norm();
          if (d < best_d && !detections.cameras[c][k].merged) {
            best_d = d;
            best = static_cast<int>(k);
          }
        }
        if (best >= 0) views.push_back({c, best});
      }
      const Eigen::Vector3d& true_place = truth.marker_world[first_ + i];
      if (const auto bound = recon::TriangulationCrlbTrace(seeing, true_place)) {
        crlb_sum_ += *bound;
        ++crlb_count_;
      }
      const auto oracle = recon::TriangulateViews(prepared, views);
      if (oracle) {
        errors_.Add(1000 * (tm.position - true_place).norm());
        oracle_errors_.Add(1000 * (oracle->position - true_place).norm());
      }
    }
    if (tm.state == recon::MarkerState::kFilled) {
      gap_errors_[i].push_back(1000 * (tm.position - truth.marker_world[first_ + i]).norm());
    } else {
      CloseGap(i);
    }
  }
  for (const recon::Point3D& p : tracked.unlabeled) {
    const int actual = true_class(p.position);
    if (actual == ghost && OnMarkerNotScored(truth, p.position)) continue;
    classify(ghost, actual);
  }
}

bool ReconstructionScorer::OnMarkerNotScored(const sim::GroundTruthFrame& truth,
                                             const Eigen::Vector3d& p) const {
  for (size_t i = 0; i < truth.marker_world.size(); ++i) {
    const bool scored = static_cast<int>(i) >= first_ && static_cast<int>(i) < first_ + n_;
    if (!scored && (truth.marker_world[i] - p).norm() <= kMatchM) return true;
  }
  return false;
}

void ReconstructionScorer::CloseGap(int i) {
  std::vector<double>& g = gap_errors_[i];
  if (g.empty()) return;
  const double length_s = g.size() / fps_;
  for (double e : g) {
    filled_errors_.Add(e);
    if (length_s <= 0.05 + 1e-9) {
      short_sum_ += e * e;
      ++m_.filled_short;
    }
    if (length_s <= 0.5 + 1e-9) {
      medium_sum_ += e * e;
      ++m_.filled_medium;
    }
  }
  g.clear();
}

ReconstructionMetrics ReconstructionScorer::Metrics() const {
  ReconstructionScorer copy = *this;  // close the gaps still open without changing this
  for (int i = 0; i < n_; ++i) copy.CloseGap(i);
  ReconstructionMetrics m = copy.m_;
  m.scored = copy.errors_.count();
  m.rmse_mm = m.scored > 0 ? copy.errors_.Rms() : kNaN;
  m.oracle_rmse_mm = copy.oracle_errors_.count() > 0 ? copy.oracle_errors_.Rms() : kNaN;
  m.p99_mm = m.scored > 0 ? copy.errors_.Quantile(0.99) : kNaN;
  m.crlb_trace_m2_per_px2 = crlb_count_ > 0 ? crlb_sum_ / crlb_count_ : kNaN;
  m.recall = Share(m.recalled, m.eligible);
  m.ghosts_per_frame = Share(m.ghosts, m.frames);
  m.accuracy = Share(copy.correct_, m.points);
  double f1_sum = 0;
  int classes = 0;
  for (int c = 0; c <= n_; ++c) {
    const int64_t tp = copy.tp_[c], fp = copy.fp_[c], fn = copy.fn_[c];
    if (tp + fp + fn == 0) continue;
    f1_sum += 2.0 * tp / (2.0 * tp + fp + fn);
    ++classes;
  }
  m.macro_f1 = m.points > 0 && classes > 0 ? f1_sum / classes : kNaN;
  m.frames_filled = copy.filled_errors_.count();
  m.filled_rmse_mm = m.frames_filled > 0 ? copy.filled_errors_.Rms() : kNaN;
  m.filled_rmse_short_mm = m.filled_short > 0 ? std::sqrt(copy.short_sum_ / m.filled_short) : kNaN;
  m.filled_rmse_medium_mm =
      m.filled_medium > 0 ? std::sqrt(copy.medium_sum_ / m.filled_medium) : kNaN;
  return m;
}

}  // namespace mocap::scenarios
