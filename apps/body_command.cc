#include "apps/body_command.h"

#include <cstdio>

#include "core/error.h"
#include "io/marker_file.h"
#include "io/rigid_body_file.h"
#include "solve/define_body.h"

namespace mocap::apps {

int DefineBody(const BodyArgs& args) {
  std::vector<std::string> warnings;
  const io::MarkerRecording recording =
      io::ReadMarkerFile(args.input, {args.rate_hz, false}, &warnings);
  for (const std::string& w : warnings) std::fprintf(stderr, "mocap: warning: %s\n", w.c_str());
  solve::DefineBodyOptions options;
  options.name = args.name;
  options.labels = args.markers;
  options.diameter_m = args.diameter_mm / 1000;
  options.max_spread_mm = args.max_spread_mm;
  if (!args.pivot_m.empty()) {
    if (args.pivot_m.size() != 3) throw InputError("--pivot-m takes three numbers X,Y,Z (m)");
    options.pivot_world = Eigen::Vector3d(args.pivot_m[0], args.pivot_m[1], args.pivot_m[2]);
  }
  const recon::MeasuredBody measured = solve::DefineBody(recording, args.input, options);
  io::WriteRigidBodies({measured.body}, args.out);
  std::printf(
      "body '%s': %zu markers from %d frames that show them all, %.2f mm RMS about their layout -> "
      "%s\n",
      measured.body.name.c_str(), measured.body.markers.size(), measured.frames, measured.spread_mm,
      args.out.c_str());
  for (size_t i = 0; i < measured.body.markers.size(); ++i) {
    const Eigen::Vector3d& m = measured.body.markers[i];
    std::printf("  M%zu (%s): %8.2f %8.2f %8.2f mm\n", i + 1,
                args.markers.empty() ? recording.labels[i].c_str() : args.markers[i].c_str(),
                1000 * m.x(), 1000 * m.y(), 1000 * m.z());
  }
  return 0;
}

}  // namespace mocap::apps
