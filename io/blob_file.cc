#include "io/blob_file.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include "core/error.h"

namespace mocap::io {
namespace {

constexpr char kPacketMagic[4] = {'M', 'B', 'L', 'B'};
constexpr char kFileMagic[8] = {'M', 'O', 'C', 'A', 'P', 'B', 'L', 'B'};
constexpr uint32_t kFileVersion = 1;
// Packet version 2 adds each point's split (two float32), version 3 its intensity (float32);
// older packets (recordings made before) are still read, what they lack zero.
constexpr uint16_t kPacketVersion = 3;
constexpr size_t kHeaderSize = 4 + 2 + 2 + 8 + 8 + 4;
constexpr size_t kPointSizeV1 = 8 + 8 + 4 + 1;
constexpr size_t kPointSizeV2 = kPointSizeV1 + 4 + 4;
constexpr size_t kPointSize = kPointSizeV2 + 4;
constexpr uint32_t kMaxPoints = 1 << 20;  // far beyond any camera's blobs: a bound for bad input
constexpr uint32_t kMaxPacketBytes = kHeaderSize + kMaxPoints * kPointSize;

// Little-endian on every host: bytes are placed one by one.
template <typename T>
void Put(std::vector<uint8_t>* out, T value) {
  uint8_t bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(bytes, bytes + sizeof(T));
  out->insert(out->end(), bytes, bytes + sizeof(T));
}

template <typename T>
T Get(const uint8_t* p) {
  uint8_t bytes[sizeof(T)];
  std::memcpy(bytes, p, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(bytes, bytes + sizeof(T));
  T value;
  std::memcpy(&value, bytes, sizeof(T));
  return value;
}

}  // namespace

std::vector<uint8_t> EncodeBlobPacket(const BlobPacket& packet) {
  std::vector<uint8_t> out;
  out.reserve(kHeaderSize + packet.points.size() * kPointSize);
  out.insert(out.end(), kPacketMagic, kPacketMagic + 4);
  Put<uint16_t>(&out, kPacketVersion);
  Put<uint16_t>(&out, static_cast<uint16_t>(packet.camera));
  Put<int64_t>(&out, packet.frame_id);
  Put<double>(&out, packet.timestamp_s);
  Put<uint32_t>(&out, static_cast<uint32_t>(packet.points.size()));
  for (const recon::ImagePoint& p : packet.points) {
    Put<double>(&out, p.pixel.x());
    Put<double>(&out, p.pixel.y());
    Put<float>(&out, p.roundness);
    out.push_back(p.merged ? 1 : 0);
    Put<float>(&out, p.split_px.x());
    Put<float>(&out, p.split_px.y());
    Put<float>(&out, p.intensity);
  }
  return out;
}

BlobPacket DecodeBlobPacket(const uint8_t* data, size_t size, const std::string& where) {
  if (size < kHeaderSize)
    throw InputError(where + ": blob packet of " + std::to_string(size) +
                     " bytes, shorter than its header");
  if (std::memcmp(data, kPacketMagic, 4) != 0)
    throw InputError(where + ": not a blob packet (no MBLB)");
  const uint16_t version = Get<uint16_t>(data + 4);
  if (version < 1 || version > kPacketVersion) {
    throw InputError(where + ": blob packet version " + std::to_string(version) +
                     ", this reads 1 to 3");
  }
  const size_t point_size = version == 1 ? kPointSizeV1 : version == 2 ? kPointSizeV2 : kPointSize;
  BlobPacket p;
  p.camera = Get<uint16_t>(data + 6);
  p.frame_id = Get<int64_t>(data + 8);
  p.timestamp_s = Get<double>(data + 16);
  const uint32_t n = Get<uint32_t>(data + 24);
  if (!std::isfinite(p.timestamp_s))
    throw InputError(where + ": blob packet timestamp is not finite");
  if (n > kMaxPoints || size != kHeaderSize + static_cast<size_t>(n) * point_size) {
    throw InputError(where + ": blob packet says " + std::to_string(n) + " points but holds " +
                     std::to_string(size) + " bytes");
  }
  p.points.resize(n);
  const uint8_t* q = data + kHeaderSize;
  for (uint32_t i = 0; i < n; ++i, q += point_size) {
    recon::ImagePoint& pt = p.points[i];
    pt.pixel = {Get<double>(q), Get<double>(q + 8)};
    pt.roundness = Get<float>(q + 16);
    if (q[20] > 1)
      throw InputError(where + ": blob " + std::to_string(i) + ": merged flag " +
                       std::to_string(q[20]) + " is not 0 or 1");
    pt.merged = q[20] == 1;
    if (version >= 2) pt.split_px = {Get<float>(q + 21), Get<float>(q + 25)};
    if (version >= 3) pt.intensity = Get<float>(q + 29);
    if (!pt.pixel.allFinite() || !std::isfinite(pt.roundness) || !pt.split_px.allFinite() ||
        !std::isfinite(pt.intensity)) {
      throw InputError(where + ": blob " + std::to_string(i) + " is not finite");
    }
  }
  return p;
}

BlobFileWriter::BlobFileWriter(const std::string& path, int num_cameras)
    : path_(path), num_cameras_(num_cameras) {
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) throw RuntimeFailure(path + ": cannot write the blob file");
  std::vector<uint8_t> header(kFileMagic, kFileMagic + 8);
  Put<uint32_t>(&header, kFileVersion);
  Put<uint32_t>(&header, static_cast<uint32_t>(num_cameras));
  if (std::fwrite(header.data(), 1, header.size(), file_) != header.size())
    throw RuntimeFailure(path + ": write failed");
}

BlobFileWriter::~BlobFileWriter() {
  if (file_) std::fclose(file_);
}

void BlobFileWriter::Write(const recon::ObservationFrame& frame, double timestamp_s) {
  // The set is built whole in memory and written with one call, then flushed: a stop leaves
  // whole sets only (a torn last one is detected by the reader).
  std::vector<uint8_t> record;
  Put<uint32_t>(&record, static_cast<uint32_t>(num_cameras_));
  for (int c = 0; c < num_cameras_; ++c) {
    BlobPacket p;
    p.camera = c;
    p.frame_id = frame.frame_id;
    p.timestamp_s = timestamp_s;
    if (c < static_cast<int>(frame.cameras.size())) p.points = frame.cameras[c];
    const std::vector<uint8_t> bytes = EncodeBlobPacket(p);
    Put<uint32_t>(&record, static_cast<uint32_t>(bytes.size()));
    record.insert(record.end(), bytes.begin(), bytes.end());
  }
  if (std::fwrite(record.data(), 1, record.size(), file_) != record.size() ||
      std::fflush(file_) != 0) {
    throw RuntimeFailure(path_ + ": write failed");
  }
}

void BlobFileWriter::Close() {
  if (file_ && std::fclose(file_) != 0) {
    file_ = nullptr;
    throw RuntimeFailure(path_ + ": write failed");
  }
  file_ = nullptr;
}

BlobFileReader::BlobFileReader(const std::string& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "rb");
  if (!file_) throw InputError(path + ": cannot open the blob file");
  uint8_t header[16];
  if (std::fread(header, 1, 16, file_) != 16 || std::memcmp(header, kFileMagic, 8) != 0) {
    throw InputError(path + ": not a blob file (no MOCAPBLB header)");
  }
  const uint32_t version = Get<uint32_t>(header + 8);
  if (version != kFileVersion)
    throw InputError(path + ": blob file version " + std::to_string(version) + ", this reads 1");
  const uint32_t cameras = Get<uint32_t>(header + 12);
  if (cameras == 0 || cameras > 4096)
    throw InputError(path + ": blob file says " + std::to_string(cameras) + " cameras");
  num_cameras_ = static_cast<int>(cameras);
}

BlobFileReader::~BlobFileReader() {
  if (file_) std::fclose(file_);
}

std::optional<recon::ObservationFrame> BlobFileReader::Next(double* timestamp_s) {
  if (!file_ || !error_.empty()) return std::nullopt;
  const std::string where = path_ + ": set " + std::to_string(sets_);
  uint8_t word[4];
  const size_t got = std::fread(word, 1, 4, file_);
  if (got == 0) return std::nullopt;  // the end
  try {
    if (got != 4) throw InputError(where + ": truncated");
    const uint32_t count = Get<uint32_t>(word);
    if (count != static_cast<uint32_t>(num_cameras_)) {
      throw InputError(where + ": " + std::to_string(count) + " packets, the file has " +
                       std::to_string(num_cameras_) + " cameras");
    }
    recon::ObservationFrame frame;
    frame.cameras.resize(num_cameras_);
    std::vector<uint8_t> bytes;
    for (uint32_t k = 0; k < count; ++k) {
      if (std::fread(word, 1, 4, file_) != 4) throw InputError(where + ": truncated");
      const uint32_t size = Get<uint32_t>(word);
      if (size > kMaxPacketBytes)
        throw InputError(where + ": packet of " + std::to_string(size) + " bytes");
      bytes.resize(size);
      if (std::fread(bytes.data(), 1, size, file_) != size) throw InputError(where + ": truncated");
      BlobPacket p = DecodeBlobPacket(bytes.data(), size, where);
      if (p.camera >= num_cameras_)
        throw InputError(where + ": camera " + std::to_string(p.camera) + " out of range");
      if (k > 0 && p.frame_id != frame.frame_id)
        throw InputError(where + ": packets of different frames");
      frame.frame_id = p.frame_id;
      if (timestamp_s) *timestamp_s = p.timestamp_s;
      frame.cameras[p.camera] = std::move(p.points);
    }
    ++sets_;
    return frame;
  } catch (const InputError& e) {
    error_ = e.what();
    return std::nullopt;
  }
}

}  // namespace mocap::io
