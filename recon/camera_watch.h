#pragma once
// Watches every camera of a rig for a bump (a camera turned on its mount while its calibration
// stayed as it was) and re-aims a bumped camera online, from the markers the other cameras
// measure well: continuous calibration, as OptiTrack and Vicon have it.
//
// Fed each tracked frame (`Observe`): the frame's image points (every camera's, distorted) and
// the markers the rig measured well in it (three or more cameras, small residual). For each
// camera, only markers that three OTHER cameras measured count, so that a camera never
// vouches for itself.
//
//  - In calibration: the markers' projections into the camera land on its points (within
//    `match_px`), apart from the markers it does not see.
//  - Out of calibration: over the last `window_frames` (15 ms at 262 fps) fewer than half of
//    the projections have a point, while a single image shift puts a whole (round) image on at
//    least `min_support` of them. To first order a turned camera shifts its whole image (1 deg
//    is 13 px at f = 750 px), so its points stand beside the projections all the same way. The
//    shift is found by voting: every whole image near a projection votes for its offset, the
//    votes are binned. (Partly hidden images are off by a pixel or two, and a limb passing in
//    front of a few markers moves them all the same way: they do not vote.) The camera is
//    flagged (`trusted` false) and the tracker drops its points until it is re-aimed. A camera
//    that sees nothing (failed, hidden) gives no evidence and is never flagged; one that sees
//    only ghosts or strangers has points in no consistent place and is not flagged either.
//  - Re-aimed: after `reaim_frames` frames flagged (0.15 s), a new pose is solved from them.
//    Its points are matched to the projections (mutual nearest neighbours), starting from the
//    flag's shift, with a gate that shrinks from `reaim_first_gate_px` to `match_px`; at each
//    gate the rotation that best turns the markers' directions from the camera centre onto its
//    rays is found in closed form (Kabsch on unit vectors), then fitted again to the pairs a
//    robust gate keeps. Only whole images are fitted. The centre stays: a bump turns a camera
//    on its mount, and the subject, a narrow column in most views, lets a free centre trade
//    places with the turn (on the bump scenario a free centre moved 0.45 mm and the turn came
//    out no better). The pose is taken only when its reprojection RMS is below
//    `max_reaim_rms_px` over at least `min_reaim_pairs` correspondences, spread over the image
//    (`min_spread_px`) and matching most projections; otherwise it is solved again every
//    `reaim_retry_frames`. A re-aimed camera is trusted again, and watched as before.
//
// Not caught: a camera moved bodily (its centre is kept; 1 mm of it is 0.2 px at 4 m); a bump
// smaller than `min_shift_px` (the tracker's own view-outlier test drops such a camera's views
// where three others see the marker); a turn mostly about the optical axis (a roll spreads the
// shift; 1 deg of roll is 4.5 px at the image's edge); a bump while the rig measures too few
// markers (blackout, before labeling): it is caught once markers are measured again.

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "core/rigid3.h"
#include "recon/observations.h"
#include "recon/rig.h"

namespace mocap::recon {

// A marker the rig measured well in a frame: where, and by which cameras.
struct WatchedMarker {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // world, metres
  std::vector<int> cameras;                            // whose views measured it
  double residual_px = 0;                              // RMS reprojection error of those views
};

struct CameraWatchOptions {
  int window_frames = 4;           // frames whose evidence flags a camera (15 ms at 262 fps)
  int min_expected = 30;           // projections in the window before a camera is judged
  double match_px = 1.5;           // a point this near a projection is the marker's image
  double search_px = 60;           // image shifts up to this are looked for (4.5 deg at 750 px)
  double min_shift_px = 2.5;       // a consistent shift beyond this is a bump (0.19 deg)
  double min_support = 0.5;        // ... when it puts a whole image on this share of them
  int min_other_cameras = 3;       // a marker counts for a camera when this many others saw it
  double max_residual_px = 0.15;   // ... and their views agreed this well (a partly hidden
                                   // view puts a marker off by millimetres: 0.2 px and more)
  double min_roundness = 0.9;      // only images this round vote and are fitted (the tracker's)
  int reaim_frames = 40;           // flagged frames a new pose is solved from (0.15 s)
  int reaim_retry_frames = 10;     // a rejected pose is solved again this many frames later
  double reaim_first_gate_px = 5;  // first matching gate around the shifted projections
  int min_reaim_pairs = 200;       // whole-image correspondences a new pose needs
  double max_reaim_rms_px = 0.3;   // ... and its reprojection RMS over them
  double min_reaim_share = 0.5;    // ... and the share of projections matched (whole or not)
  double min_spread_px = 20;       // ... and their spread in the image (smaller principal sd)
  std::string Validate() const;    // empty when valid
};

enum class CameraCalibration : uint8_t { kInCalibration = 0, kOutOfCalibration = 1, kReaimed = 2 };
const char* CameraCalibrationName(CameraCalibration state);

// One camera's standing, for reports.
struct CameraWatchState {
  CameraCalibration state = CameraCalibration::kInCalibration;
  int times_flagged = 0;
  int times_reaimed = 0;
  int64_t flagged_frame = -1;                               // frame id of the last flag, -1 never
  int64_t reaimed_frame = -1;                               // frame id of the last re-aim, -1 never
  Eigen::Vector2d flag_shift_px = Eigen::Vector2d::Zero();  // the image shift it was flagged for
  double flag_support = 0;  // share of the window's projections that shift explained
  double reaim_rms_px = 0;  // reprojection RMS of the last accepted (or tried) pose
  int reaim_pairs = 0;      // ... and its correspondences
  int rejected_reaims = 0;  // poses solved and not taken
  Rigid3d calibrated_pose;  // cam_from_world it was given (before any re-aim)
};

class CameraWatch {
 public:
  // `rig`: the calibration the tracker starts with (copied). Throws InputError for bad options.
  CameraWatch(const Rig& rig, const CameraWatchOptions& options);

  // One tracked frame: every camera's image points (before any were dropped for the flag) and
  // the markers measured well in it. Returns true when a camera was re-aimed (rig() changed).
  bool Observe(const ObservationFrame& frame, const std::vector<WatchedMarker>& markers);

  // False while `camera` is out of calibration: its points must not be used.
  bool trusted(int camera) const {
    return states_[camera].state != CameraCalibration::kOutOfCalibration;
  }
  bool all_trusted() const;
  // `frame` without the points of the cameras not trusted.
  ObservationFrame TrustedPoints(const ObservationFrame& frame) const;
  // The rig with every re-aimed camera's new pose.
  const Rig& rig() const { return rig_; }
  const std::vector<CameraWatchState>& states() const { return states_; }

 private:
  // One frame as one camera saw it: the markers that count for it and its points.
  struct Sample {
    int64_t frame_id = 0;
    std::vector<Eigen::Vector3d> markers;  // world
    std::vector<Eigen::Vector2d> points;   // ideal pixels (distortion removed)
    std::vector<uint8_t> whole;            // per point: round (not partly hidden, not touching)
    int expected = 0;                      // markers projecting into the image
    int matched = 0;                       // ... with a point within match_px
  };
  struct Watched {
    std::deque<Sample> recent;       // the last window_frames (judging)
    std::vector<Sample> since_flag;  // the last reaim_frames frames flagged (re-aiming)
    int frames_flagged = 0;          // frames since the flag
    int next_reaim = 0;              // ... at which a pose is next solved
  };
  Sample MakeSample(int camera, int64_t frame_id, const std::vector<ImagePoint>& points,
                    const std::vector<WatchedMarker>& markers) const;
  void Judge(int camera);
  bool Reaim(int camera);

  Rig rig_;
  CameraWatchOptions options_;
  std::vector<CameraWatchState> states_;
  std::vector<Watched> watched_;
};

// Exposed for tests: the rotation q (camera frame) that best turns the unit directions `from`
// onto `to` (least squares, proper rotation): to ~ q * from.
Eigen::Matrix3d AlignDirections(const std::vector<Eigen::Vector3d>& from,
                                const std::vector<Eigen::Vector3d>& to);

}  // namespace mocap::recon
