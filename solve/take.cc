#include "solve/take.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace mocap::solve {
namespace {
constexpr double kMinGuideSigmaM = 0.0005;  // the figure puts a marker no nearer than this
constexpr double kMinNoiseM = 0.0001;       // nor is a marker measured surer than this
// A 3D miss of normal spread: its RMS is 1.13 times its median.
constexpr double kRmsPerMedianMiss = 1.13;
}  // namespace

std::vector<int> MapMarkerSet(const MarkerSet& set, const io::MarkerRecording& recording,
                              const std::string& source) {
  std::vector<int> mapping;
  std::vector<std::string> lacking;
  for (const MarkerSpec& spec : set.markers) {
    const auto it = std::find(recording.labels.begin(), recording.labels.end(), spec.name);
    if (it == recording.labels.end()) lacking.push_back(spec.name);
    mapping.push_back(static_cast<int>(it - recording.labels.begin()));
  }
  if (!lacking.empty()) {
    std::string names;
    for (const std::string& l : lacking) names += (names.empty() ? "" : ", ") + l;
    throw InputError(source + ": marker set '" + set.name + "' names " +
                     std::to_string(lacking.size()) + " label(s) the file does not have: " + names);
  }
  return mapping;
}

ik::MarkerFrame MarkerFrameAt(const io::MarkerRecording& recording, const std::vector<int>& mapping,
                              size_t k, const ik::IkOptions& options) {
  ik::MarkerFrame frame;
  for (int index : mapping) {
    const io::MarkerSample& s = recording.frames[k].markers[index];
    frame.position.push_back(s.position_m);
    frame.weight.push_back(ik::MarkerWeight(s.state == io::MarkerSampleState::kMeasured,
                                            s.state == io::MarkerSampleState::kFilled, options));
  }
  return frame;
}

bool RootPlaced(const ik::Figure& figure, const ik::MarkerFrame& frame) {
  int seen = 0;
  for (size_t m = 0; m < figure.markers.size(); ++m)
    seen += figure.markers[m].segment == 0 && frame.weight[m] > 0;
  return seen >= 3;
}

namespace {

double Median(std::vector<double> v) {  // of a non-empty list
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

constexpr double kLooseJoint = 2;  // a joint held looser than this times its median is bridged
constexpr double kMinBridgeSigmaRad = 0.001;
constexpr size_t kBridgeSample = 400;  // frames sampled for each bridge length
constexpr int kBridgeLengths = 12;     // half-gaps of 1, 2, 4, ... 2^11 frames

// Each frame's figure solved on the markers seen there.
struct SeenSolve {
  bool solved = false;  // the root placed
  ik::Pose pose;
  ik::PoseInWorld placed;  // of `pose`
  ik::PoseSpread spread;   // per unit of noise
};

std::vector<SeenSolve> SolveOnSeen(ik::FigureSolver& solver, const io::MarkerRecording& recording,
                                   const io::MarkerRecording* filled,
                                   const std::vector<int>& mapping, const ik::IkOptions& options) {
  std::vector<SeenSolve> out(recording.frames.size());
  for (size_t k = 0; k < recording.frames.size(); ++k) {
    const ik::MarkerFrame frame = MarkerFrameAt(recording, mapping, k, options);
    if (!RootPlaced(solver.figure(), frame)) continue;
    // From the filled markers first: a leg left with one marker is solved near where it is,
    // not from the previous frame's angles into another minimum.
    ik::Pose pose = solver.Solve(filled ? MarkerFrameAt(*filled, mapping, k, options) : frame).pose;
    if (filled) pose = solver.Refine(pose, frame);
    out[k] = {true, pose, solver.figure().Place(pose),
              ik::SpreadOfPose(solver.figure(), pose, frame)};
  }
  return out;
}

// How far a joint's rotation strays from the slerp between its rotations h frames either side,
// RMS over frames where all three hold it, for h = 2^i: how wrong a bridge across 2h frames is at
// its middle, as the take's own motion says. NaN where no frame tells.
std::vector<double> BridgeErrors(const std::vector<SeenSolve>& seen,
                                 const std::vector<uint8_t>& held, int segment) {
  std::vector<double> error(kBridgeLengths, std::numeric_limits<double>::quiet_NaN());
  const size_t n = seen.size();
  for (int i = 0; i < kBridgeLengths; ++i) {
    const size_t h = size_t{1} << i;
    if (2 * h >= n) break;
    const size_t stride = std::max<size_t>(1, (n - 2 * h) / kBridgeSample);
    double sum = 0;
    size_t count = 0;
    for (size_t k = h; k + h < n; k += stride) {
      if (!held[k - h] || !held[k] || !held[k + h]) continue;
      const Eigen::Quaterniond mid =
          seen[k - h].pose.rotation[segment].slerp(0.5, seen[k + h].pose.rotation[segment]);
      const double e = mid.angularDistance(seen[k].pose.rotation[segment]);
      sum += e * e;
      ++count;
    }
    if (count > 0) error[i] = std::sqrt(sum / static_cast<double>(count));
  }
  return error;
}

// BridgeErrors at a half-gap of h frames: log-linear between the lengths measured, growing as
// h^2 beyond the longest (a steady acceleration). NaN when none was measured.
double BridgeErrorAt(const std::vector<double>& error, double h) {
  int last = -1;
  for (int i = 0; i < kBridgeLengths; ++i) {
    if (std::isfinite(error[i])) last = i;
  }
  if (last < 0) return std::numeric_limits<double>::quiet_NaN();
  const double x = std::log2(std::max(1.0, h));
  if (x >= last) return error[last] * std::pow(h / std::exp2(last), 2);
  const int i = static_cast<int>(x);
  const double lo = std::isfinite(error[i]) ? error[i] : error[last];
  const double hi = std::isfinite(error[i + 1]) ? error[i + 1] : lo;
  return lo + (hi - lo) * (x - i);
}

// Where the markers seen hold a joint loosely (a foot with both its markers gone), its
// rotation bridged from the frames either side that hold it: the slerp between them, as sure
// as the take's own bridges of that length were (BridgeErrors), least sure in the middle, plus
// the ends' own spreads. Written into each frame's prior; runs at the take's ends stay free.
void BridgeLooseJoint(int segment, const std::vector<SeenSolve>& seen, double noise,
                      std::vector<ik::RotationPrior>* priors) {
  const size_t n = seen.size();
  std::vector<double> spreads;
  for (const SeenSolve& f : seen) {
    if (f.solved) spreads.push_back(f.spread.rotation[segment]);
  }
  if (spreads.empty()) return;
  const double limit = kLooseJoint * Median(spreads);
  std::vector<uint8_t> held(n);
  for (size_t k = 0; k < n; ++k)
    held[k] = seen[k].solved && seen[k].spread.rotation[segment] <= limit;
  const std::vector<double> errors = BridgeErrors(seen, held, segment);
  for (size_t a = 0; a < n; ++a) {
    if (held[a] || a == 0 || !held[a - 1]) continue;
    size_t b = a;
    while (b < n && !held[b]) ++b;
    if (b == n) break;
    const size_t first = a - 1, gap = b - first;  // the frames either side that hold it
    const double middle = BridgeErrorAt(errors, 0.5 * static_cast<double>(gap));
    if (!std::isfinite(middle)) continue;
    const double ends_first = noise * seen[first].spread.rotation[segment],
                 ends_last = noise * seen[b].spread.rotation[segment];
    for (size_t k = a; k < b; ++k) {
      if (!seen[k].solved) continue;
      const double t = static_cast<double>(k - first) / static_cast<double>(gap);
      const double bridge = middle * 4 * t * (1 - t);
      const double sigma =
          std::max(kMinBridgeSigmaRad, std::hypot(bridge, (1 - t) * ends_first, t * ends_last));
      ik::RotationPrior& p = (*priors)[k];
      p.target.rotation[segment] =
          seen[first].pose.rotation[segment].slerp(t, seen[b].pose.rotation[segment]);
      p.weight[segment] = noise * noise / (sigma * sigma);
    }
    a = b;
  }
}

}  // namespace

FillGuide GuideFromFigure(const ik::Figure& figure, const io::MarkerRecording& recording,
                          const std::vector<int>& mapping, const ik::IkOptions& ik_options,
                          const io::MarkerRecording* filled) {
  ik::IkOptions options = ik_options;
  options.refine = true;
  ik::FigureSolver solver(figure, options);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const size_t frames = recording.frames.size(), markers = mapping.size();
  FillGuide guide;
  guide.position.assign(frames, std::vector<Eigen::Vector3d>(recording.labels.size(),
                                                             Eigen::Vector3d::Constant(nan)));
  guide.sigma_m.assign(frames, std::vector<double>(recording.labels.size(), nan));
  std::vector<SeenSolve> seen = SolveOnSeen(solver, recording, filled, mapping, options);
  // How far the figure puts each marker from where it is measured.
  std::vector<std::vector<double>> misses(markers);
  std::vector<double> all_misses;
  for (size_t k = 0; k < frames; ++k) {
    if (!seen[k].solved) continue;
    for (size_t m = 0; m < markers; ++m) {
      const io::MarkerSample& s = recording.frames[k].markers[mapping[m]];
      if (s.state != io::MarkerSampleState::kMeasured) continue;
      misses[m].push_back((seen[k].placed.marker[m] - s.position_m).norm());
      all_misses.push_back(misses[m].back());
    }
  }
  if (all_misses.empty()) return guide;
  // Spreads from median misses: a few frames where the solve went astray (a leg with one
  // marker left) would otherwise make a steady marker's guide worthless everywhere.
  const double noise = std::max(kMinNoiseM, kRmsPerMedianMiss * Median(all_misses));
  std::vector<double> sigma(markers, nan);
  for (size_t m = 0; m < markers; ++m) {
    if (!misses[m].empty())
      sigma[m] = std::max(kMinGuideSigmaM, kRmsPerMedianMiss * Median(std::move(misses[m])));
  }
  // The joints the markers seen leave loose, bridged in time, and those frames solved again.
  std::vector<ik::RotationPrior> priors(frames);
  for (size_t k = 0; k < frames; ++k) {
    if (!seen[k].solved) continue;
    priors[k].target = seen[k].pose;
    priors[k].weight.assign(figure.segments.size(), 0);
  }
  for (int s = 1; s < static_cast<int>(figure.segments.size()); ++s)
    BridgeLooseJoint(s, seen, noise, &priors);
  for (size_t k = 0; k < frames; ++k) {
    if (!seen[k].solved) continue;
    if (std::any_of(priors[k].weight.begin(), priors[k].weight.end(),
                    [](double w) { return w > 0; })) {
      const ik::MarkerFrame frame = MarkerFrameAt(recording, mapping, k, options);
      seen[k].pose = solver.Refine(seen[k].pose, frame, nullptr, &priors[k]);
      seen[k].spread = ik::SpreadOfPose(figure, seen[k].pose, frame, &priors[k]);
      seen[k].placed = figure.Place(seen[k].pose);
    }
    // Each frame's guide as sure as the markers seen there (and the bridges) hold it.
    for (size_t m = 0; m < markers; ++m) {
      guide.position[k][mapping[m]] = seen[k].placed.marker[m];
      if (std::isfinite(sigma[m]))
        guide.sigma_m[k][mapping[m]] = std::max(sigma[m], noise * seen[k].spread.marker[m]);
    }
  }
  return guide;
}

ik::Figure ScaledFigure(const ik::Figure& reference, double scale) {
  ik::Figure f = reference;
  for (ik::Segment& s : f.segments) s.offset *= scale;
  for (ik::FigureMarker& m : f.markers) m.offset *= scale;
  return f;
}

namespace {

constexpr int kOffsetRounds = 8;
constexpr size_t kOffsetFrames = 400;  // frames of the take solved per round, at most

// The median over marker pairs of one segment, seen together, of their mean distance over the
// take against the reference's; 0 when there is no such pair.
double ScaleFromSegments(const ik::Figure& reference, const io::MarkerRecording& recording,
                         const std::vector<int>& mapping) {
  std::vector<double> ratios;
  const size_t n = reference.markers.size();
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      if (reference.markers[i].segment != reference.markers[j].segment) continue;
      const double ref = (reference.markers[i].offset - reference.markers[j].offset).norm();
      if (ref < 0.02) continue;
      double sum = 0;
      int count = 0;
      for (const io::MarkerRecordingFrame& f : recording.frames) {
        const io::MarkerSample &a = f.markers[mapping[i]], &b = f.markers[mapping[j]];
        if (a.state == io::MarkerSampleState::kMissing ||
            b.state == io::MarkerSampleState::kMissing)
          continue;
        sum += (a.position_m - b.position_m).norm();
        ++count;
      }
      if (count > 0) ratios.push_back(sum / count / ref);
    }
  }
  if (ratios.empty()) return 0;
  std::nth_element(ratios.begin(), ratios.begin() + static_cast<std::ptrdiff_t>(ratios.size() / 2),
                   ratios.end());
  return ratios[ratios.size() / 2];
}

// Each marker's place on its segment, fitted to the take: the figure solved over the take
// (refined), each marker's mean place in its segment's frame taken as its offset, and again
// (kOffsetRounds times). Without a still stretch the reference's offsets are only where a
// marker set's author guessed the markers would sit; the motion shows where they do.
ik::Figure FitMarkerOffsets(ik::Figure figure, const io::MarkerRecording& recording,
                            const std::vector<int>& mapping, const ik::IkOptions& ik_options) {
  ik::IkOptions options = ik_options;
  options.refine = true;
  const size_t stride = std::max<size_t>(1, recording.frames.size() / kOffsetFrames);
  for (int round = 0; round < kOffsetRounds; ++round) {
    ik::FigureSolver solver(figure, options);
    std::vector<Eigen::Vector3d> sum(figure.markers.size(), Eigen::Vector3d::Zero());
    std::vector<int> count(figure.markers.size(), 0);
    for (size_t k = 0; k < recording.frames.size(); k += stride) {
      const ik::MarkerFrame frame = MarkerFrameAt(recording, mapping, k, options);
      const ik::IkResult r = solver.Solve(frame);
      for (size_t m = 0; m < figure.markers.size(); ++m) {
        if (frame.weight[m] < 1) continue;  // measured only
        const int s = figure.markers[m].segment;
        sum[m] += r.placed.rotation[s].conjugate() * (frame.position[m] - r.placed.joint_centre[s]);
        ++count[m];
      }
    }
    for (size_t m = 0; m < figure.markers.size(); ++m) {
      if (count[m] > 0) figure.markers[m].offset = sum[m] / count[m];
    }
  }
  return figure;
}

}  // namespace

SubjectMeasurement MeasureSubject(const ik::Figure& reference, const io::MarkerRecording& recording,
                                  const std::vector<int>& mapping, double still_s,
                                  const ik::IkOptions& ik_options,
                                  const ik::SubjectOptions& options) {
  SubjectMeasurement out;
  const size_t window =
      std::max<size_t>(static_cast<size_t>(options.min_tpose_frames),
                       static_cast<size_t>(std::llround(still_s * recording.rate_hz)));
  const size_t step = std::max<size_t>(1, window / 4);
  for (size_t start = 0; start + window <= recording.frames.size(); start += step) {
    std::vector<ik::MarkerFrame> frames;
    for (size_t k = start; k < start + window; ++k)
      frames.push_back(MarkerFrameAt(recording, mapping, k, ik_options));
    ++out.attempts;
    try {
      out.subject = ik::CalibrateSubject(reference, frames, {}, options);
    } catch (const InputError& e) {
      if (out.first_failure.empty()) out.first_failure = e.what();
      continue;
    }
    out.measured = true;
    out.first_frame = recording.FrameId(start);
    out.frames = static_cast<int64_t>(window);
    return out;
  }
  if (out.first_failure.empty()) {
    out.first_failure = "the take (" + std::to_string(recording.frames.size()) +
                        " frames) is shorter than the " + std::to_string(window) +
                        " frames a still stretch takes";
  }
  const double scale = ScaleFromSegments(reference, recording, mapping);
  if (!(scale > 0)) {
    throw InputError(
        "the subject cannot be measured: no still stretch (" + out.first_failure +
        "), and no two markers of one segment are seen together to scale the reference figure by");
  }
  out.subject.figure =
      FitMarkerOffsets(ScaledFigure(reference, scale), recording, mapping, ik_options);
  out.subject.scale = scale;
  return out;
}

}  // namespace mocap::solve
