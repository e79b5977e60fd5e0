// The analytic observation path against the rendered one (SimSource + DetectFrameSet) on the
// SAME frames of the self-occlusion scenario: the same markers found, whole images' centroids
// within the detector's noise, partly hidden images' centroids shifted alike, merged blobs alike.
// The defaults of AnalyticObserverOptions are the measurements printed here. One filmed session
// (three stretches of 100 frame sets: reaching across, crouching, walking) serves every test.

#include "capture/analytic_observer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "capture/frame_set_detector.h"
#include "capture/sim_source.h"
#include "core/error.h"
#include "scenarios/scenario.h"
#include "sim/studio.h"
#include "sim/test_support.h"

namespace mocap::capture {
namespace {

using recon::ImagePoint;
using recon::ObservationFrame;

constexpr double kMatchPx = 1.5;

struct FrameRecord {
  int64_t frame_id = 0;
  ObservationFrame rendered;                     // noisy frames, detected (the pipeline's path)
  ObservationFrame rendered_clean;               // the same frames without sensor noise, detected
  ObservationFrame analytic;                     // analytic, noise-free
  ObservationFrame analytic_noisy;               // analytic with its default centroid noise
  std::vector<std::vector<AnalyticView>> views;  // (cameras x markers)
  sim::GroundTruthFrame truth;                   // the twin's, with its visibility truth
};

struct Session {
  std::unique_ptr<sim::HumanoidModel> model;
  recon::Rig rig;
  scenarios::Scenario scenario;
  AnalyticObserverOptions options;  // the defaults, at the scenario's exposure and PSF
  std::vector<FrameRecord> frames;
  double rendered_ms_per_set = 0, analytic_ms_per_set = 0;
};

// The twin's state of a truth frame: its qpos through the kinematics (geom poses are all that
// sight lines need; props are static).
void SetState(const mjModel* m, mjData* d, const sim::GroundTruthFrame& truth) {
  std::copy(truth.qpos.begin(), truth.qpos.end(), d->qpos);
  mj_kinematics(m, d);
}

const Session& Filmed() {
  static Session* session = [] {
    auto* s = new Session;
    s->scenario = scenarios::LoadScenario(sim::RepoRoot() + "/scenarios/occlusion.yaml");
    s->model = scenarios::BuildModel(s->scenario);
    s->rig = scenarios::MakeTrueRig(s->scenario);
    s->options.exposure_s = s->scenario.source.exposure_s;
    s->options.psf_sigma_px = s->scenario.source.image.psf_sigma_px;
    s->options.marker_level_dn = s->scenario.source.image.marker_level_dn;
    s->options.black_level_dn = s->scenario.source.image.black_level_dn;
    s->options.seed = s->scenario.seed;
    AnalyticObserverOptions clean = s->options;
    clean.centroid_noise_px = 0;
    const AnalyticObserver noisy_observer(*s->model, s->rig, s->options);
    const AnalyticObserver observer(*s->model, s->rig, clean);
    const mjModel* m = s->model->model();
    mjData* d = mj_makeData(m);
    for (const double start_s : {1.4, 2.6, 5.0}) {
      SimSourceOptions noisy_options = s->scenario.source;
      noisy_options.start_time_s = start_s;
      SimSourceOptions clean_options = noisy_options;
      clean_options.image.noise = false;
      clean_options.ground_truth_views = false;
      SimSource noisy(*s->model, scenarios::MakeMotion(s->scenario, *s->model), s->rig,
                      noisy_options);
      SimSource noise_free(*s->model, scenarios::MakeMotion(s->scenario, *s->model), s->rig,
                           clean_options);
      FrameSetDetector detector(static_cast<int>(s->rig.cameras.size())),
          clean_detector(static_cast<int>(s->rig.cameras.size()));
      for (int i = 0; i < 100; ++i) {
        std::optional<FrameSet> set = noisy.Next();
        std::optional<FrameSet> clean_set = noise_free.Next();
        MOCAP_CHECK(set && clean_set && set->frame_id == clean_set->frame_id);
        FrameRecord r;
        r.frame_id = set->frame_id;
        r.truth = noisy.truth();
        r.rendered = detector.Detect(*set);
        r.rendered_clean = clean_detector.Detect(*clean_set);
        SetState(m, d, r.truth);
        for (int k = 0; k < s->model->markers().size(); ++k) {
          const int g = s->model->marker_geom(k);
          MOCAP_CHECK((Eigen::Vector3d(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1],
                                       d->geom_xpos[3 * g + 2]) -
                       r.truth.marker_world[k])
                          .norm() < 1e-9);
        }
        r.analytic = observer.Observe(d, r.truth, &r.views);
        r.analytic_noisy = noisy_observer.Observe(d, r.truth);
        s->frames.push_back(std::move(r));
      }
    }
    // Cost per frame set, each path alone: the analytic one over the filmed states, the rendered
    // one (film + detect, as the pipeline runs it) over 60 frame sets.
    auto t0 = std::chrono::steady_clock::now();
    for (const FrameRecord& r : s->frames) {
      SetState(m, d, r.truth);
      noisy_observer.Observe(d, r.truth);
    }
    s->analytic_ms_per_set =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() /
        s->frames.size();
    mj_deleteData(d);
    SimSourceOptions timing_options = s->scenario.source;
    timing_options.start_time_s = 1.4;
    timing_options.ground_truth_views = false;
    SimSource source(*s->model, scenarios::MakeMotion(s->scenario, *s->model), s->rig,
                     timing_options);
    FrameSetDetector detector(static_cast<int>(s->rig.cameras.size()));
    source.Next();  // the pipeline's first fill
    t0 = std::chrono::steady_clock::now();
    const int timed = 60;
    for (int i = 0; i < timed; ++i) {
      const std::optional<FrameSet> set = source.Next();
      MOCAP_CHECK(set.has_value());
      detector.Detect(*set);
    }
    s->rendered_ms_per_set =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() /
        timed;
    std::printf(
        "per frame set (%zu cameras, %d markers): rendered + detected %.2f ms, analytic %.3f ms "
        "(%.0fx)\n",
        s->rig.cameras.size(), s->model->markers().size(), s->rendered_ms_per_set,
        s->analytic_ms_per_set, s->rendered_ms_per_set / s->analytic_ms_per_set);
    return s;
  }();
  return *session;
}

// Pairs (index in a, index in b), nearest first, each point in at most one pair, within max_px.
std::vector<std::pair<int, int>> Match(const std::vector<ImagePoint>& a,
                                       const std::vector<ImagePoint>& b, double max_px = kMatchPx) {
  std::vector<std::tuple<double, int, int>> candidates;
  for (size_t i = 0; i < a.size(); ++i) {
    for (size_t j = 0; j < b.size(); ++j) {
      const double dist = (a[i].pixel - b[j].pixel).norm();
      if (dist <= max_px) candidates.emplace_back(dist, static_cast<int>(i), static_cast<int>(j));
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::vector<bool> used_a(a.size()), used_b(b.size());
  std::vector<std::pair<int, int>> out;
  for (const auto& [dist, i, j] : candidates) {
    if (used_a[i] || used_b[j]) continue;
    used_a[i] = used_b[j] = true;
    out.emplace_back(i, j);
  }
  return out;
}

// The markers behind each analytic point of camera c.
std::vector<std::vector<int>> Members(const FrameRecord& r, int c) {
  std::vector<std::vector<int>> out(r.analytic.cameras[c].size());
  for (size_t k = 0; k < r.views[c].size(); ++k) {
    if (r.views[c][k].point >= 0) out[r.views[c][k].point].push_back(static_cast<int>(k));
  }
  return out;
}

double Rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return v.empty() ? 0 : std::sqrt(s / v.size());
}

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// The cross-check's numbers over the session (computed once).
struct CrossCheck {
  int64_t views_found = 0;  // marker views behind the analytic points
  int64_t points = 0, rendered_points = 0;
  int analytic_only = 0;  // marker views behind analytic points with no rendered partner
  int rendered_only = 0;  // rendered points with no analytic partner
  int mismatch[3] = {};   // unmatched points by cause: near the visibility threshold,
                          // at a join of two images, other
  std::vector<double> whole_vs_noisy, whole_vs_clean;  // whole images with no other image within
                                                       // 5 px: |analytic - rendered| px
  std::vector<double> partial_vs_clean,
      partial_shift;  // partly hidden: |analytic - rendered|, |rendered - centre|
  std::vector<double> whole_roundness, partial_roundness;  // analytic - rendered roundness
  // Light, analytic / noisy rendered, of whole images and of partly hidden ones (by visible share).
  std::vector<double> whole_light, partial_light, partial_share;
  int round_class_agree = 0, round_class_cases = 0;  // same side of the tracker's 0.9
  int merged_rendered = 0, merged_analytic = 0, merged_both = 0, multi_marker_points = 0;
  // Merged points of two whole images: the worse of the two halves (pixel +- split) against
  // the images' true centres, px, the halves paired with the images the nearer way.
  std::vector<double> split_analytic, split_rendered;
  double detector_noise = 0, analytic_noise = 0;  // 2D RMS
};

const CrossCheck& Check() {
  static const CrossCheck* check = [] {
    const Session& s = Filmed();
    auto* out = new CrossCheck;
    std::vector<double> noise_d, analytic_noise_d;
    for (const FrameRecord& r : s.frames) {
      for (size_t c = 0; c < r.views.size(); ++c) {
        const auto& analytic = r.analytic.cameras[c];
        const auto& rendered = r.rendered.cameras[c];
        const auto& clean = r.rendered_clean.cameras[c];
        const auto members = Members(r, static_cast<int>(c));
        out->points += analytic.size();
        out->rendered_points += rendered.size();
        for (const auto& m : members) out->views_found += m.size();
        for (const ImagePoint& p : analytic) out->merged_analytic += p.merged ? 1 : 0;
        for (const ImagePoint& p : rendered) out->merged_rendered += p.merged ? 1 : 0;
        for (const auto& m : members) out->multi_marker_points += m.size() > 1 ? 1 : 0;
        // (a) the same markers found: unmatched points on either side.
        const auto pairs = Match(analytic, rendered);
        std::vector<bool> a_used(analytic.size()), r_used(rendered.size());
        auto split_error = [&](const ImagePoint& p, const std::vector<int>& pair) {
          const Eigen::Vector2d a = r.views[c][pair[0]].centroid, b = r.views[c][pair[1]].centroid;
          const Eigen::Vector2d plus = p.pixel + p.split_px.cast<double>(),
                                minus = p.pixel - p.split_px.cast<double>();
          return std::min(std::max((plus - a).norm(), (minus - b).norm()),
                          std::max((plus - b).norm(), (minus - a).norm()));
        };
        for (const auto& [i, j] : pairs) {
          a_used[i] = r_used[j] = true;
          out->merged_both += analytic[i].merged && rendered[j].merged ? 1 : 0;
          const std::vector<int>& pair = members[i];
          if (pair.size() != 2 || !analytic[i].merged || !rendered[j].merged) continue;
          if (r.views[c][pair[0]].visible_share < 1 || r.views[c][pair[1]].visible_share < 1)
            continue;
          out->split_analytic.push_back(split_error(analytic[i], pair));
          out->split_rendered.push_back(split_error(rendered[j], pair));
        }
        // Why a point has no partner: a marker near it barely in sight (the detector's threshold),
        // two or more images near it (whether their blobs join), or neither.
        auto classify = [&](const Eigen::Vector2d& p, const char* side) {
          int near = 0;
          bool faint = false;
          for (const AnalyticView& v : r.views[c]) {
            // Two 5 px images whose tails may meet lie up to 9 px apart.
            if (v.visible_share <= 0 || (v.centroid - p).norm() > 9) continue;
            ++near;
            faint = faint || (v.visible_share < 0.1 && (v.centroid - p).norm() < 3);
          }
          const int kind = faint ? 0 : near >= 2 ? 1 : 2;
          ++out->mismatch[kind];
          if (kind == 2) {
            std::printf("  unmatched %s point: frame %lld camera %zu at (%.2f, %.2f); images near:",
                        side, static_cast<long long>(r.frame_id), c, p.x(), p.y());
            for (size_t k = 0; k < r.views[c].size(); ++k) {
              const AnalyticView& v = r.views[c][k];
              if (v.visible_share > 0 && (v.centroid - p).norm() < 9) {
                std::printf(" marker %zu share %.3f at (%.2f, %.2f)", k, v.visible_share,
                            v.centroid.x(), v.centroid.y());
              }
            }
            std::printf("\n");
          }
        };
        for (size_t i = 0; i < analytic.size(); ++i) {
          if (a_used[i]) continue;
          out->analytic_only += static_cast<int>(members[i].size());
          classify(analytic[i].pixel, "analytic");
        }
        for (size_t j = 0; j < rendered.size(); ++j) {
          if (r_used[j]) continue;
          ++out->rendered_only;
          classify(rendered[j].pixel, "rendered");
        }
        // (b), (c): one marker behind the point; whole or partly hidden.
        const auto clean_pairs = Match(analytic, clean);
        for (const auto& [i, j] : clean_pairs) {
          if (members[i].size() != 1) continue;
          const int k = members[i][0];
          const AnalyticView& v = r.views[c][k];
          const double roundness_diff = analytic[i].roundness - clean[j].roundness;
          ++out->round_class_cases;
          out->round_class_agree +=
              (analytic[i].roundness >= 0.9) == (clean[j].roundness >= 0.9) ? 1 : 0;
          if (v.visible_share >= 1 && !r.truth.views[c][k].merged) {
            out->whole_vs_clean.push_back((analytic[i].pixel - clean[j].pixel).norm());
            out->whole_roundness.push_back(roundness_diff);
            for (const auto& [p, q] : Match({clean[j]}, rendered, 0.5)) {
              out->whole_light.push_back(analytic[i].intensity / rendered[q].intensity);
              noise_d.push_back((clean[j].pixel - rendered[q].pixel).norm());
              out->whole_vs_noisy.push_back((analytic[i].pixel - rendered[q].pixel).norm());
            }
            for (const auto& [p, q] : Match({analytic[i]}, r.analytic_noisy.cameras[c], 0.5)) {
              analytic_noise_d.push_back(
                  (analytic[i].pixel - r.analytic_noisy.cameras[c][q].pixel).norm());
            }
          } else {
            out->partial_vs_clean.push_back((analytic[i].pixel - clean[j].pixel).norm());
            out->partial_shift.push_back((clean[j].pixel - r.truth.views[c][k].pixel).norm());
            out->partial_roundness.push_back(roundness_diff);
            for (const auto& [p, q] : Match({clean[j]}, rendered, 0.5)) {
              out->partial_light.push_back(analytic[i].intensity / rendered[q].intensity);
              out->partial_share.push_back(v.visible_share);
            }
          }
        }
      }
    }
    out->detector_noise = Rms(noise_d);
    out->analytic_noise = Rms(analytic_noise_d);
    return out;
  }();
  return *check;
}

// Measurements behind the defaults: the detector's finding vs the visible share of isolated
// markers, joining vs the gap between two whole images, the centroid noise by visible share.
TEST(AnalyticObserver, MeasuredDetectorBehaviour) {
  const Session& s = Filmed();
  std::vector<double> edges;
  for (int i = 0; i <= 15; ++i) edges.push_back(0.01 * i);
  for (int i = 4; i <= 20; ++i) edges.push_back(0.05 * i);
  const int bins = static_cast<int>(edges.size()) - 1;
  std::vector<int> found(bins), analytic_found(bins), total(bins);
  constexpr int kGapBins = 24;  // 0.25 px from -1 px
  int joined[kGapBins] = {}, analytic_joined[kGapBins] = {}, pairs[kGapBins] = {};
  const std::vector<double> noise_edges = {0, 0.25, 0.5, 0.75, 0.999, 1.001};
  std::vector<std::vector<double>> noise_by_share(noise_edges.size() - 1);
  auto near = [](const std::vector<ImagePoint>& pts, const Eigen::Vector2d& p, double px) {
    for (const ImagePoint& q : pts) {
      if ((q.pixel - p).norm() <= px) return true;
    }
    return false;
  };
  for (const FrameRecord& r : s.frames) {
    for (size_t c = 0; c < r.views.size(); ++c) {
      const auto& truth = r.truth.views[c];
      for (size_t k = 0; k < r.views[c].size(); ++k) {
        const AnalyticView& v = r.views[c][k];
        if (v.visible_share <= 0 || truth[k].merged) continue;
        const int bin =
            static_cast<int>(std::upper_bound(edges.begin(), edges.end(), v.visible_share) -
                             edges.begin()) -
            1;
        const int b = std::clamp(bin, 0, bins - 1);
        ++total[b];
        found[b] += near(r.rendered.cameras[c], v.centroid, kMatchPx) ? 1 : 0;
        analytic_found[b] += v.point >= 0 ? 1 : 0;
        // Noise: the same image detected noisy and noise-free.
        for (const auto& [i, j] : Match({ImagePoint{v.centroid}}, r.rendered_clean.cameras[c])) {
          for (const auto& [p, q] :
               Match({r.rendered_clean.cameras[c][j]}, r.rendered.cameras[c], 0.5)) {
            const int nb = static_cast<int>(std::upper_bound(noise_edges.begin(), noise_edges.end(),
                                                             v.visible_share) -
                                            noise_edges.begin()) -
                           1;
            noise_by_share[std::clamp(nb, 0, static_cast<int>(noise_by_share.size()) - 1)]
                .push_back(
                    (r.rendered_clean.cameras[c][j].pixel - r.rendered.cameras[c][q].pixel).norm());
          }
        }
      }
      for (size_t a = 0; a < truth.size(); ++a) {
        for (size_t b = a + 1; b < truth.size(); ++b) {
          const AnalyticView &va = r.views[c][a], &vb = r.views[c][b];
          if (va.visible_share < 1 || vb.visible_share < 1) continue;
          const double gap = (truth[a].pixel - truth[b].pixel).norm() -
                             0.5 * (truth[a].diameter_px + truth[b].diameter_px);
          const int bin = static_cast<int>(std::floor((gap + 1) / 0.25));
          if (bin < 0 || bin >= kGapBins) continue;
          const double wa = truth[a].diameter_px * truth[a].diameter_px,
                       wb = truth[b].diameter_px * truth[b].diameter_px;
          const Eigen::Vector2d mean = (wa * va.centroid + wb * vb.centroid) / (wa + wb);
          auto one_blob = [&](const std::vector<ImagePoint>& pts) {
            return near(pts, mean, 1.0) && !near(pts, va.centroid, 1.0) &&
                   !near(pts, vb.centroid, 1.0);
          };
          ++pairs[bin];
          joined[bin] += one_blob(r.rendered.cameras[c]) ? 1 : 0;
          analytic_joined[bin] += one_blob(r.analytic.cameras[c]) ? 1 : 0;
        }
      }
    }
  }
  std::printf("isolated markers found, by visible share: rendered / analytic of cases\n");
  for (int b = 0; b < bins; ++b) {
    if (total[b] > 0) {
      std::printf("  share %.2f-%.2f: %5.3f / %5.3f of %d\n", edges[b], edges[b + 1],
                  static_cast<double>(found[b]) / total[b],
                  static_cast<double>(analytic_found[b]) / total[b], total[b]);
    }
  }
  std::printf(
      "two whole images joined in one blob, by the gap between their disks: rendered / analytic\n");
  for (int b = 0; b < kGapBins; ++b) {
    if (pairs[b] > 0) {
      std::printf("  gap %5.2f-%5.2f px: %5.3f / %5.3f of %d\n", -1 + 0.25 * b, -1 + 0.25 * (b + 1),
                  static_cast<double>(joined[b]) / pairs[b],
                  static_cast<double>(analytic_joined[b]) / pairs[b], pairs[b]);
    }
  }
  std::printf(
      "detector centroid noise (noisy vs noise-free render), per axis, by visible share:\n");
  for (size_t b = 0; b < noise_by_share.size(); ++b) {
    std::printf("  share %.2f-%.2f: %.4f px over %zu\n", noise_edges[b],
                std::min(1.0, noise_edges[b + 1]), Rms(noise_by_share[b]) / std::sqrt(2.0),
                noise_by_share[b].size());
  }
  const CrossCheck& x = Check();
  std::printf(
      "whole images: detector noise %.4f px per axis, option default %.4f px, analytic's own %.4f "
      "px\n",
      x.detector_noise / std::sqrt(2.0), AnalyticObserverOptions{}.centroid_noise_px,
      x.analytic_noise / std::sqrt(2.0));
  // The default is the measured noise, and the analytic path adds what it is told.
  EXPECT_NEAR(AnalyticObserverOptions{}.centroid_noise_px, x.detector_noise / std::sqrt(2.0),
              0.2 * x.detector_noise / std::sqrt(2.0));
  EXPECT_NEAR(x.analytic_noise / std::sqrt(2.0), AnalyticObserverOptions{}.centroid_noise_px,
              0.1 * AnalyticObserverOptions{}.centroid_noise_px);
}

TEST(AnalyticObserver, FindsTheMarkersTheDetectorFinds) {
  const CrossCheck& x = Check();
  const double views = static_cast<double>(x.views_found);
  std::printf(
      "marker views found %lld (points: analytic %lld, rendered %lld); unmatched: analytic %d "
      "marker "
      "views, rendered %d points (%.3f%% of views): %d near the visibility threshold (share < "
      "0.1), "
      "%d where two images may join, %d other\n",
      static_cast<long long>(x.views_found), static_cast<long long>(x.points),
      static_cast<long long>(x.rendered_points), x.analytic_only, x.rendered_only,
      100.0 * (x.analytic_only + x.rendered_only) / views, x.mismatch[0], x.mismatch[1],
      x.mismatch[2]);
  EXPECT_GT(x.views_found, 20000);
  // Both sides' decisions are fuzzy only at the threshold and where tails meet (sensor noise,
  // where the pixels fall); elsewhere they agree.
  EXPECT_LE(x.analytic_only + x.rendered_only, 0.01 * views);
  EXPECT_LE(x.mismatch[2], 0.001 * views);
}

TEST(AnalyticObserver, WholeImagesAgreeWithinTheNoise) {
  const CrossCheck& x = Check();
  std::printf(
      "whole images: %zu; analytic vs noisy render %.4f px RMS (2D), vs noise-free render %.4f px; "
      "detector noise %.4f px RMS (2D); roundness analytic - rendered: RMS %.4f\n",
      x.whole_vs_noisy.size(), Rms(x.whole_vs_noisy), Rms(x.whole_vs_clean), x.detector_noise,
      Rms(x.whole_roundness));
  EXPECT_GT(x.whole_vs_noisy.size(), 20000u);
  EXPECT_LE(Rms(x.whole_vs_noisy), 2 * x.detector_noise);
}

TEST(AnalyticObserver, PartlyHiddenImagesShiftAlike) {
  const CrossCheck& x = Check();
  std::printf(
      "partly hidden images: %zu; rendered centroid off the centre by %.3f px RMS; analytic vs "
      "rendered "
      "%.4f px RMS; roundness analytic - rendered: RMS %.4f; whole-or-not (0.9) agreement %.4f\n",
      x.partial_vs_clean.size(), Rms(x.partial_shift), Rms(x.partial_vs_clean),
      Rms(x.partial_roundness), static_cast<double>(x.round_class_agree) / x.round_class_cases);
  EXPECT_GT(x.partial_vs_clean.size(), 1000u);
  EXPECT_GE(Rms(x.partial_shift), 0.3);  // the shift is there to be matched
  EXPECT_LE(Rms(x.partial_vs_clean), 0.1);
}

// The tracker tells partly hidden images by their light (recon/image_light.h): the analytic
// image's light must fall with the share in sight as the rendered blob's does. Each side's light
// is in its own units (the analytic one has no PSF tails cut by the grow threshold), so their
// ratio is compared with itself: partly hidden against whole.
TEST(AnalyticObserver, PartlyHiddenImagesGiveLessLightAlike) {
  const CrossCheck& x = Check();
  ASSERT_GT(x.whole_light.size(), 20000u);
  const double whole = Median(x.whole_light);
  std::vector<double> whole_dev, half,
      most;  // |ratio / whole - 1|: whole, share 0.5-0.9, share < 0.5
  for (double r : x.whole_light) whole_dev.push_back(std::abs(r / whole - 1));
  for (size_t k = 0; k < x.partial_light.size(); ++k) {
    (x.partial_share[k] >= 0.5 ? half : most).push_back(std::abs(x.partial_light[k] / whole - 1));
  }
  std::printf(
      "light analytic / rendered: whole images %zu, median %.3f, |off| median %.3f; partly hidden, "
      "share "
      "0.5-1: %zu, |off| median %.3f; share < 0.5: %zu, |off| median %.3f\n",
      x.whole_light.size(), whole, Median(whole_dev), half.size(), Median(half), most.size(),
      Median(most));
  EXPECT_LE(Median(whole_dev), 0.05);
  ASSERT_GT(half.size(), 200u);
  EXPECT_LE(Median(half), 0.1);
  ASSERT_GT(most.size(), 100u);
  EXPECT_LE(Median(most), 0.2);
}

TEST(AnalyticObserver, MergedBlobsAgree) {
  const CrossCheck& x = Check();
  std::printf(
      "merged-flagged points: rendered %d, analytic %d, matched both %d; analytic points of 2+ "
      "markers %d\n",
      x.merged_rendered, x.merged_analytic, x.merged_both, x.multi_marker_points);
  EXPECT_GT(x.merged_rendered, 20);
  EXPECT_LE(std::abs(x.merged_rendered - x.merged_analytic), 3 + 0.1 * x.merged_rendered);
}

// A merged blob of two whole images splits into their two centres (pixel +- split), in the
// rendered images as in the analytic ones: each half lands on its marker's image.
TEST(AnalyticObserver, MergedBlobsSplitIntoTheirTwoImages) {
  const CrossCheck& x = Check();
  ASSERT_GE(x.split_rendered.size(), 10u);
  std::printf(
      "merged points of two whole images: %zu; worse half off its image: rendered median %.3f px, "
      "RMS %.3f; analytic median %.3f px, RMS %.3f\n",
      x.split_rendered.size(), Median(x.split_rendered), Rms(x.split_rendered),
      Median(x.split_analytic), Rms(x.split_analytic));
  EXPECT_LE(Median(x.split_rendered), 0.3);
  EXPECT_LE(Median(x.split_analytic), 0.3);
}

// Without the filmed session: bad options are named; the noise is seeded; a still, unhidden
// marker's point lies on its projected centre.
TEST(AnalyticObserver, OptionsSeedAndStillMarkers) {
  const auto model = sim::StandardModel();
  const recon::Rig rig = sim::MakeRingRig({});
  AnalyticObserverOptions bad;
  bad.min_visible_share = 1.5;
  try {
    AnalyticObserver observer(*model, rig, bad);
    ADD_FAILURE() << "no error for a bad option";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("min_visible_share"), std::string::npos) << e.what();
  }
  const mjModel* m = model->model();
  mjData* d = mj_makeData(m);
  mj_kinematics(m, d);  // the start pose
  std::vector<Eigen::Vector3d> markers;
  for (int k = 0; k < model->markers().size(); ++k) {
    const int g = model->marker_geom(k);
    markers.emplace_back(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
  }
  AnalyticObserverOptions o;
  const ObservationFrame a = AnalyticObserver(*model, rig, o).Observe(d, 7, markers);
  const ObservationFrame b = AnalyticObserver(*model, rig, o).Observe(d, 7, markers);
  o.seed = 2;
  const ObservationFrame other = AnalyticObserver(*model, rig, o).Observe(d, 7, markers);
  o.centroid_noise_px = 0;
  std::vector<std::vector<AnalyticView>> views;
  const ObservationFrame clean =
      AnalyticObserver(*model, rig, o).Observe(d, 7, markers, {}, &views);
  const auto truth = sim::ObserveMarkers(*model, d, rig, markers);
  mj_deleteData(d);
  int whole = 0;
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    ASSERT_EQ(a.cameras[c].size(), b.cameras[c].size());
    ASSERT_EQ(a.cameras[c].size(), other.cameras[c].size());
    for (size_t i = 0; i < a.cameras[c].size(); ++i) {
      EXPECT_EQ(a.cameras[c][i].pixel, b.cameras[c][i].pixel);
      EXPECT_NE(a.cameras[c][i].pixel, other.cameras[c][i].pixel);
    }
    for (size_t k = 0; k < markers.size(); ++k) {
      const AnalyticView& v = views[c][k];
      if (truth[c][k].visible_fraction < 1 || truth[c][k].merged || v.point < 0) continue;
      ++whole;
      EXPECT_FLOAT_EQ(v.visible_share, 1.0f);
      EXPECT_LT((clean.cameras[c][v.point].pixel - truth[c][k].pixel).norm(), 0.01)
          << c << " " << k;
      EXPECT_GT(clean.cameras[c][v.point].roundness, 0.95);
    }
  }
  EXPECT_GT(whole, 60);
}

}  // namespace
}  // namespace mocap::capture
