#pragma once
// Another system's labeled markers through our back end: the marker set mapped onto the file's
// labels, the subject measured from a still stretch (or, with none, the reference figure
// scaled to the markers), and the figure solved frame by frame. `mocap solve` (apps/
// solve_command.h) wires these to the files.

#include <cstdint>
#include <string>
#include <vector>

#include "core/marker_set.h"
#include "ik/figure_solver.h"
#include "ik/subject.h"
#include "io/marker_recording.h"
#include "solve/gap_fill.h"

namespace mocap::solve {

// Each marker of `set`'s index in the recording's labels. InputError naming `source` and every
// label of the set the recording lacks.
std::vector<int> MapMarkerSet(const MarkerSet& set, const io::MarkerRecording& recording,
                              const std::string& source);

// Frame k of the recording as the figure solver takes it (set order): measured weight 1, filled
// options.filled_weight, missing 0.
ik::MarkerFrame MarkerFrameAt(const io::MarkerRecording& recording, const std::vector<int>& mapping,
                              size_t k, const ik::IkOptions& options);

struct SubjectMeasurement {
  ik::SubjectCalibration subject;
  bool measured = false;      // from a still stretch; false: the reference scaled (no stretch)
  int64_t first_frame = -1;   // the stretch's first frame id (measured)
  int64_t frames = 0;         // ... and its length
  int attempts = 0;           // windows tried
  std::string first_failure;  // why the first window tried was not a still stretch
};

// The subject from the first still stretch of `still_s` (tried every quarter of it from the
// start, as the twin's pipeline retries the start pose). With none, the reference figure
// scaled by the median ratio of the markers' distances on each segment to the reference's, and
// each marker's offset on its segment fitted to the take's motion (the figure solved, each
// marker's mean place in its segment's frame taken, and again): measured false, first_failure
// says why no stretch served. InputError when not even that can be done (no two markers of one
// segment seen together).
SubjectMeasurement MeasureSubject(const ik::Figure& reference, const io::MarkerRecording& recording,
                                  const std::vector<int>& mapping, double still_s,
                                  const ik::IkOptions& ik_options,
                                  const ik::SubjectOptions& options = {});

// Whether the frame places the figure's root: three markers of its segment seen.
bool RootPlaced(const ik::Figure& figure, const ik::MarkerFrame& frame);

// Where `figure`, solved (refined) on the markers seen in each frame of `recording` (from
// `filled`'s markers when given), puts every marker of the set, and how sure that is per frame:
// the larger of how near it puts the marker where it is measured (median, at least half a
// millimetre) and how loosely the markers seen there hold it (ik::SpreadOfPose). A joint the
// markers seen hold more than twice as loosely as usual is bridged from the frames either side
// that hold it (slerp, as sure as the take's own bridges of that length). The gap fill's guide
// (solve/gap_fill.h).
FillGuide GuideFromFigure(const ik::Figure& figure, const io::MarkerRecording& recording,
                          const std::vector<int>& mapping, const ik::IkOptions& ik_options,
                          const io::MarkerRecording* filled = nullptr);

// The reference figure with every length (segment offsets, marker offsets) times `scale`.
ik::Figure ScaledFigure(const ik::Figure& reference, double scale);

}  // namespace mocap::solve
