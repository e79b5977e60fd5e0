// libFuzzer target: ParseC3d on arbitrary bytes must return or throw InputError, never crash,
// hang or read outside the buffer (built with ASan + UBSan by scripts/fuzz-readers.sh). What
// it reads is written again and read back, which exercises the writer on odd recordings.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.h"
#include "io/c3d.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  mocap::io::MarkerRecording rec;
  const std::string_view bytes_in(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> warnings;
  try {
    rec = mocap::io::ParseC3d(bytes_in, "fuzz.c3d", {}, &warnings);
  } catch (const mocap::InputError&) {
    return 0;
  }
  // Reading strictly: the same recording when nothing was bent, else an InputError.
  try {
    const mocap::io::MarkerRecording strict =
        mocap::io::ParseC3d(bytes_in, "fuzz.c3d", {.strict = true});
    MOCAP_CHECK(warnings.empty() && strict == rec);
  } catch (const mocap::InputError&) {
    MOCAP_CHECK(!warnings.empty());
  }
  MOCAP_CHECK(rec.Validate().empty());
  try {
    const std::string bytes =
        mocap::io::EncodeC3d(rec);  // InputError: not storable (e.g. odd labels)
    const mocap::io::MarkerRecording again = mocap::io::ParseC3d(bytes, "fuzz-again.c3d");
    MOCAP_CHECK(again.labels == rec.labels && again.frames.size() == rec.frames.size());
  } catch (const mocap::InputError&) {
  }
  return 0;
}
