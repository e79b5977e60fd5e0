#pragma once
// The subject measured as frames come: the twin's pipeline (scenarios/pipeline.cc) and the live
// rig (live/live_pipeline.h) both wait for the start pose with this, so that they measure it the
// same way, over the same frames.
//
// Labeled frames are added one by one. Once `tpose_frames` of the start pose and
// `range_of_motion_frames` after it are held, the subject is measured (ik/subject.h). If it
// cannot be (the subject was not yet still, a marker hidden), the oldest quarter of the
// start-pose window is forgotten and it is tried again when the window is full again; the first
// failure is kept, for the message that names why no figure was solved.

#include <deque>
#include <optional>
#include <string>

#include "ik/figure.h"
#include "ik/figure_solver.h"
#include "ik/subject.h"

namespace mocap::ik {

class SubjectMeasurer {
 public:
  // `tpose_frames` >= 1 frames of the start pose (the twin's and the live rig's tpose_s x fps,
  // rounded down), then `range_of_motion_frames` of a range-of-motion trial (0: none).
  SubjectMeasurer(Figure reference, size_t tpose_frames, size_t range_of_motion_frames = 0,
                  const SubjectOptions& options = {});

  enum class Outcome {
    kWaiting,   // the window is not full yet
    kMeasured,  // this frame completed it: subject() is set; frames() holds the window
    kFailed,    // it was full and the measurement failed: the oldest forgotten() frames dropped
  };
  // Adds a labeled frame; after kMeasured, further frames are not held (kMeasured again).
  Outcome Add(const MarkerFrame& frame);

  const std::optional<SubjectCalibration>& subject() const { return subject_; }
  // The frames held: the window being filled, or the one the subject was measured from.
  const std::deque<MarkerFrame>& frames() const { return frames_; }
  size_t forgotten() const { return forgotten_; }  // by the last failed attempt
  int attempts() const { return attempts_; }
  const std::string& first_failure() const { return first_failure_; }
  const std::string& last_failure() const { return last_failure_; }
  size_t window() const { return tpose_frames_ + range_of_motion_frames_; }

 private:
  Figure reference_;
  size_t tpose_frames_, range_of_motion_frames_;
  SubjectOptions options_;
  std::deque<MarkerFrame> frames_;
  std::optional<SubjectCalibration> subject_;
  size_t forgotten_ = 0;
  int attempts_ = 0;
  std::string first_failure_, last_failure_;
};

}  // namespace mocap::ik
