#pragma once
// What a layout of cameras would give in a room (plan/README.md, "What the plan predicts"):
//
//  - coverage: the volume's grid points (no subject in it) each camera sees, with a clear line
//    of sight past the obstacles and a marker's image spanning min_marker_px or more;
//  - accuracy: markers on subjects of the room's heights, standing and crouching at points of
//    the volume's floor (upright bodies whose markers face out), each seen WHOLE by a camera
//    that it faces within 70 deg, that sees it clear of the obstacles, in its image and large
//    enough; its predicted 3D error is the triangulation's Cramer-Rao bound from those
//    cameras (pinhole Jacobians, each camera's lens's centroid noise), sqrt(trace(cov)).
//
// The plan ranks layouts lexicographically: fewer volume points seen by fewer than min_views
// cameras first, then the worst marker's bound, then the bound's RMS over the markers seen.
// "Worst" is the 99th percentile over the markers, a marker seen by fewer than two cameras
// counting as infinitely off: the upright bodies stand in for people, and the strict worst of
// a few thousand markers is one odd grazing view (max_rmse_mm, reported beside it). Past 1 %
// of the markers unseen, fewer unseen ranks first.

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "plan/room.h"

namespace mocap::plan {

// A camera of a layout: a lens of the room's list on a pose.
struct PlannedCamera {
  std::string name;
  int lens = 0;  // index into Room::lenses
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d look_at = Eigen::Vector3d(0, 0, 1);
};

struct MarkerSample {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();  // outward from the body (zero: on none,
                                                      // facing every camera)
  Eigen::Vector2d body_xy = Eigen::Vector2d::Zero();  // where the subject wearing it stands
};

// Where a layout is judged.
struct Samples {
  std::vector<Eigen::Vector3d> volume;  // the volume's grid, grid_step_m apart
  std::vector<MarkerSample> markers;    // on subjects standing and crouching over the volume
  double body_step_m = 0.5;             // between the subjects' places
};
Samples SampleRoom(const Room& room);

struct Prediction {
  int volume_points = 0, uncovered = 0;  // points, and those seen by fewer than min_views cameras
  double coverage_share = 0;             // share of points seen by min_views+ cameras
  int markers = 0, unseen_markers = 0;   // marker samples, and those seen whole by fewer than 2
  double marker_share = 0;               // share seen whole by 2+ cameras
  double worst_rmse_mm =
      0;  // the bound's 99th percentile over the markers (infinite past 1 % unseen)
  double max_rmse_mm = 0;              // ... its largest over the markers seen
  double mean_rmse_mm = 0;             // ... its RMS over the markers seen (NaN when none is seen)
  std::vector<int> volume_views;       // per volume point (filled when asked for detail)
  std::vector<double> marker_rmse_mm;  // per marker sample, NaN when seen by fewer than 2

  // Ranks as the plan does (see above).
  bool Better(const Prediction& other) const;
};

// Evaluates a layout of a fixed number of cameras; moving one camera re-evaluates only its
// sight (the planner's inner loop).
class LayoutEvaluator {
 public:
  // Keeps references to `room` and `samples`.
  LayoutEvaluator(const Room& room, const Samples& samples, int cameras);
  void Set(int index, const PlannedCamera& camera);
  // Takes back the last Set (without looking again): the planner's rejected move.
  void Undo();
  // Every camera must have been set. `detail`: fill the per-point and per-marker lists.
  Prediction Evaluate(bool detail = false) const;

 private:
  struct Sight {
    std::vector<uint8_t> volume;  // sees volume point i
    std::vector<std::array<double, 6>>
        fisher;                   // per marker: J^T J / sigma^2 (xx xy xz yy yz zz), 0: unseen
    std::vector<uint8_t> marker;  // sees marker i whole
  };
  Sight SightOf(const PlannedCamera& camera) const;
  // Puts `sight` in camera `index`'s place and returns what was there.
  Sight Swap(int index, Sight sight);

  const Room& room_;
  const Samples& samples_;
  std::vector<Sight> sights_;
  std::vector<int> volume_views_, marker_views_;
  std::vector<std::array<double, 6>> fisher_;  // per marker: the sum over cameras
  int last_index_ = -1;                        // Undo's camera and sight
  Sight last_sight_;
};

Prediction Predict(const Room& room, const Samples& samples,
                   const std::vector<PlannedCamera>& cameras, bool detail = false);

}  // namespace mocap::plan
