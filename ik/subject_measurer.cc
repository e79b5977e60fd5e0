#include "ik/subject_measurer.h"

#include <algorithm>
#include <utility>
#include <vector>

#include "core/error.h"

namespace mocap::ik {

SubjectMeasurer::SubjectMeasurer(Figure reference, size_t tpose_frames,
                                 size_t range_of_motion_frames, const SubjectOptions& options)
    : reference_(std::move(reference)),
      tpose_frames_(std::max<size_t>(1, tpose_frames)),
      range_of_motion_frames_(range_of_motion_frames),
      options_(options) {}

SubjectMeasurer::Outcome SubjectMeasurer::Add(const MarkerFrame& frame) {
  if (subject_) return Outcome::kMeasured;
  frames_.push_back(frame);
  if (frames_.size() < window()) return Outcome::kWaiting;
  std::vector<MarkerFrame> tpose, range_of_motion;
  for (size_t i = 0; i < frames_.size(); ++i)
    (i < tpose_frames_ ? tpose : range_of_motion).push_back(frames_[i]);
  ++attempts_;
  try {
    subject_ = CalibrateSubject(reference_, tpose, range_of_motion, options_);
  } catch (const InputError& e) {
    last_failure_ = e.what();
    if (first_failure_.empty()) first_failure_ = last_failure_;
    forgotten_ = std::min(frames_.size(), std::max<size_t>(1, tpose_frames_ / 4));
    frames_.erase(frames_.begin(), frames_.begin() + static_cast<std::ptrdiff_t>(forgotten_));
    return Outcome::kFailed;
  }
  last_failure_.clear();
  return Outcome::kMeasured;
}

}  // namespace mocap::ik
