// libFuzzer target: ParseMarkersCsv on arbitrary text must return or throw InputError, never
// crash; what it reads is a consistent recording.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/error.h"
#include "io/markers_csv.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const mocap::io::MarkerRecording rec = mocap::io::ParseMarkersCsv(
        std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.csv", 262);
    MOCAP_CHECK(rec.Validate().empty());
  } catch (const mocap::InputError&) {
  }
  return 0;
}
