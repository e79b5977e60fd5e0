// Writes the fuzzers' seed corpus: a few small valid files of each kind and some broken ones.
//   build-fuzz/make_seeds io/fuzz/corpus
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "io/c3d.h"
#include "io/markers_csv.h"
#include "io/trc.h"

namespace {

using namespace mocap::io;

MarkerRecording Small(int frames, int markers, int label_chars) {
  MarkerRecording rec;
  rec.rate_hz = 262;
  rec.first_frame = 4;
  for (int m = 0; m < markers; ++m) {
    std::string label = "M" + std::to_string(m);
    while (static_cast<int>(label.size()) < label_chars) label += "_";
    rec.labels.push_back(label);
  }
  for (int f = 0; f < frames; ++f) {
    MarkerRecordingFrame frame;
    for (int m = 0; m < markers; ++m) {
      MarkerSample s;
      const int kind = (f + 2 * m) % 5;
      s.state = kind == 0   ? MarkerSampleState::kMissing
                : kind == 1 ? MarkerSampleState::kFilled
                            : MarkerSampleState::kMeasured;
      if (s.state != MarkerSampleState::kMissing)
        s.position_m = Eigen::Vector3d(0.1 * m - 0.5, 0.01 * f, 1.0 + 0.001 * m);
      if (s.state == MarkerSampleState::kMeasured) {
        s.residual_mm = 0.2 + 0.1 * m;
        s.cameras = {0, 2, 3 + m % 4};
        s.camera_count = 3;
      }
      frame.markers.push_back(s);
    }
    rec.frames.push_back(frame);
  }
  return rec;
}

void Write(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string Read(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: make_seeds CORPUS_DIR\n";
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  for (const char* sub : {"c3d", "trc", "markers_csv"})
    std::filesystem::create_directories(dir / sub);

  const MarkerRecording small = Small(5, 3, 12);
  const std::string c3d = EncodeC3d(small);
  Write(dir / "c3d/small.c3d", c3d);
  C3dWriteOptions o;
  o.integer_storage = true;
  o.processor = C3dProcessor::kDec;
  Write(dir / "c3d/integer_dec.c3d", EncodeC3d(Small(4, 2, 4), o));
  o = {};
  o.processor = C3dProcessor::kMips;
  Write(dir / "c3d/mips.c3d", EncodeC3d(Small(3, 2, 3), o));
  Write(dir / "c3d/labels2.c3d", EncodeC3d(Small(1, 260, 1)));
  Write(dir / "c3d/empty.c3d", EncodeC3d(Small(0, 0, 1)));
  Write(dir / "c3d/broken_cut.c3d", c3d.substr(0, 700));
  std::string bad = c3d;
  bad[512 + 3] = 99;
  Write(dir / "c3d/broken_processor.c3d", bad);

  WriteTrc(small, (dir / "trc/small_yup.trc").string());
  TrcOptions t;
  t.axes = TrcAxes::kZUp;
  t.decimals = 2;
  WriteTrc(Small(3, 2, 2), (dir / "trc/zup.trc").string(), t);
  std::string trc = Read(dir / "trc/zup.trc");
  Write(dir / "trc/units_m_nan.trc", [&] {
    std::string s = trc;
    s.replace(s.find("\tmm\t"), 4, "\tm\t");
    const size_t row = s.rfind('\n', s.size() - 2);
    return s.substr(0, row + 1) + "7\t0.02\tNaN\tNaN\tNaN\t0.1\t0.2\t0.3\t\n";
  }());
  Write(dir / "trc/broken_cut.trc", trc.substr(0, trc.size() - 9));

  WriteMarkersCsv(small, (dir / "markers_csv/with_ids.csv").string(), true);
  WriteMarkersCsv(Small(3, 2, 2), (dir / "markers_csv/count_only.csv").string(), false);
  const std::string csv = Read(dir / "markers_csv/with_ids.csv");
  Write(dir / "markers_csv/last_frame_short.csv",
        csv.substr(0, csv.rfind('\n', csv.size() - 2) + 1));
  Write(dir / "markers_csv/broken_state.csv",
        "frame,marker,x_m,y_m,z_m,state,residual_mm,cameras\n0,A,1,2,3,seen,0,0\n");
  return 0;
}
