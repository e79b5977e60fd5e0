// C3D files other systems wrote (io/testdata/c3d-samples: files of the format's public sample
// collection, and MANIFEST.tsv: what an independent reader gives for them): every one read, or
// refused with a clear message where it holds no marker data; the values the manifest gives;
// the byte orders of one trial alike; and every sample written again by our writer and read
// back to the same labels and values.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "io/c3d.h"
#include "io/marker_file.h"

namespace mocap::io {
namespace {

std::string SamplesDir() {
  const char* root = std::getenv("MOCAP_ROOT");
  return std::string(root ? root : ".") + "/io/testdata/c3d-samples";
}

std::vector<std::string> SplitOn(const std::string& text, char separator) {
  std::vector<std::string> out;
  std::stringstream s(text);
  std::string field;
  while (std::getline(s, field, separator)) out.push_back(field);
  if (!text.empty() && text.back() == separator) out.push_back("");
  return out;
}

struct ManifestRow {
  std::string file, frames, points, rate, units, first_points, same_trial_as, note;
};

std::vector<ManifestRow> ReadManifest() {
  std::ifstream in(SamplesDir() + "/MANIFEST.tsv");
  EXPECT_TRUE(in) << SamplesDir() << "/MANIFEST.tsv";
  std::vector<ManifestRow> rows;
  std::string line;
  std::getline(in, line);  // the header
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<std::string> f = SplitOn(line, '\t');
    f.resize(8);
    rows.push_back({f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7]});
  }
  return rows;
}

// The file's unit in mm, as the manifest names it (none given: mm).
double UnitMm(const std::string& units) { return units == "cm" ? 10 : units == "m" ? 1000 : 1; }

// "3:-1392.188,-15.348,597.748 7:..." -> index -> point in the file's units.
std::map<int, Eigen::Vector3d> ParsePoints(const std::string& text) {
  std::map<int, Eigen::Vector3d> out;
  for (const std::string& item : SplitOn(text, ' ')) {
    if (item.empty()) continue;
    const size_t colon = item.find(':');
    const std::vector<std::string> xyz = SplitOn(item.substr(colon + 1), ',');
    out[std::stoi(item.substr(0, colon))] =
        Eigen::Vector3d(std::stod(xyz[0]), std::stod(xyz[1]), std::stod(xyz[2]));
  }
  return out;
}

// The first `count` points of frame 0 that are not gaps: index -> position in `unit_mm`.
std::map<int, Eigen::Vector3d> FirstValid(const MarkerRecording& rec, size_t count,
                                          double unit_mm) {
  std::map<int, Eigen::Vector3d> out;
  if (rec.frames.empty()) return out;
  const std::vector<MarkerSample>& frame0 = rec.frames[0].markers;
  for (size_t m = 0; m < frame0.size() && out.size() < count; ++m) {
    if (frame0[m].state != MarkerSampleState::kMissing)
      out[static_cast<int>(m)] = frame0[m].position_m * 1000 / unit_mm;
  }
  return out;
}

// Where the independent reader reads a file (its frames given), ours agrees with it to 0.01 in
// the file's units.
TEST(C3dSamples, ReadAsTheIndependentReaderReadsThem) {
  int compared = 0;
  for (const ManifestRow& row : ReadManifest()) {
    if (row.frames == "-" || row.frames == "0") continue;
    SCOPED_TRACE(row.file);
    std::vector<std::string> warnings;
    const MarkerRecording rec = ReadMarkerFile(SamplesDir() + "/" + row.file, {}, &warnings);
    EXPECT_EQ(rec.frames.size(), std::stoul(row.frames));
    EXPECT_EQ(rec.labels.size(), std::stoul(row.points));
    EXPECT_DOUBLE_EQ(rec.rate_hz, std::stod(row.rate));
    EXPECT_TRUE(rec.Validate().empty()) << rec.Validate();
    const std::map<int, Eigen::Vector3d> expected = ParsePoints(row.first_points);
    const std::map<int, Eigen::Vector3d> got = FirstValid(rec, expected.size(), UnitMm(row.units));
    ASSERT_EQ(got.size(), expected.size());
    for (const auto& [index, point] : expected) {
      ASSERT_TRUE(got.count(index)) << "point " << index << " is a gap in frame 0";
      EXPECT_LT((got.at(index) - point).cwiseAbs().maxCoeff(), 0.01) << "point " << index;
    }
    ++compared;
  }
  EXPECT_GE(compared, 10);
}

// The same trial written by PC, DEC and SGI (MIPS) machines, in floats and in integers: the
// same values (integers to a step of their scale).
TEST(C3dSamples, EveryByteOrderOfOneTrialGivesTheSameValues) {
  int pairs = 0;
  for (const ManifestRow& row : ReadManifest()) {
    if (row.same_trial_as.empty()) continue;
    SCOPED_TRACE(row.file + " against " + row.same_trial_as);
    const MarkerRecording a = ReadMarkerFile(SamplesDir() + "/" + row.file);
    const MarkerRecording b = ReadMarkerFile(SamplesDir() + "/" + row.same_trial_as);
    ASSERT_EQ(a.labels, b.labels);
    ASSERT_EQ(a.frames.size(), b.frames.size());
    EXPECT_DOUBLE_EQ(a.rate_hz, b.rate_hz);
    // Integer files hold their values in steps of POINT:SCALE, and two writers may round a
    // value to neighbouring steps: the step is the smallest difference between two of a file's
    // values.
    double worst_m = 0, step_m = 1;
    size_t values = 0, same = 0;
    for (size_t f = 0; f < a.frames.size(); ++f) {
      for (size_t m = 0; m < a.labels.size(); ++m) {
        const MarkerSample &sa = a.frames[f].markers[m], &sb = b.frames[f].markers[m];
        ASSERT_EQ(sa.state == MarkerSampleState::kMissing, sb.state == MarkerSampleState::kMissing)
            << f << " " << m;
        if (sa.state == MarkerSampleState::kMissing) continue;
        const double d = (sa.position_m - sb.position_m).cwiseAbs().maxCoeff();
        worst_m = std::max(worst_m, d);
        ++values;
        same += d < 1e-5;
        if (f > 0 && a.frames[f - 1].markers[m].state != MarkerSampleState::kMissing) {
          const double moved =
              std::abs(sa.position_m.x() - a.frames[f - 1].markers[m].position_m.x());
          if (moved > 1e-7) step_m = std::min(step_m, moved);
        }
      }
    }
    EXPECT_GT(values, 0u);
    EXPECT_GE(static_cast<double>(same), 0.95 * static_cast<double>(values));
    EXPECT_LT(worst_m, std::max(1e-5, step_m * 1.01)) << "step " << step_m * 1000 << " mm";
    ++pairs;
  }
  EXPECT_GE(pairs, 3);
}

// The files the independent reader cannot read, or reads as empty: ours reads what they hold,
// each bend named, and refuses the one with no points at all.
TEST(C3dSamples, FilesTheIndependentReaderRefusesAreReadOrRefusedClearly) {
  const std::string dir = SamplesDir() + "/";
  std::vector<std::string> warnings;
  // A header and an empty parameter block: no marker data.
  try {
    ReadMarkerFile(dir + "example_simple.c3d");
    ADD_FAILURE() << "example_simple.c3d read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("holds no 3D points"), std::string::npos) << e.what();
  }
  // No parameters at all (the independent reader: 0 frames): the header's numbers, which the
  // file's length bears out to the byte (two header blocks, then every frame's points).
  const MarkerRecording phasespace =
      ReadMarkerFile(dir + "sample20_phasespace_sample.c3d", {}, &warnings);
  EXPECT_EQ(std::filesystem::file_size(dir + "sample20_phasespace_sample.c3d"),
            1024 + phasespace.frames.size() * phasespace.labels.size() * 16);
  EXPECT_GT(phasespace.frames.size(), 0u);
  EXPECT_FALSE(warnings.empty());
  // Records pointing past the block count, DATA_START 0, data one frame short.
  warnings.clear();
  const MarkerRecording dance = ReadMarkerFile(dir + "sample13_Dance.c3d", {}, &warnings);
  EXPECT_EQ(dance.frames.size(), 499u);
  EXPECT_EQ(warnings.size(), 3u);
  // A parameter section that runs into the data (the independent reader hangs).
  warnings.clear();
  const MarkerRecording bad_section =
      ReadMarkerFile(dir + "sample18_bad_parameter_section.c3d", {}, &warnings);
  EXPECT_GT(bad_section.frames.size(), 0u);
  EXPECT_FALSE(warnings.empty());
  // Each of them refused, reading strictly.
  for (const char* f : {"sample20_phasespace_sample.c3d", "sample13_Dance.c3d",
                        "sample18_bad_parameter_section.c3d", "sample02_sgi_int.c3d",
                        "sample06_MACsample.c3d", "sample30_admarche2.c3d"}) {
    EXPECT_THROW(ReadMarkerFile(dir + f, {.strict = true}), InputError) << f;
  }
  // The MIPS file with labels given twice.
  const MarkerRecording mac = ReadMarkerFile(dir + "sample06_MACsample.c3d");
  EXPECT_GT(mac.frames.size(), 0u);
  EXPECT_TRUE(mac.Validate().empty()) << mac.Validate();
}

// Every sample we read, written by our writer and read back: the same labels, states and
// positions (floats of mm: to a millionth of a metre).
TEST(C3dSamples, EverySampleWrittenAgainReadsBackTheSame) {
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(SamplesDir())) {
    const std::string path = entry.path().string();
    if (!IsMarkerFile(path) || path.ends_with(".tsv")) continue;
    MarkerRecording in;
    try {
      in = ReadMarkerFile(path);
    } catch (const InputError&) {
      continue;  // the one with no points (the test above)
    }
    SCOPED_TRACE(path);
    const MarkerRecording back = ParseC3d(EncodeC3d(in), "again.c3d", {.strict = true});
    ASSERT_EQ(back.labels, in.labels);
    ASSERT_EQ(back.frames.size(), in.frames.size());
    EXPECT_DOUBLE_EQ(back.rate_hz, static_cast<float>(in.rate_hz));
    for (size_t f = 0; f < in.frames.size(); ++f) {
      for (size_t m = 0; m < in.labels.size(); ++m) {
        const MarkerSample &a = in.frames[f].markers[m], &b = back.frames[f].markers[m];
        ASSERT_EQ(a.state == MarkerSampleState::kMissing, b.state == MarkerSampleState::kMissing)
            << f << " " << m;
        if (a.state != MarkerSampleState::kMissing) {
          ASSERT_LT((a.position_m - b.position_m).cwiseAbs().maxCoeff(),
                    1e-6 + 1e-7 * a.position_m.norm())
              << f << " " << m;
        }
      }
    }
    ++files;
  }
  EXPECT_EQ(files, 16);
}

}  // namespace
}  // namespace mocap::io
