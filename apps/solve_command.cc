#include "apps/solve_command.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>

#include "apps/export_command.h"
#include "core/error.h"
#include "core/marker_set.h"
#include "figure_io/bvh_writer.h"
#include "figure_io/gltf_writer.h"
#include "figure_io/joints_csv.h"
#include "ik/figure_solver.h"
#include "ik/subject.h"
#include "io/c3d.h"
#include "io/marker_file.h"
#include "report/charts.h"
#include "solve/gap_fill.h"
#include "solve/take.h"

namespace mocap::apps {
namespace {

namespace fs = std::filesystem;

struct Input {
  io::MarkerRecording read;       // as the file holds it
  io::MarkerRecording recording;  // with the set's gaps filled
  std::vector<int> mapping;       // the set's markers in the recording
  std::vector<std::vector<int>> clusters;
  std::vector<std::string> warnings;
  solve::GapFillReport fill;
  double fill_ms = 0;  // both passes
};

// The recording's indices of the markers of each segment with three or more: rigid clusters.
std::vector<std::vector<int>> Clusters(const MarkerSet& set, const std::vector<int>& mapping) {
  std::map<std::string, std::vector<int>> by_body;
  for (size_t m = 0; m < set.markers.size(); ++m)
    by_body[set.markers[m].body].push_back(mapping[m]);
  std::vector<std::vector<int>> out;
  for (auto& [body, markers] : by_body) {
    if (markers.size() >= 3) out.push_back(std::move(markers));
  }
  return out;
}

// The set's gaps filled from the file's markers (and, with a guide, the figure's places).
void Fill(Input* in, const solve::FillGuide* guide) {
  const auto t0 = std::chrono::steady_clock::now();
  in->recording = in->read;
  in->fill = solve::FillGaps(in->mapping, in->clusters, {}, &in->recording, guide);
  in->fill_ms +=
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Reads a marker file, maps the marker set onto it and fills the set's gaps.
Input ReadInput(const std::string& path, const SolveArgs& a, const MarkerSet& set) {
  Input in;
  in.read = io::ReadMarkerFile(path, {a.rate_hz, a.strict}, &in.warnings);
  if (a.rate_hz > 0 && a.rate_hz != in.read.rate_hz) {  // a markers.csv took --rate as its own
    in.warnings.push_back(path + ": --rate " + std::to_string(a.rate_hz) +
                          " Hz used instead of the file's " + std::to_string(in.read.rate_hz) +
                          " Hz");
    in.read.rate_hz = a.rate_hz;
  }
  if (in.read.frames.empty()) throw InputError(path + ": holds no frames of markers");
  in.mapping = solve::MapMarkerSet(set, in.read, path);
  in.clusters = Clusters(set, in.mapping);
  Fill(&in, nullptr);
  return in;
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

nlohmann::json OrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

struct Solved {
  std::vector<std::optional<ik::IkResult>> results;  // per frame
  std::vector<double> residual_mm;                   // per solved frame: RMS over its markers
  std::vector<double> marker_sum2;                   // per set marker: squared misses, and
  std::vector<int> marker_count;                     // ... how many
  double ms_per_frame = 0;
};

Solved SolveFrames(const Input& in, const ik::Figure& figure, const ik::IkOptions& options) {
  Solved s;
  ik::FigureSolver solver(figure, options);
  s.results.resize(in.recording.frames.size());
  s.marker_sum2.assign(figure.markers.size(), 0);
  s.marker_count.assign(figure.markers.size(), 0);
  const auto t0 = std::chrono::steady_clock::now();
  for (size_t k = 0; k < in.recording.frames.size(); ++k) {
    const ik::MarkerFrame frame = solve::MarkerFrameAt(in.recording, in.mapping, k, options);
    if (!solve::RootPlaced(figure, frame)) continue;
    const ik::IkResult r = solver.Solve(frame);
    s.residual_mm.push_back(1000 * r.marker_rms_m);
    for (size_t m = 0; m < figure.markers.size(); ++m) {
      if (frame.weight[m] <= 0) continue;
      s.marker_sum2[m] += (r.placed.marker[m] - frame.position[m]).squaredNorm();
      ++s.marker_count[m];
    }
    s.results[k] = r;
  }
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  s.ms_per_frame =
      in.recording.frames.empty() ? 0 : ms / static_cast<double>(in.recording.frames.size());
  return s;
}

// ik_residual.png (each frame's RMS, and each marker's miss over time) and marker_states.png
// (each marker of the set: measured, filled in the file, filled here, missing).
void WritePictures(const std::string& dir, const Input& in, const Solved& solved,
                   const ik::Figure& figure, const MarkerSet& set, const ik::IkOptions& options) {
  const size_t frames = in.recording.frames.size();
  const double step = 1 / in.recording.rate_hz;
  const double start = static_cast<double>(in.recording.first_frame) * step;
  std::vector<std::string> names;
  for (const MarkerSpec& m : set.markers) names.push_back(m.name);
  report::LineChart rms;
  rms.title = "The figure's miss of the markers (RMS over each frame's markers)";
  rms.y_label = "residual (mm)";
  report::Series series{"RMS", {}, std::nullopt};
  report::Heatmap per_marker;
  per_marker.title = "Each marker's miss (grey: not solved or not seen)";
  per_marker.row_labels = names;
  per_marker.values.assign(names.size(), std::vector<double>(frames, report::kNaN));
  per_marker.column_start = start;
  per_marker.column_step = step;
  per_marker.unit = "miss (mm)";
  per_marker.clip_percentile = 99.5;
  for (size_t k = 0; k < frames; ++k) {
    rms.x.push_back(start + static_cast<double>(k) * step);
    if (!solved.results[k]) {
      series.y.push_back(report::kNaN);
      continue;
    }
    series.y.push_back(1000 * solved.results[k]->marker_rms_m);
    const ik::MarkerFrame frame = solve::MarkerFrameAt(in.recording, in.mapping, k, options);
    for (size_t m = 0; m < figure.markers.size(); ++m) {
      if (frame.weight[m] > 0)
        per_marker.values[m][k] =
            1000 * (solved.results[k]->placed.marker[m] - frame.position[m]).norm();
    }
  }
  rms.series = {series};
  report::WritePanels(dir + "/ik_residual.png",
                      {"The figure against the markers", {rms, per_marker}, 1400});
  report::Heatmap states;
  states.title = "Each marker of the set";
  states.row_labels = names;
  states.column_start = start;
  states.column_step = step;
  states.categories = {{"measured", report::Rgb{44, 160, 44}},
                       {"filled in the file", report::Rgb{31, 119, 180}},
                       {"filled here", report::Rgb{255, 127, 14}},
                       {"missing", report::Rgb{214, 39, 40}}};
  states.values.assign(names.size(), std::vector<double>(frames, 3));
  for (size_t k = 0; k < frames; ++k) {
    for (size_t m = 0; m < names.size(); ++m) {
      const io::MarkerSampleState read = in.read.frames[k].markers[in.mapping[m]].state;
      const io::MarkerSampleState now = in.recording.frames[k].markers[in.mapping[m]].state;
      states.values[m][k] = read == io::MarkerSampleState::kMeasured ? 0
                            : read == io::MarkerSampleState::kFilled ? 1
                            : now == io::MarkerSampleState::kFilled  ? 2
                                                                     : 3;
    }
  }
  report::WritePanels(dir + "/marker_states.png", {"Markers read and filled", {states}, 1400});
}

nlohmann::json SubjectJson(const solve::SubjectMeasurement& m, const std::string& source,
                           const ik::FigureSolver& solver) {
  nlohmann::json j;
  j["measured"] = m.measured;
  j["source"] = source;
  j["attempts"] = m.attempts;
  j["scale"] = m.subject.scale;
  if (m.measured && m.attempts == 0) {
    j["method"] = "subject file";
  } else if (m.measured) {
    j["method"] = "still stretch";
    j["first_frame"] = m.first_frame;
    j["frames"] = m.frames;
    j["tpose_fit_rms_mm"] = 1000 * m.subject.tpose_fit_rms_m;
    j["placed_from_reference"] = m.subject.placed_from_reference;
  } else {
    j["method"] =
        "reference figure scaled to the markers' distances, marker offsets fitted to the take's "
        "motion";
    j["reason"] = "no still stretch: " + m.first_failure;
  }
  j["unworn_segments"] = solver.UnwornSegments();
  return j;
}

// What was solved and how (solve.json): the input, the fill, the subject, the IK residual,
// timing and warnings.
struct Outcome {
  const Input& in;
  const std::optional<Input>& still;
  const MarkerSet& set;
  const solve::SubjectMeasurement& subject;
  const Solved& solved;
  double total_ms = 0;
  std::vector<std::string> Warnings() const {
    std::vector<std::string> w = in.warnings;
    if (still) w.insert(w.end(), still->warnings.begin(), still->warnings.end());
    return w;
  }
};

nlohmann::json SolveJson(const SolveArgs& a, const Outcome& o, const ik::IkOptions& ik_options) {
  const Input& in = o.in;
  nlohmann::json j;
  j["input"] = a.input;
  j["frames"] = in.recording.frames.size();
  j["fps"] = in.recording.rate_hz;
  j["marker_set"] = o.set.name;
  j["markers"] = {{"in_file", in.recording.labels.size()},
                  {"in_set", o.set.markers.size()},
                  {"carried_through", in.recording.labels.size() - o.set.markers.size()}};
  j["fill"] = {{"gaps", in.fill.gaps},
               {"filled_gaps", in.fill.filled_gaps},
               {"filled_samples", in.fill.filled_samples},
               {"left_samples", in.fill.left_samples},
               {"never_seen", in.fill.never_seen}};
  const ik::FigureSolver solver(o.subject.subject.figure, ik_options);
  j["subject"] = SubjectJson(o.subject,
                             !a.subject_file.empty() ? a.subject_file
                             : o.still               ? a.static_file
                                                     : a.input,
                             solver);
  nlohmann::json per_marker = nlohmann::json::object();
  for (size_t m = 0; m < o.set.markers.size(); ++m) {
    per_marker[o.set.markers[m].name] =
        OrNull(o.solved.marker_count[m] > 0
                   ? 1000 * std::sqrt(o.solved.marker_sum2[m] / o.solved.marker_count[m])
                   : std::nan(""));
  }
  const std::vector<double>& r = o.solved.residual_mm;
  j["ik"] = {{"frames_solved", r.size()},
             {"refined", a.refine},
             {"residual_mm_median", OrNull(Quantile(r, 0.5))},
             {"residual_mm_p95", OrNull(Quantile(r, 0.95))},
             {"residual_mm_max", OrNull(*std::max_element(r.begin(), r.end()))},
             {"per_marker_rms_mm", per_marker}};
  j["timing"] = {
      {"fill_ms", in.fill_ms},
      {"ik_ms_per_frame", o.solved.ms_per_frame},
      {"total_ms_per_frame", o.total_ms / static_cast<double>(in.recording.frames.size())}};
  j["warnings"] = o.Warnings();
  return j;
}

// The figure's files, the filled markers, the subject and the pictures.
void WriteOutputs(const std::string& dir, const Outcome& o, const ik::IkOptions& ik_options) {
  const ik::Figure& figure = o.subject.subject.figure;
  const io::MarkerRecording& rec = o.in.recording;
  {
    figure_io::JointsCsvWriter joints(dir + "/joints.csv", dir + "/joint_centres.csv", figure);
    for (size_t k = 0; k < o.solved.results.size(); ++k) {
      if (o.solved.results[k]) joints.Append(rec.FrameId(k), *o.solved.results[k]);
    }
  }
  std::vector<ik::Pose> poses(o.solved.results.size());
  for (size_t k = 0; k < poses.size(); ++k) {
    if (o.solved.results[k]) poses[k] = o.solved.results[k]->pose;
  }
  figure_io::WriteBvh(dir + "/figure.bvh", figure, poses, rec.rate_hz);
  figure_io::WriteGlb(dir + "/figure.glb", figure, poses, rec.rate_hz, MarkerTracksOf(rec));
  io::WriteC3d(rec, dir + "/markers.c3d");
  WritePictures(dir, o.in, o.solved, figure, o.set, ik_options);
  ik::SaveSubject(o.subject.subject, dir + "/subject.yaml");
}

// The warnings on stderr, the summary table on stdout.
void PrintSummary(const SolveArgs& a, const Outcome& o) {
  const Input& in = o.in;
  const solve::SubjectMeasurement& subject = o.subject;
  for (const std::string& w : o.Warnings()) std::fprintf(stderr, "mocap: warning: %s\n", w.c_str());
  if (!subject.measured) {
    std::fprintf(
        stderr,
        "mocap: warning: the subject is not measured (%s): the reference figure scaled by %.3f, "
        "its marker offsets fitted to the take\n",
        subject.first_failure.c_str(), subject.subject.scale);
  }
  if (!in.fill.never_seen.empty()) {
    std::string names;
    for (const std::string& n : in.fill.never_seen) names += (names.empty() ? "" : ", ") + n;
    std::fprintf(stderr, "mocap: warning: never seen in the take: %s\n", names.c_str());
  }
  std::printf("%-28s %zu frames of %zu markers (%zu in the set) at %.6g Hz\n", "input",
              in.recording.frames.size(), in.recording.labels.size(), o.set.markers.size(),
              in.recording.rate_hz);
  std::printf("%-28s %lld of %lld gaps whole, %lld samples filled, %lld left missing\n", "fill",
              static_cast<long long>(in.fill.filled_gaps), static_cast<long long>(in.fill.gaps),
              static_cast<long long>(in.fill.filled_samples),
              static_cast<long long>(in.fill.left_samples));
  if (subject.measured && subject.attempts == 0) {
    std::printf("%-28s from %s\n", "subject", a.subject_file.c_str());
  } else if (subject.measured) {
    std::printf("%-28s from frames %lld-%lld (scale %.3f, start-pose fit %.1f mm)\n", "subject",
                static_cast<long long>(subject.first_frame),
                static_cast<long long>(subject.first_frame + subject.frames - 1),
                subject.subject.scale, 1000 * subject.subject.tpose_fit_rms_m);
  } else {
    std::printf("%-28s not measured: the reference scaled by %.3f\n", "subject",
                subject.subject.scale);
  }
  const std::vector<double>& r = o.solved.residual_mm;
  std::printf("%-28s %zu frames, residual median %.2f mm, p95 %.2f mm\n", "ik", r.size(),
              Quantile(r, 0.5), Quantile(r, 0.95));
  std::printf("%-28s %.3f ms per frame (%.3f ms the figure)\n", "timing",
              o.total_ms / static_cast<double>(in.recording.frames.size()), o.solved.ms_per_frame);
  std::printf("%-28s %s\n", "output", a.out.c_str());
}

}  // namespace

int Solve(const SolveArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  const MarkerSet set = MarkerSet::Load(a.marker_set);
  const ik::Figure reference = ik::Figure::Reference(set);
  ik::IkOptions ik_options;
  ik_options.refine = a.refine;
  const ik::FigureSolver check(reference,
                               ik_options);  // a set that cannot determine a joint: refused now
  Input in = ReadInput(a.input, a, set);
  std::optional<Input> still;
  if (!a.static_file.empty()) still = ReadInput(a.static_file, a, set);
  const Input& subject_from = still ? *still : in;
  solve::SubjectMeasurement subject;
  if (!a.subject_file.empty()) {
    subject.subject = ik::LoadSubject(a.subject_file, set);
    subject.measured = true;
  } else {
    subject = solve::MeasureSubject(reference, subject_from.recording, subject_from.mapping,
                                    a.still_s, ik_options);
  }
  // The gaps again, each frame also pulled to where the subject's figure, solved on the markers
  // the file holds, puts the marker.
  const solve::FillGuide guide = solve::GuideFromFigure(subject.subject.figure, in.read, in.mapping,
                                                        ik_options, &in.recording);
  Fill(&in, &guide);
  const Solved solved = SolveFrames(in, subject.subject.figure, ik_options);
  if (solved.residual_mm.empty()) {
    throw InputError(a.input + ": no frame places the figure's root (three markers of '" +
                     reference.segments[0].name + "' seen together)");
  }
  const Outcome outcome{
      in,
      still,
      set,
      subject,
      solved,
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count()};
  // Everything is known: the outputs.
  fs::create_directories(a.out);
  WriteOutputs(a.out, outcome, ik_options);
  std::ofstream(a.out + "/solve.json") << SolveJson(a, outcome, ik_options).dump(2) << "\n";
  PrintSummary(a, outcome);
  return 0;
}

}  // namespace mocap::apps
