#pragma once
// Subject calibration: the figure's dimensions for one person, measured from the first second
// of the start pose (and, optionally, a range-of-motion trial), and the subject file that live
// sessions reuse.
//
// From the start pose, every segment frame is parallel to the pelvis frame (the figure's zero
// pose). The reference figure is fitted to the mean marker positions by a similarity (scale,
// attitude, position); then each joint centre is placed from the markers around it (those
// within 0.15 m of it on the reference, else its segment's own): their mean plus the
// reference's offset from them, scaled and turned. This is the usual regression from
// anatomical markers (as Plug-in Gait places knee and ankle centres from the marker and a joint
// width), with widths from the subject's size. With a range-of-motion trial, the hip and
// shoulder centres are instead found functionally: the knee (elbow) marker's path in the pelvis
// (chest) frame is fitted with a sphere, whose centre is the joint's. Segment lengths are then
// the distances between joint centres, and marker offsets their places in the segment frames.

#include <string>
#include <vector>

#include "core/marker_set.h"
#include "ik/figure.h"
#include "ik/figure_solver.h"

namespace mocap::ik {

struct SubjectOptions {
  int min_tpose_frames = 20;             // frames of the start pose to average
  double max_tpose_fit_rms_m = 0.04;     // the reference figure fits the start pose this well
  int max_unseen_markers = 2;            // markers measured in under half the start-pose frames
                                         // (hidden from all but one camera, say) that are placed
                                         // where the fitted reference figure has them instead,
                                         // one per segment at most; more: no measurement
  double max_tpose_motion_rms_m = 0.02;  // ... held still: the markers' RMS distance from their
                                         // mean over the start-pose frames (a person standing
                                         // sways by millimetres; a walk moves them by decimetres)
  double anchor_radius_m = 0.15;         // markers this near a joint centre (reference) place it
  double max_sphere_rms_m = 0.004;       // a functional centre's sphere fits its path this well
  double max_centre_sigma_m = 0.003;     // ... and its centre is known this well (standard
                                         // error; a path in one plane leaves it free)
  double min_turn_rad = 0.1;             // ... and the path turns about it this much (1 sigma)
                                         // both ways: along a short arc the centre's depth rests
                                         // on the curvature alone, which a systematic error of a
                                         // tenth of a millimetre bends by millimetres
  std::string Validate() const;          // empty when valid
};

struct SubjectCalibration {
  Figure figure;
  double scale = 1;  // subject size / reference (1.70 m)
  int tpose_frames = 0;
  double tpose_fit_rms_m = 0;
  std::vector<std::string> functional;             // joints placed from the range of motion
  std::vector<std::string> placed_from_reference;  // markers the start pose did not measure
};

// InputError when the start pose is not there (too few frames, a marker never seen, a poor
// fit), naming what is wrong. `range_of_motion` may be empty.
SubjectCalibration CalibrateSubject(const Figure& reference, const std::vector<MarkerFrame>& tpose,
                                    const std::vector<MarkerFrame>& range_of_motion,
                                    const SubjectOptions& options = {});

// The subject file (YAML, versioned): the figure's segment offsets and marker offsets.
void SaveSubject(const SubjectCalibration& subject, const std::string& path);
// Reads a subject file for `markers`; InputError naming file, line and the marker or segment
// when it is for another marker set or figure.
SubjectCalibration LoadSubject(const std::string& path, const MarkerSet& markers);

}  // namespace mocap::ik
