#include "figure_io/joints_csv.h"

#include <charconv>
#include <cmath>
#include <sstream>

#include "core/error.h"

namespace mocap::figure_io {

JointsCsvWriter::JointsCsvWriter(const std::string& joints_path, const std::string& centres_path,
                                 const ik::Figure& figure)
    : figure_(figure), joints_(joints_path) {
  if (!joints_) throw RuntimeFailure(joints_path + ": cannot write");
  joints_ << "frame";
  for (const std::string& name : figure.DofNames()) joints_ << "," << name;
  joints_ << ",residual_rms_mm\n";
  if (centres_path.empty()) return;
  centres_.open(centres_path);
  if (!centres_) throw RuntimeFailure(centres_path + ": cannot write");
  centres_ << "frame";
  for (const ik::Segment& seg : figure.segments)
    centres_ << "," << seg.name << "_x," << seg.name << "_y," << seg.name << "_z";
  centres_ << "\n";
}

void JointsCsvWriter::Append(int64_t frame_id, const ik::IkResult& result) {
  // Each row is formed whole and written with one call, then flushed.
  std::ostringstream row;
  row.precision(10);
  row << frame_id;
  for (const double v : result.pose.Dofs(figure_)) row << "," << v;
  row << "," << result.marker_rms_m * 1000 << "\n";
  joints_ << row.str() << std::flush;
  if (!centres_.is_open()) return;
  std::ostringstream c;
  c.precision(10);
  c << frame_id;
  for (const Eigen::Vector3d& p : result.placed.joint_centre)
    c << "," << p.x() << "," << p.y() << "," << p.z();
  c << "\n";
  centres_ << c.str() << std::flush;
}

namespace {

std::vector<std::string> SplitCommas(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream in(line);
  std::string f;
  while (std::getline(in, f, ',')) fields.push_back(f);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

bool ParseNumber(const std::string& field, double* value) {
  const char* end = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(field.data(), end, *value);
  return ec == std::errc() && ptr == end && std::isfinite(*value);
}

}  // namespace

JointCentresTrack ReadJointCentresCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const bool cut_short = !text.empty() && text.back() != '\n';
  std::stringstream lines(text);
  std::string line;
  JointCentresTrack track;
  const auto where = [&path](int n) { return path + ":" + std::to_string(n) + ": "; };
  if (!std::getline(lines, line))
    throw InputError(path + ": empty (expected a header frame,<segment>_x,...)");
  if (!line.empty() && line.back() == '\r') line.pop_back();  // Windows line ends, as every row
  const std::vector<std::string> header = SplitCommas(line);
  if (header.empty() || header[0] != "frame" || (header.size() - 1) % 3 != 0) {
    throw InputError(where(1) + "expected a header frame,<segment>_x,<segment>_y,<segment>_z,...");
  }
  for (size_t i = 1; i < header.size(); i += 3) {
    const std::string name = header[i].size() > 2 ? header[i].substr(0, header[i].size() - 2) : "";
    if (name.empty() || header[i] != name + "_x" || header[i + 1] != name + "_y" ||
        header[i + 2] != name + "_z") {
      throw InputError(where(1) + "column " + std::to_string(i + 1) + " ('" + header[i] +
                       "') does not start a segment's _x,_y,_z");
    }
    track.segments.push_back(name);
  }
  int number = 1;
  while (std::getline(lines, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string> fields = SplitCommas(line);
    const bool last = lines.peek() == std::char_traits<char>::eof();
    if (fields.size() != header.size()) {
      if (last && cut_short) break;
      throw InputError(where(number) + std::to_string(fields.size()) + " columns, the header has " +
                       std::to_string(header.size()));
    }
    double frame = 0;
    if (!ParseNumber(fields[0], &frame) || frame != std::floor(frame))
      throw InputError(where(number) + "frame '" + fields[0] + "' is not an integer");
    if (!track.frames.empty() && static_cast<int64_t>(frame) <= track.frames.back()) {
      throw InputError(where(number) + "frame " + fields[0] + " does not come after frame " +
                       std::to_string(track.frames.back()));
    }
    std::vector<Eigen::Vector3d> centres(track.segments.size());
    for (size_t s = 0; s < centres.size(); ++s) {
      for (int axis = 0; axis < 3; ++axis) {
        const std::string& f = fields[1 + 3 * s + axis];
        if (!ParseNumber(f, &centres[s][axis])) {
          if (last && cut_short) return track;
          throw InputError(where(number) + header[1 + 3 * s + axis] + " '" + f +
                           "' is not a finite number");
        }
      }
    }
    track.frames.push_back(static_cast<int64_t>(frame));
    track.centres.push_back(std::move(centres));
  }
  return track;
}

}  // namespace mocap::figure_io
