#pragma once
// From 2D points to 3D points: which image points of different cameras are the same marker.
//
// Every image point is undistorted once per frame into an "ideal pixel" (the pinhole pixel of
// its ray) and bucketed in a per-camera grid, so that finding the points near a line or a
// spot costs in proportion to what is there, not to all points of all cameras:
//  - the epipolar search walks the grid cells along a point's epipolar line in another camera;
//  - a candidate pair is triangulated and projected into the remaining cameras, where the grid
//    answers which points lie within the tolerance;
//  - a point is accepted where rays from `min_cameras` (3, the paper's rule) or more cameras
//    meet; the tracker asks for two-camera points only where a tracked marker predicts them.
// A merged blob (two markers' images in one) is never used itself; its two halves
// (ImagePoint::split_px) follow the frame's own points as points of their own, as round as
// the blob.
// Triangulation: linear (DLT), then Gauss-Newton on the reprojection error in ideal pixels.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "recon/observations.h"
#include "recon/rig.h"

namespace mocap::recon {

// One ray of a 3D point: camera index and point index within that camera's frame.
struct RayView {
  int camera = 0;
  int point = 0;
};

struct Point3D {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  std::vector<RayView> views;
  double residual_px = 0;  // RMS reprojection error over its views (ideal pixels)
  double residual_mm = 0;  // RMS distance from its rays
  // J^T J of its ideal-pixel reprojection error (at the last Gauss-Newton step): how well its
  // views pin it down in each direction, per pixel^-2 of image noise. Two views leave it small
  // along their bisector.
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
};

struct CorrespondenceOptions {
  double epipolar_tolerance_px = 2.0;      // a partner lies this close to the epipolar line
  double reprojection_tolerance_px = 1.5;  // a further view lies this close to the projection
  int min_cameras = 3;                     // rays that must meet for a new point
  double min_depth_m = 0.3;                // points nearer a camera than this are not markers
  std::string Validate() const;            // empty when valid
};

// A frame's image points, undistorted and bucketed; tracks which are taken. Copies share the
// points (never changed after construction) and each keep their own marks (used, partly
// hidden): one copy per subject costs a few bytes per point.
class PreparedFrame {
 public:
  // Keeps a reference to `rig`, which must outlive it.
  PreparedFrame(const Rig& rig, const ObservationFrame& frame);

  int num_cameras() const { return static_cast<int>(images_->size()); }
  int num_points(int camera) const { return static_cast<int>(points(camera).ideal.size()); }
  const Eigen::Vector2d& ideal(int camera, int point) const { return points(camera).ideal[point]; }
  bool merged(int camera, int point) const { return points(camera).merged[point] != 0; }
  // The blob's roundness against a whole marker's image there (RoundnessAgainstWhole): 1 for
  // a whole marker anywhere in the image, less for one partly hidden or touching another.
  float roundness(int camera, int point) const { return points(camera).roundness[point]; }
  // The blob's light (ImagePoint::intensity; 0 unknown, and for a merged blob's halves).
  float intensity(int camera, int point) const { return points(camera).intensity[point]; }
  // Set by whoever knows whose image it is (the tracker, from its light): too dim for a whole
  // marker's (partly hidden, its centre off towards the part in sight however round it looks)
  // or too bright for one (touching another marker's image, its centre between them).
  bool not_whole_by_light(int camera, int point) const {
    return (mark(camera, point) & kNotWholeByLight) != 0;
  }
  void set_not_whole_by_light(int camera, int point) { mark(camera, point) |= kNotWholeByLight; }
  // A half of a merged blob (ImagePoint::split_px), not a blob of its own: its centre is off
  // by what the equal-disk split misses (a pixel where one marker is partly hidden).
  bool split_half(int camera, int point) const { return point >= points(camera).blobs; }
  bool used(int camera, int point) const { return (mark(camera, point) & kUsed) != 0; }
  void set_used(int camera, int point, bool used = true) {
    uint8_t& m = mark(camera, point);
    m = used ? (m | kUsed) : (m & ~kUsed);
  }
  const Rig& rig() const { return rig_; }
  // Camera `camera`'s [R | t] (camera from world), converted from its quaternion once per frame:
  // every projection and Jacobian of the frame uses it.
  const Eigen::Matrix<double, 3, 4>& cam_from_world(int camera) const {
    return points(camera).cam_from_world;
  }

  // Every unused, unmerged point of `camera` within `radius_px` of `ideal_px` (appended).
  void Near(int camera, const Eigen::Vector2d& ideal_px, double radius_px,
            std::vector<int>* out) const;
  // The unused point of `camera` nearest `ideal_px` within `radius_px`, or -1.
  int Nearest(int camera, const Eigen::Vector2d& ideal_px, double radius_px,
              bool include_used = false) const;
  // Calls fn(point) for every unused point of `camera` within `tolerance_px` of the line
  // a u + b v + c = 0 (ideal pixels, a^2 + b^2 = 1). Defined in correspondence.cc.
  template <typename Fn>
  void ForNearLine(int camera, const Eigen::Vector3d& line, double tolerance_px, Fn fn) const;

  // Ideal pixel of a world point in a camera; nullopt behind it.
  std::optional<Eigen::Vector2d> ProjectIdeal(int camera, const Eigen::Vector3d& world) const;

 private:
  static constexpr uint8_t kUsed = 1, kNotWholeByLight = 2;
  struct CameraPoints {
    Eigen::Matrix<double, 3, 4> cam_from_world;
    std::vector<Eigen::Vector2d> ideal;
    std::vector<uint8_t> merged;
    std::vector<float> roundness, intensity;
    int blobs = 0;       // the frame's own points; merged blobs' halves follow them
    int first_mark = 0;  // where the camera's points' marks begin in marks_
    // Grid of kCell px cells over the image and a margin; cell -> first point, point -> next.
    int grid_w = 0, grid_h = 0;
    std::vector<int> head, next;
  };
  const CameraPoints& points(int camera) const { return (*images_)[camera]; }
  uint8_t mark(int camera, int point) const { return marks_[points(camera).first_mark + point]; }
  uint8_t& mark(int camera, int point) { return marks_[points(camera).first_mark + point]; }
  // The grid cell of an ideal pixel, clamped into the grid: its index (column and row in cx, cy).
  static int CellOf(const CameraPoints& cp, const Eigen::Vector2d& p, int* cx, int* cy);
  // Calls fn(point, squared distance) for every point of `camera` within `radius_px` of `q`.
  template <typename Fn>
  void ForWithin(int camera, const Eigen::Vector2d& q, double radius_px, Fn fn) const;
  const Rig& rig_;
  std::shared_ptr<const std::vector<CameraPoints>> images_;  // per camera
  std::vector<uint8_t> marks_;  // per point of every camera, kUsed | kNotWholeByLight
};

// Triangulates a point from its views (2 or more): DLT, then Gauss-Newton on the ideal-pixel
// reprojection error. nullopt when the rays do not pin it down or it lands behind a camera.
// `weights` (one per view, or null: all 1) scale each view's squared residual: a view known to
// be off (a partly hidden image) pulls less. residual_px stays the views' plain RMS.
std::optional<Point3D> TriangulateViews(const PreparedFrame& frame,
                                        const std::vector<RayView>& views,
                                        const std::vector<double>* weights = nullptr);

// New points from the frame's unused image points: each needs rays from `min_cameras` cameras
// meeting within the tolerances. Their image points are marked used.
std::vector<Point3D> FindPoints(PreparedFrame* frame, const CorrespondenceOptions& options);

// The epipolar line in camera b (ideal pixels, normalized) of ideal pixel `p` of camera a.
Eigen::Vector3d EpipolarLine(const Rig& rig, int a, int b, const Eigen::Vector2d& p);

}  // namespace mocap::recon
