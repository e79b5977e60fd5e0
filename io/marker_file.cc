#include "io/marker_file.h"

#include <algorithm>
#include <cctype>

#include "core/error.h"
#include "io/c3d.h"
#include "io/markers_csv.h"
#include "io/trc.h"

namespace mocap::io {
namespace {

// The extension in lower case, with its dot ("" when none).
std::string Extension(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext;
}

}  // namespace

bool IsMarkerFile(const std::string& path) {
  const std::string ext = Extension(path);
  return ext == ".c3d" || ext == ".trc" || ext == ".csv";
}

MarkerRecording ReadMarkerFile(const std::string& path, const MarkerFileOptions& options,
                               std::vector<std::string>* warnings) {
  const std::string ext = Extension(path);
  if (ext == ".c3d") return ReadC3d(path, {options.strict}, warnings);
  if (ext == ".trc") return ReadTrc(path);
  if (ext == ".csv") {
    if (!(options.rate_hz > 0))
      throw InputError(path + ": a markers.csv holds no frame rate: give --rate HZ");
    return ReadMarkersCsv(path, options.rate_hz);
  }
  throw InputError(path +
                   ": expected a .c3d, a .trc or a markers .csv (by its extension, in any case)");
}

}  // namespace mocap::io
