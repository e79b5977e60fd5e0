// libFuzzer target: ParseTrc on arbitrary text must return or throw InputError, never crash.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/error.h"
#include "io/trc.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  for (mocap::io::TrcAxes axes : {mocap::io::TrcAxes::kYUp, mocap::io::TrcAxes::kZUp}) {
    mocap::io::TrcOptions options;
    options.axes = axes;
    try {
      const mocap::io::MarkerRecording rec = mocap::io::ParseTrc(text, "fuzz.trc", options);
      MOCAP_CHECK(rec.Validate().empty());
      mocap::io::FormatTrc(rec, "fuzz.trc", options);
    } catch (const mocap::InputError&) {
    }
  }
  return 0;
}
