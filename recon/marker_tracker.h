#pragma once
// Labeled markers frame after frame: the paper's section 5 and what it left for later.
//
//  1. Until labeled: new 3D points (3+ cameras) are matched to the start-pose template.
//  2. Then, each frame: every marker is predicted (constant velocity) and projected into every
//     camera; each camera's points are assigned to the predictions within a gate (minimum cost,
//     conflicts solved by the Hungarian method), so a marker keeps its label while two or more
//     cameras see it (a merged blob's two halves, recon/correspondence.h, count as two partly
//     hidden images). Its views are triangulated, the worst dropped while they disagree, and
//     the point weighed against the prediction by the noise learned (image noise and the
//     prediction's error, from markers three or more cameras measured). A point loose along
//     two rays' bisector (an image not whole among them) is pinned there by the steady
//     partners measured otherwise (PinLoosePairs).
//  3. The image points left over make new points (3+ cameras); a lost marker takes the nearest
//     within a gate of where it is thought to be that keeps its learned steady distances. The
//     rest are reported unlabeled.
//  4. A marker no camera pair sees is filled, flagged filled, not measured. The markers whose
//     distance to it held steadiest over the last second (its segment's, and those across a
//     joint it sits on: the marker set puts markers on joint axes) carry it: a rigid fit of the
//     three steadiest from where they were when it was last seen gives a first place, then the
//     distances to all of them, as they were, and to pivots (joint centres fixed to a cluster,
//     placed by three or more of its markers measured now) pin it (least squares). With no
//     such markers it is missing.
//  5. Inside each rigid cluster (a segment's three or more markers) two labels that fit the
//     cluster's distances clearly better exchanged are exchanged back (UndoClusterSwaps); across
//     segments, once the subject's geometry is learned, two that fit their steady distances
//     clearly better exchanged (UndoSteadySwaps).
//  6. A blackout of every marker for `relabel_after_s` drops the labels. They are taken again
//     in any pose from the subject's geometry learned while it was tracked (recon/
//     any_pose_labeler.h), or, before enough was learned, from the start pose. Markers that
//     labeling leaves out, and any marker missing (not filled) while points go unlabeled, are
//     completed the same way: a labeling of the measured markers and the unlabeled points that
//     agrees with every measured label gives the missing ones theirs. A marker not seen since,
//     or lost for more than 50 ms (its fill may have drifted off its images), and seen now by
//     two cameras only takes a point of its two images that keeps its learned steady distances
//     and pivots (two or more).
//  7. Each frame's well-measured markers and every camera's points go to a CameraWatch
//     (recon/camera_watch.h): a camera found out of calibration (bumped) has its points
//     dropped before step 2 until it is re-aimed; then the tracker uses its new pose.
//  8. Frame ids skipped between two frames (sets lost on the way) pass as time: every marker is
//     carried on at its velocity through them; a pause of `relabel_after_s` drops the labels.

#include <Eigen/Core>
#include <deque>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/marker_set.h"
#include "core/option_table.h"
#include "recon/any_pose_labeler.h"
#include "recon/camera_watch.h"
#include "recon/correspondence.h"
#include "recon/image_light.h"
#include "recon/place_fit.h"
#include "recon/tpose_labeler.h"
#include "recon/tracker_tuning.h"

namespace mocap::recon {

enum class MarkerState : uint8_t { kMissing = 0, kMeasured = 1, kFilled = 2 };

struct TrackedMarker {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // meaningless when missing
  MarkerState state = MarkerState::kMissing;
  double residual_mm = 0;  // measured only
  double residual_px = 0;
  std::vector<int> cameras;    // that saw it (measured only)
  std::vector<RayView> views;  // the images it was measured from (measured only)
};

struct TrackedFrame {
  int64_t frame_id = 0;
  bool labeled = false;                // the tracker holds labels
  std::vector<TrackedMarker> markers;  // in marker-set order
  std::vector<Point3D> unlabeled;      // points no label took (ghosts, strangers)
};

struct TrackerOptions {
  CorrespondenceOptions correspondence;
  TPoseOptions tpose;
  double fps = 262;
  double gate_px = 4.0;          // a camera's point within this of a marker's predicted image
  double filled_gate_px = 10.0;  // ... of a filled marker's (less sure where it is)
  double filled_two_view_gate_m = 0.03;  // a filled marker seen again by two cameras
  double max_residual_px = 1.5;          // a measured marker's views agree this well
  double view_outlier_px = 0.3;    // with 3+ views, the worst is dropped while it is off by more
                                   // (a marker partly hidden in one camera: about 10x the
                                   // detector's noise at the default noise); with 4+ views,
                                   // once the image noise is learned, by more than 5 sigma of
                                   // it where that is less
  double min_roundness = 0.95;     // images this round against a whole marker's there
                                   // (PreparedFrame::roundness: a whole one reads about 1 anywhere
                                   // in any lens, to the pixels' and the noise's grain) are whole;
                                   // less round ones (partly hidden, touching another marker)
                                   // are off by 0.05-1 px and used only when fewer than two
                                   // whole ones are left
  double whole_light_share = 0.9;  // an image with less of a whole marker's light (its camera's,
                                   // at its distance: ImageLight) is not whole however round (a
                                   // disk 7 % hidden still reads 0.96 round, its centre 0.2 px
                                   // off; the light learned is good to a few per cent), nor
                                   // one with more than its inverse (touching another's)
  double min_light_share = 0.5;    // ... with less than this, most of it is hidden and its
                                   // centre off by up to the image's radius: not measured from
  double two_view_gate_m = 0.015;  // a marker seen by two cameras only lands this near its
                                   // prediction (two rays always nearly meet; three check),
  double two_view_weak_gate_m = 0.005;  // ... this near when one image is not whole
  double two_view_min_angle_deg = 15;   // ... and its two rays cross at least this steeply
  double reacquire_gate_m = 0.04;       // a new point near a lost marker's fill takes its label
  double fill_window_s = 1.0;           // history that picks the markers carrying a hidden one
  int fill_donors = 8;                  // at most this many markers carry a hidden one
  double max_fill_s = 2.0;              // longer gaps are missing, not filled
  double relabel_after_s = 1.0;         // every marker lost this long: labels dropped
  double max_acceleration = 100;        // m/s^2: a velocity change beyond is a bad measurement's
  double min_separation_m = 0.03;       // a fill this near another marker's point is not trusted
  AnyPoseOptions any_pose;              // re-acquisition in any pose
  double learn_every_s = 0.015;         // a tracked frame is learned from this often (the subject's
                                        // geometry, for re-acquisition)
  int min_learned_frames = 60;          // frames learned before re-acquisition in any pose is tried
  // Where the subject stands to be labeled from the start pose, when several share the volume
  // (an operator's mark on the floor, x y): only points within start_mark_radius_m of it
  // (horizontally) are fitted; none: anywhere.
  std::optional<Eigen::Vector2d> start_mark_m;
  double start_mark_radius_m = 1.2;  // a 2.1 m subject's hands reach 1.07 m from its centre
  // New points (step 3) only from images whose rays pass within this of the subject (its
  // predicted markers' bounding sphere), and only while a marker is lost (the points left
  // unlabeled are not reported); 0: from every image, always. Beside other subjects
  // (recon/subjects_tracker.h), their images are theirs to take.
  double new_points_within_m = 0;
  bool watch_cameras = true;  // flag bumped cameras, drop their points, re-aim them
  CameraWatchOptions camera_watch;
  TrackerTuning tuning;  // the stages' numbers no scenario sets (recon/tracker_tuning.h)
  // Empty when valid, else a message naming the bad field: TrackerOptionKeys' ranges, then the
  // rules between fields and of the fields a scenario cannot set.
  std::string Validate() const;
};

// The keys of a scenario's `tracker` block (scenarios/README.md), the members they set and their
// ranges.
const OptionTable<TrackerOptions>& TrackerOptionKeys();

// Label swaps inside rigid clusters (the markers of one segment, three or more): where two
// measured markers of a cluster fit the cluster's distances (`reference`, n x n, learned when
// labeled; negative where unknown) clearly better exchanged (by more than `misfit_m`, root of the
// summed squares, misfitting now: TrackerTuning::swap_misfit_m), their labels are exchanged
// back. Returns how many pairs were swapped back.
int UndoClusterSwaps(const std::vector<std::vector<int>>& clusters,
                     const Eigen::MatrixXd& reference, double misfit_m,
                     std::vector<TrackedMarker>* markers);

// Every marker's steady partners: the pairs whose learned distance (`distance_mean`, n x n,
// negative where unknown) varied by at most `max_steady_spread_m` (`distance_spread`). Built
// when the distances are learned anew, not every frame (n^2 pairs: 73k for 270 markers).
struct SteadyPartners {
  struct Partner {
    int marker = 0;
    double mean = 0, spread = 0;  // their distance, m
  };
  std::vector<Partner> partner;  // marker a's: partner[first[a] .. first[a + 1])
  std::vector<int> first;
  int num_markers() const { return first.empty() ? 0 : static_cast<int>(first.size()) - 1; }
};
SteadyPartners FindSteadyPartners(const Eigen::MatrixXd& distance_mean,
                                  const Eigen::MatrixXd& distance_spread,
                                  double max_steady_spread_m);

// Label swaps across segments (a wrist marker taking the finger's point as the hand turns, a
// wrist and a hip marker as the arm swings by), which no cluster sees: where two measured
// markers fit their distances to their measured steady partners (misfits in spreads of at least
// `noise_floor_m`, each partner's capped at `swap_sigmas`: TrackerTuning::swap_sigmas) clearly
// better exchanged, they are exchanged back. Returns how many pairs.
int UndoSteadySwaps(const SteadyPartners& steady, double noise_floor_m, double swap_sigmas,
                    std::vector<TrackedMarker>* markers);

// A hidden marker's place from the markers that kept their distance to it (MarkerTracker's
// fill), and whether it sits on the spheres its own segment puts it on (its steady donors' and
// pivots', within TrackerTuning::max_fill_misfit_m). Only a fill on its segment is reported;
// one off it (its donors disagree: one mislabeled, or moved with another limb) is followed as
// any fill, since it is still the best place to look for the marker's images.
struct FillPlace {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  bool on_segment = true;
  bool operator==(const FillPlace& o) const {
    return position == o.position && on_segment == o.on_segment;
  }
};

class MarkerTracker {
 public:
  // Copies `rig` (a re-aimed camera's new pose replaces its own). `tpose_template`: the marker
  // set's positions in the start pose of the reference figure, at the origin facing +X (one per
  // marker, same order).
  MarkerTracker(const Rig& rig, const MarkerSet& markers,
                std::vector<Eigen::Vector3d> tpose_template, const TrackerOptions& options);
  // `taken`: images other subjects' markers took (recon/subjects_tracker.h): not this one's.
  // `shared`: `frame` already prepared (for several subjects' trackers), used where it was
  // prepared with the cameras where this tracker has them and none is dropped.
  TrackedFrame Track(const ObservationFrame& frame, const std::vector<RayView>& taken = {},
                     const PreparedFrame* shared = nullptr);
  // Starts tracking from known labeled positions (a previous session's last frame, or a test's
  // truth) instead of the start pose; `positions` in marker-set order.
  void StartFrom(const std::vector<Eigen::Vector3d>& positions);
  int num_markers() const { return static_cast<int>(template_.size()); }
  // The calibration in use: the one given, with the poses of re-aimed cameras.
  const Rig& rig() const { return rig_; }
  // A calibration in use from now on (a watch outside the tracker re-aimed a camera:
  // recon/subjects_tracker.h); the cameras must be the same.
  void UseCalibration(const Rig& rig);
  // Each camera's standing (in calibration, out of it, re-aimed); empty with the watch off.
  const std::vector<CameraWatchState>& camera_states() const;
  // `frame` without the points of the cameras the watch holds out of calibration (what the
  // tracker itself uses); `frame` as it is with the watch off.
  ObservationFrame TrustedPoints(const ObservationFrame& frame) const;
  // Whether the watch trusts every camera (always, with the watch off): TrustedPoints is `frame`.
  bool trusts_every_camera() const;
  // Label swaps across segments undone so far (UndoSteadySwaps).
  int64_t steady_swaps_undone() const { return steady_swaps_; }

 private:
  struct History {  // one frame of every marker, for the fill
    std::vector<Eigen::Vector3d> position;
    std::vector<uint8_t> measured;
  };
  void Label(PreparedFrame* frame, TrackedFrame* out);
  // One frame of following labeled markers, in stages: each marker's images found near its
  // prediction (AssociateViews), triangulated (MeasureFromViews), loose pairs pinned
  // (PinLoosePairs), lost markers re-acquired among the points left (ReacquireFromPoints,
  // ReacquireFromTwoViews), the rest filled (FillLost).
  void Follow(PreparedFrame* frame, TrackedFrame* out);
  // What Follow's stages hand on, per marker.
  struct FollowState {
    std::vector<Eigen::Vector3d> predicted;        // its place now, from its velocity
    std::vector<std::vector<RayView>> views;       // its images, at most one per camera
    std::vector<bool> measured;                    // measured this frame
    std::vector<std::vector<RayView>> loose_pair;  // measured from two views, not both whole
    // Seen mostly hidden: fewer than two of its images hold half a marker's light (those that do,
    // or whose light is not known, held here); the centres of the slivers in sight agree on a
    // place beside it (10-19 mm off, at residuals of hundredths of a pixel).
    std::vector<std::optional<std::vector<RayView>>> slivers;
    // Each marker's fill this frame (KeptFill), computed once for the stages that need it (a
    // sliver's weighed against it, a lost marker's place to look, the fill itself) and used
    // again while nothing a fill reads has changed: `fill_inputs` counts those changes (a
    // marker measured, moved, or no longer measured; one's images found not whole), `fill_at`
    // is that count when the marker's was computed (-1: not yet).
    std::vector<std::optional<FillPlace>> fill;
    std::vector<int> fill_at;
    int fill_inputs = 0;
    // AssociateViews' work space, kept from camera to camera (allocating it per camera cost 5 %
    // of a frame's tracking at 24 cameras and 270 markers).
    std::vector<std::vector<int>> candidates;  // per marker: points within its gate
    std::vector<int> claims;                   // per point: markers whose gate holds it
  };
  // A two-view point away from the prediction, measured only if `anchors_needed` partners
  // measured otherwise place it there.
  struct PendingPair {
    std::vector<RayView> views;
    Point3D point;
    int anchors_needed = 1;
  };
  // In camera c: each marker's image, the point within the gate of its predicted image (points
  // several markers claim assigned by least squared distance).
  void AssociateViews(const PreparedFrame& frame, int c, FollowState* s) const;
  void MeasureFromViews(PreparedFrame* frame, FollowState* s, TrackedFrame* out);
  // Marker m from its views, or a pending pair to be judged once the others are measured.
  std::optional<PendingPair> MeasureMarker(PreparedFrame* frame, int m, FollowState* s,
                                           TrackedFrame* out);
  void AcceptMeasurement(const PreparedFrame& frame, int m, const std::vector<RayView>& views,
                         const Point3D& p, bool partial, FollowState* s, TrackedFrame* out);
  // Each of a marker's images (at about x) against a whole marker's light in its camera: those
  // with less than `whole_light_share` of it (partly hidden), or more than its inverse (touching
  // another marker's image), are flagged not whole in `frame`. Returns those in sight:
  // `min_light_share` or more, or their light not known.
  std::vector<RayView> JudgeLight(PreparedFrame* frame, const std::vector<RayView>& views,
                                  const Eigen::Vector3d& x);
  // Each camera's light of a whole image, from a marker at x measured by three or more whole
  // images: its round, unmerged images among `views`.
  void LearnLight(const PreparedFrame& frame, const std::vector<RayView>& views,
                  const Eigen::Vector3d& x);
  // A marker measured from slivers (FollowState::slivers) is filled instead where its fill
  // agrees with the measurement within a marker's diameter.
  void WeighSliversAgainstFills(const PreparedFrame& frame, FollowState* s, TrackedFrame* out);
  // Points built from the images left; each lost marker takes the nearest within a gate of its
  // fill that keeps its steady distances.
  void ReacquireFromPoints(PreparedFrame* frame, FollowState* s, TrackedFrame* out);
  // Markers still not measured: filled, or missing at their last place.
  void FillLost(const PreparedFrame& frame, FollowState* s, TrackedFrame* out);
  // The fills off their own segment this frame (off_segment_) reported missing.
  void ReportOnlyFillsOnTheirSegment(TrackedFrame* out) const;
  void LearnClusterDistances(const std::vector<TrackedMarker>& markers);
  void LearnPairDistances(const History& frame);
  // Picks the markers that carry a hidden one, when its gap begins.
  void PrepareGap(int marker);
  // Where a hidden marker is, from `markers` (this frame's, as far as known), or nullopt.
  // `rays`: the marker's images in cameras that see it alone (each a line it lies on).
  std::optional<FillPlace> Fill(int marker, const PreparedFrame& frame,
                                const std::vector<RayView>& rays,
                                const std::vector<TrackedMarker>& markers) const;
  // Fill(m) from its views (s->views[m]), computed again only where what it reads has changed
  // since it was last computed this frame (FollowState::fill).
  std::optional<FillPlace> KeptFill(int m, const PreparedFrame& frame, FollowState* s,
                                    const std::vector<TrackedMarker>& markers) const;
  // A marker measured from two views, one of them not whole, or with a merged blob's half
  // among too few whole views (`loose_pair[m]`: those views; empty for the rest), is loose
  // along their bisector by several millimetres per pixel its image is off (wrist markers
  // measured 12-15 mm off): the steady partners measured otherwise (PinningPartners) pin it
  // there by their learned distances.
  void PinLoosePairs(const PreparedFrame& frame,
                     const std::vector<std::vector<RayView>>& loose_pair,
                     const std::vector<bool>& measured, std::vector<TrackedMarker>* markers) const;
  // Whether a learned distance (mean, spread) holds at `distance`: within gate_sigmas spreads,
  // the spread at least the noise floor (any_pose options).
  bool DistanceHolds(double distance, double mean, double spread) const;
  // Whether marker m has been out of sight long enough (TrackerTuning::two_view_search_after_s) for
  // its fill to have drifted off its images.
  bool FillMayHaveDrifted(int m) const;
  // Where marker m is by the start pose: its place when labeled there, carried rigidly by the
  // three markers measured now that stood nearest it (a rough guess, for re-acquisition only);
  // nullopt before a start-pose labeling, without three such, for a marker measured later than
  // a fill window after it, or once the labels were taken again in any pose.
  std::optional<Eigen::Vector3d> CarriedFromStartPose(
      int m, const std::vector<bool>& measured, const std::vector<TrackedMarker>& markers) const;
  // Whether each of `views`' rays passes within the weak two-view gate of x.
  bool RaysPassNear(const PreparedFrame& frame, const std::vector<RayView>& views,
                    const Eigen::Vector3d& x) const;
  // Whether `partner`'s steady distance may pin marker m: not across two clusters (pelvis and
  // chest keep their walking distances only as far as the trunk stays as it walked: within
  // millimetres, which would pull a marker off its rays).
  bool PinsAcross(int m, int partner) const;
  // Marker m's steady partners that may pin it at about x: measured now, moving rigidly with it
  // (learned spread within the fill's steady bound), not across two clusters, and keeping
  // their distance at x (an arm's distance to the chest holds within millimetres in a walk,
  // not in an arm swing).
  std::vector<SteadyPartners::Partner> PinningPartners(
      int m, const Eigen::Vector3d& x, const std::vector<bool>& measured,
      const std::vector<TrackedMarker>& markers) const;
  // How many learned steady distances marker m keeps at x to the markers measured now, or -1
  // where one is broken (0 before the subject's geometry is learned).
  int SteadyDistancesKept(int m, const Eigen::Vector3d& x, const std::vector<bool>& measured,
                          const std::vector<TrackedMarker>& markers) const;
  // Markers not seen since the labels were taken again in any pose, or lost for more than
  // TrackerTuning::two_view_search_after_s, seen now by two cameras only: a point of two unused
  // images that keeps every learned steady distance to the measured markers and the pivots (two or
  // more), and no other's, takes the label.
  void ReacquireFromTwoViews(PreparedFrame* frame, FollowState* s, TrackedFrame* out);
  // Whether two views' rays cross at x at least two_view_min_angle_deg steeply.
  bool CrossSteeply(const std::vector<RayView>& views, const Eigen::Vector3d& x) const;
  bool TwoViewsAgreeWithPrediction(const PreparedFrame& frame, const std::vector<RayView>& views,
                                   const Eigen::Vector3d& point, const Eigen::Vector3d& predicted,
                                   bool filled) const;
  // A measured marker's place: its views (reprojection error, by the image noise learned) and
  // its prediction (by the prediction error learned) weighed together, a MAP estimate. Two rays
  // leave a point loose along their bisector (10-30 mm at 0.5 px); the prediction pins it
  // there. The triangulated point itself until enough has been learned (LearnNoise).
  Eigen::Vector3d WeighViewsAgainstPrediction(const Point3D& triangulated,
                                              const Eigen::Vector3d& predicted) const;
  // A point found among the images (FindPoints, from all its views) as a marker is measured:
  // by its whole views where two or more cross steeply, the worst of 3+ dropped past the gate,
  // as MeasureMarker measures a followed marker; the point itself otherwise.
  Point3D ByWholeViews(const PreparedFrame& frame, const Point3D& point) const;
  // How far off (ideal px) the worst of 3+ whole views may be before it is dropped.
  double WholeViewGatePx() const;
  // Which of 4+ whole views that disagree to drop: the one farthest from the point the others
  // make without it. A view off by a fraction of a pixel pulls the point towards itself, the
  // more the more it pins the point (a long lens, a near camera), so that at the point all of
  // them make another can look worst. Of that one and `worst` (the worst at the point all of
  // them make), the one whose leaving out lets the others agree better. `worst` for three views
  // or two (two left out of three may hardly cross, their point far off along their rays, and
  // any view left out far from it).
  int OddView(const PreparedFrame& frame, const std::vector<RayView>& views, int worst) const;
  // The radius (ideal px) of a whole marker's image at x in the view's camera.
  double ImageRadiusPx(const PreparedFrame& frame, const RayView& view,
                       const Eigen::Vector3d& x) const;
  // Three whole views of `point` that disagree beyond the image noise learned (`worst_err`, the
  // worst one's error) where exactly one pair of them agrees: the third is off (an image a few
  // per cent hidden, as round and nearly as bright as a whole one, is off by 0.1-0.3 px), and
  // the pair's point is the measurement where its rays cross steeply. Where two pairs agree,
  // which view is off cannot be told: nullopt, as when the noise is not learned yet.
  std::optional<Point3D> PairWithoutTheOddView(const PreparedFrame& frame,
                                               const std::vector<RayView>& views,
                                               const Point3D& point, double worst_err) const;
  // How far off (ideal px) a marker's worst view may be before it is dropped, with `views` left
  // (whole ones, or with partly hidden ones among them when `partial`).
  double DropGatePx(size_t views, bool partial) const;
  // Partly hidden views' weights beside whole ones (into `weights`), where two or more whole
  // views place the marker and the others only its depth along them; else null (all alike).
  const std::vector<double>* PartialViewWeights(const PreparedFrame& frame,
                                                const std::vector<RayView>& views,
                                                std::vector<double>* weights) const;
  // The image noise and the prediction's error, from a marker measured by three or more whole
  // views after a measured frame (`innovation`: measured minus predicted).
  void LearnNoise(const Eigen::Vector3d& innovation, const Point3D& point);
  void Remember(const TrackedFrame& out);
  // Frames the source skipped: every marker carried on at its velocity, nothing measured.
  void PassSkippedFrames(int64_t count);
  size_t HistoryFrames() const;  // frames of history kept
  // Hands the frame's well-measured markers and all its points to the watch.
  void WatchCameras(const ObservationFrame& frame, const TrackedFrame& out);
  // Labels missing markers among the unlabeled points where a labeling in any pose agrees with
  // every measured label (after re-acquisition, or a marker lost too long to be filled).
  void Complete(TrackedFrame* out);
  // The learned geometry, brought up to date when it has learned a quarter more since.
  const SubjectShape* Shape();

  Rig rig_;
  ImageLight light_;  // each camera's light of a whole marker image
  std::optional<CameraWatch> watch_;
  MarkerSet markers_;
  std::vector<Eigen::Vector3d> template_;
  TrackerOptions options_;
  bool labeled_ = false;
  std::vector<TrackedMarker> last_;
  std::vector<Eigen::Vector3d> velocity_;
  std::vector<int64_t> last_measured_;  // history index of each marker's last measurement
  std::vector<int64_t> last_good_;      // ... and of its last one from whole (round) images only
  std::vector<uint8_t> good_now_;       // this frame's measurement is from whole images
  double pixel_var_ = 0;                // image noise, ideal px^2 per axis (learned)
  double prediction_var_ = 0;           // prediction error, m^2 per axis (learned)
  int64_t noise_samples_ = 0;
  std::deque<History> history_;
  struct Gap {
    int64_t key = -1;              // the gap's start: last_measured_ when it began
    int64_t t0 = -1;               // history index of the reference: the last measurement
                                   // from whole images (a marker going out of sight is
                                   // partly hidden first, and its centre off)
    std::vector<int> donors;       // best first
    std::vector<double> distance;  // mean distance to each over the window, m
    std::vector<double> weight;    // 1 / (its spread^2 + floor^2)
    std::vector<uint8_t> steady;   // moves rigidly with it (carries it)
    std::vector<Eigen::Vector3d> donor_at_t0;
    Eigen::Vector3d at_t0 = Eigen::Vector3d::Zero();
    Eigen::Vector3d relative_velocity = Eigen::Vector3d::Zero();  // against the donors, at t0
    // Pivots: points fixed to a rigid cluster of markers (a segment with 3+) that the marker
    // kept a constant distance from (a joint centre: the knee's from the hip, through the
    // pelvis), found by a sphere fit of its path in the cluster's frame.
    struct Pivot {
      int cluster = 0;
      Eigen::Vector3d centre_at_t0 = Eigen::Vector3d::Zero();
      double radius = 0, weight = 0;
    };
    std::vector<Pivot> pivots;
  };
  // A gap's parts, from the history before t0 (the window from `window_start`): the donors, the
  // markers whose distance to it held steadiest, nearer ones preferred;
  void ChooseDonors(int m, int64_t window_start, Gap* g) const;
  // the pivots: its path in each rigid cluster's frame (every TrackerTuning::pivot_stride-th frame
  // of the window) fitted by a sphere, |p - c|^2 = r^2 linear in (c, r^2 - |c|^2), a weak pull of c
  // towards the cluster keeping an arc (a hinge-like swing) from leaving c free;
  void FindPivots(int m, int64_t window_start, Gap* g) const;
  // how it was moving against its donors just before the gap (a joint turning): the rigid
  // motion of the donors from a few frames earlier, and what that leaves unexplained.
  void LearnRelativeVelocity(int m, Gap* g) const;
  // A fill's parts: where the carriers (donors seen now, best first) carry marker m rigidly,
  // or its last fill at its velocity;
  Eigen::Vector3d CarriedGuess(int m, const std::vector<int>& carriers,
                               const std::vector<TrackedMarker>& markers) const;
  // its pivots whose clusters are seen now (three of their markers), carried to where the
  // clusters are;
  std::vector<Sphere> PivotSpheres(const Gap& g, const std::vector<TrackedMarker>& markers) const;
  // and its donors seen now (`seen`: indices into the gap's donors), the loose ones weighed by
  // `loose_share`.
  void AddDonorSpheres(const Gap& g, const std::vector<int>& seen, double loose_share,
                       const std::vector<TrackedMarker>& markers,
                       std::vector<Sphere>* spheres) const;
  // How far x sits off the spheres its own segment puts it on: the pivots' and the steady
  // donors' seen now (`steady_seen`: indices into the gap's donors).
  double RigidMisfit(const Gap& g, const std::vector<int>& steady_seen,
                     std::span<const Sphere> pivots, const std::vector<TrackedMarker>& markers,
                     const Eigen::Vector3d& x) const;
  std::vector<std::vector<int>> clusters_;  // markers of each segment with three or more
  std::vector<int> cluster_of_;             // each marker's cluster, -1 for none
  Eigen::MatrixXd cluster_distance_;        // (markers x markers) within clusters, when labeled
  std::vector<Gap> gaps_;
  std::vector<int> off_segment_;  // this frame's fills off their segment (FillPlace)
  int64_t frames_ = 0;            // frames tracked, skipped ones included (index of the next)
  int64_t last_frame_id_ = -1;    // the last frame's id (-1: none yet)
  int64_t blackout_frames_ = 0;
  SubjectShapeLearner learner_;
  std::optional<SubjectShape> shape_;  // learned from learner_ when it had shape_frames_
  int shape_frames_ = 0;
  int64_t last_learned_ = -1000000;           // frame index learned from last
  int64_t last_completion_ = -1000000;        // frame index Complete last ran
  std::vector<Eigen::Vector3d> start_place_;  // every marker's place at the start-pose labeling
  int64_t start_labeled_at_ = 0;              // frame index of that labeling
  int64_t relabeled_at_ = -1000000;           // frame index the labels were last taken in any pose
  int64_t steady_swaps_ = 0;                  // swaps across segments undone
  // Every marker pair's distance over the frames learned from, for UndoSteadySwaps: kept as
  // they come, as the learner's shape costs milliseconds to compute.
  PairDistances pair_distances_;
  SteadyPartners steady_partners_;  // from them, refreshed as frames are learned
};

}  // namespace mocap::recon
