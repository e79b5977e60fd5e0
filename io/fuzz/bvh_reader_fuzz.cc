// libFuzzer target: ParseBvh (sim/bvh.h, the reader of BVH motions, and of our figure.bvh) on
// arbitrary text must return or throw InputError, never crash; what it reads must format again.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/error.h"
#include "sim/bvh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const mocap::sim::BvhClip clip = mocap::sim::ParseBvh(text, "fuzz.bvh");
    mocap::sim::FormatBvh(clip);
  } catch (const mocap::InputError&) {
  }
  return 0;
}
