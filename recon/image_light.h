#pragma once
// How much light a whole marker's image gives in each camera, learned from the images of
// markers measured well, so that an image giving much less can be known partly hidden.
//
// On images of a few pixels a partly hidden marker stays round (the lens's blur and the pixels
// make any small spot round), so its shape cannot say that its centre lies at the visible
// part's; its light can. A marker's image covers the sphere's silhouette, whose area in pixels
// is the camera's local magnification (pixels per square metre across the line of sight, at the
// marker's distance, through the lens's distortion) times the silhouette's; so a whole marker's
// intensity divided by that magnification is the same anywhere in a camera's view (markers'
// own pixels are as bright wherever they are: the twin's sensor model, and a real marker lit by
// a ring light that saturates its pixels). Each camera keeps the median of that over the last
// kWindow images learned: partly hidden ones among them, always a minority, do not move it.

#include <Eigen/Core>
#include <vector>

#include "recon/rig.h"

namespace mocap::recon {

class ImageLight {
 public:
  static constexpr int kWindow = 256;       // images per camera the median is over
  static constexpr int kMinImages = 64;     // images learned before a camera's light is known
  static constexpr int kRefreshEvery = 32;  // images learned between recomputed medians

  explicit ImageLight(int num_cameras = 0);

  // The share of a whole marker's light that an image of `intensity` (ImagePoint::intensity)
  // gives of a marker at `world` in `camera` (camera `index` of the rig): about 1 whole, 0.5 half
  // hidden; NaN while the camera's light is not known, or the intensity is not (0).
  double Share(const RigCamera& camera, int index, const Eigen::Vector3d& world,
               float intensity) const;
  // Learns from the image of a marker measured well (whole as far as its shape tells).
  void Learn(const RigCamera& camera, int index, const Eigen::Vector3d& world, float intensity);

 private:
  struct CameraLight {
    std::vector<float> window;  // the last kWindow images' light per unit magnification
    int next = 0;               // where the next one goes once the window is full
    int since_refresh = 0;
    double median;
  };
  std::vector<CameraLight> cameras_;
};

// Pixels per square metre across the line of sight at `world`, through `camera`'s lens: the
// image area a small disk facing the camera there covers per square metre of it. NaN behind
// the camera.
double ImageMagnification(const RigCamera& camera, const Eigen::Vector3d& world);

}  // namespace mocap::recon
