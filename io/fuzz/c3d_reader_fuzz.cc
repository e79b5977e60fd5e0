// libFuzzer target: ParseC3d on arbitrary bytes must return or throw InputError, never crash,
// hang or read outside the buffer (built with ASan + UBSan by scripts/fuzz-readers.sh). What
// it reads is written again and read back, which exercises the writer on odd recordings.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/error.h"
#include "io/c3d.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  mocap::io::MarkerRecording rec;
  try {
    rec = mocap::io::ParseC3d(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.c3d");
  } catch (const mocap::InputError&) {
    return 0;
  }
  MOCAP_CHECK(rec.Validate().empty());
  try {
    const std::string bytes = mocap::io::EncodeC3d(rec);  // InputError: not storable (e.g. odd labels)
    const mocap::io::MarkerRecording again = mocap::io::ParseC3d(bytes, "fuzz-again.c3d");
    MOCAP_CHECK(again.labels == rec.labels && again.frames.size() == rec.frames.size());
  } catch (const mocap::InputError&) {
  }
  return 0;
}
