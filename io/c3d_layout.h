#pragma once
// The C3D file layout that the writer (c3d.cc) and the reader (c3d_reader.cc) share.

#include <cstddef>
#include <cstdint>

namespace mocap::io::c3d_layout {

inline constexpr size_t kBlock =
    512;  // a record; the header, parameters and data each start on one
inline constexpr uint8_t kPointFormat = 0x50;  // 'P': frames of 3D points (and analog samples)

}  // namespace mocap::io::c3d_layout
