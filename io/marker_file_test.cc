// Any marker file by its extension: every case of .c3d, .trc and .csv is one, nothing else is;
// each is read as its own reader reads it (options and warnings passed on); a markers.csv
// without a rate and an unknown extension are InputErrors naming the file.

#include "io/marker_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"
#include "io/c3d.h"
#include "io/markers_csv.h"
#include "io/test_recordings.h"
#include "io/trc.h"

namespace mocap::io {
namespace {

// `ext` with each letter's case drawn at random.
std::string MarkerFileAnyCase(const std::string& ext, std::mt19937_64* rng) {
  std::string out = ext;
  for (char& c : out) {
    if (std::bernoulli_distribution(0.5)(*rng))
      c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  }
  return out;
}

// The InputError's message ("" when none is thrown).
std::string MarkerFileError(const std::string& path, const MarkerFileOptions& options = {}) {
  try {
    ReadMarkerFile(path, options);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(MarkerFile, EveryCaseOfTheThreeExtensionsIsAMarkerFileAndNothingElse) {
  std::mt19937_64 rng(51);
  for (int i = 0; i < 200; ++i) {
    for (const std::string ext : {".c3d", ".trc", ".csv"}) {
      const std::string name = "take_" + std::to_string(i) + MarkerFileAnyCase(ext, &rng);
      EXPECT_TRUE(IsMarkerFile(name)) << name;
      EXPECT_TRUE(IsMarkerFile("/data/some.folder/" + name)) << name;
      // The extension must end the name.
      EXPECT_FALSE(IsMarkerFile(name + ".bak")) << name;
      EXPECT_FALSE(IsMarkerFile(name + "x")) << name;
      // A dot in a folder's name is not the file's extension.
      EXPECT_FALSE(IsMarkerFile("/data/take" + MarkerFileAnyCase(ext, &rng) + "/markers")) << name;
    }
  }
  for (const std::string other :
       {"", "c3d", "take", "take.", "take.txt", "take.json", "take.c3", "take.tr", ".cs"}) {
    EXPECT_FALSE(IsMarkerFile(other)) << other;
  }
}

class MarkerFileRead : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::path(testing::TempDir()) /
           ("marker_file_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::filesystem::path dir_;
};

TEST_F(MarkerFileRead, EachKindIsReadAsItsOwnReaderReadsIt) {
  const MarkerRecording rec = MakeRecording(40, 5, 52);
  const std::string c3d = Path("take.C3D"), trc = Path("take.Trc"), csv = Path("take.CSV");
  WriteC3d(rec, c3d);
  WriteTrc(rec, trc);
  WriteMarkersCsv(rec, csv);
  EXPECT_EQ(ReadMarkerFile(c3d), ReadC3d(c3d));
  EXPECT_EQ(ReadMarkerFile(trc), ReadTrc(trc));
  const MarkerRecording from_csv = ReadMarkerFile(csv, {.rate_hz = rec.rate_hz});
  EXPECT_EQ(from_csv, ReadMarkersCsv(csv, rec.rate_hz));
  // And each gives back what was written (to the file's precision).
  for (const MarkerRecording& back : {ReadMarkerFile(c3d), ReadMarkerFile(trc), from_csv}) {
    ASSERT_EQ(back.labels, rec.labels);
    ASSERT_EQ(back.frames.size(), rec.frames.size());
    EXPECT_DOUBLE_EQ(back.rate_hz, rec.rate_hz);
    EXPECT_EQ(back.first_frame, rec.first_frame);
    for (size_t f = 0; f < rec.frames.size(); ++f) {
      for (size_t m = 0; m < rec.labels.size(); ++m) {
        const MarkerSample& s = rec.frames[f].markers[m];
        const MarkerSample& b = back.frames[f].markers[m];
        ASSERT_EQ(b.state == MarkerSampleState::kMissing, s.state == MarkerSampleState::kMissing)
            << f << " " << m;
        if (s.state != MarkerSampleState::kMissing) {
          ASSERT_LT((b.position_m - s.position_m).norm(), 1e-5) << f << " " << m;
        }
      }
    }
  }
}

TEST_F(MarkerFileRead, StrictAndWarningsReachTheC3dReader) {
  const MarkerRecording rec = MakeRecording(20, 3, 53);
  const std::string bytes = EncodeC3d(rec);
  // Cut in the middle of the last frame (float storage: 16 bytes a marker).
  const size_t data_start =
      (static_cast<uint8_t>(bytes[16]) | static_cast<uint8_t>(bytes[17]) << 8) - 1;
  const size_t data_end = data_start * 512 + rec.frames.size() * rec.labels.size() * 16;
  ASSERT_LE(data_end, bytes.size());
  const std::string cut = Path("cut.c3d");
  WriteBytes(cut, bytes.substr(0, data_end - 8));
  std::vector<std::string> warnings;
  const MarkerRecording read = ReadMarkerFile(cut, {}, &warnings);
  EXPECT_EQ(read.frames.size(), rec.frames.size() - 1);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find(cut), std::string::npos) << warnings[0];
  EXPECT_NO_THROW(ReadMarkerFile(cut));  // no place for warnings: read all the same
  const std::string strict = MarkerFileError(cut, {.strict = true});
  EXPECT_NE(strict.find(cut + ": byte "), std::string::npos) << strict;
}

TEST_F(MarkerFileRead, MarkersCsvWithoutARateNamesTheFileAndTheFlag) {
  const std::string csv = Path("markers.csv");
  WriteMarkersCsv(MakeRecording(5, 2, 54), csv);
  for (const double rate : {0.0, -120.0, std::nan("")}) {
    const std::string message = MarkerFileError(csv, {.rate_hz = rate});
    EXPECT_EQ(message, csv + ": a markers.csv holds no frame rate: give --rate HZ") << rate;
  }
}

TEST_F(MarkerFileRead, AnotherExtensionNamesTheFileAndWhatIsTaken) {
  for (const std::string name : {"take.txt", "take", "take.c3d.gz", "markers.csv.bak"}) {
    const std::string path = Path(name);
    WriteBytes(path, "frame,marker\n");
    EXPECT_EQ(MarkerFileError(path),
              path + ": expected a .c3d, a .trc or a markers .csv (by its extension, in any case)")
        << name;
  }
}

TEST_F(MarkerFileRead, BadContentIsTheReadersErrorNamingTheFile) {
  for (const std::string name : {"bad.c3d", "bad.trc", "bad.csv"}) {
    const std::string path = Path(name);
    WriteBytes(path, "not a marker file\n");
    const std::string message = MarkerFileError(path, {.rate_hz = 100});
    EXPECT_NE(message.find(path), std::string::npos) << name << ": " << message;
  }
  // No file at all.
  EXPECT_NE(MarkerFileError(Path("absent.trc")).find(Path("absent.trc")), std::string::npos);
}

}  // namespace
}  // namespace mocap::io
