#include "capture/frame_file.h"

#include <cstring>

#include "core/error.h"

namespace mocap::capture {
namespace {

constexpr char kMagic[8] = {'M', 'O', 'C', 'A', 'P', 'F', 'R', 'M'};
constexpr uint32_t kVersion = 1;

template <typename T>
void Put(std::string* buf, T v) {
  buf->append(reinterpret_cast<const char*>(&v), sizeof(T));
}

template <typename T>
bool Get(std::FILE* f, T* v) {
  return std::fread(v, sizeof(T), 1, f) == 1;
}

}  // namespace

FrameFileWriter::FrameFileWriter(const std::string& path,
                                 const std::vector<std::pair<int, int>>& camera_sizes)
    : path_(path), sizes_(camera_sizes) {
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) throw InputError(path + ": cannot create file: " + std::strerror(errno));
  std::string header(kMagic, sizeof(kMagic));
  Put<uint32_t>(&header, kVersion);
  Put<uint32_t>(&header, static_cast<uint32_t>(sizes_.size()));
  for (const auto& [w, h] : sizes_) {
    Put<uint32_t>(&header, static_cast<uint32_t>(w));
    Put<uint32_t>(&header, static_cast<uint32_t>(h));
  }
  if (std::fwrite(header.data(), 1, header.size(), file_) != header.size() ||
      std::fflush(file_) != 0) {
    throw RuntimeFailure(path + ": write failed");
  }
}

FrameFileWriter::~FrameFileWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

void FrameFileWriter::Write(const FrameSet& set) {
  std::string rec;
  Put<int64_t>(&rec, set.frame_id);
  Put<double>(&rec, set.timestamp_s);
  Put<uint32_t>(&rec, static_cast<uint32_t>(set.frames.size()));
  for (const Frame& f : set.frames) {
    MOCAP_CHECK(f.camera >= 0 && f.camera < static_cast<int>(sizes_.size()));
    MOCAP_CHECK(f.image.width == sizes_[f.camera].first &&
                f.image.height == sizes_[f.camera].second);
    Put<uint32_t>(&rec, static_cast<uint32_t>(f.camera));
    Put<int64_t>(&rec, f.frame_id);
    Put<double>(&rec, f.timestamp_s);
    rec.append(reinterpret_cast<const char*>(f.image.pixels.data()), f.image.pixels.size());
  }
  if (std::fwrite(rec.data(), 1, rec.size(), file_) != rec.size() || std::fflush(file_) != 0) {
    throw RuntimeFailure(path_ + ": write failed (disk full?)");
  }
}

FileSource::FileSource(const std::string& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "rb");
  if (file_ == nullptr) throw InputError(path + ": cannot open file: " + std::strerror(errno));
  char magic[8];
  uint32_t version = 0, n = 0;
  if (std::fread(magic, 1, 8, file_) != 8 || std::memcmp(magic, kMagic, 8) != 0) {
    throw InputError(path + ": not a mocap frame file (bad magic)");
  }
  if (!Get(file_, &version) || version != kVersion) {
    throw InputError(path + ": unsupported frame file version " + std::to_string(version));
  }
  if (!Get(file_, &n) || n == 0 || n > 256) throw InputError(path + ": bad camera count");
  for (uint32_t i = 0; i < n; ++i) {
    uint32_t w = 0, h = 0;
    if (!Get(file_, &w) || !Get(file_, &h) || w == 0 || h == 0 || w > 16384 || h > 16384) {
      throw InputError(path + ": bad image size of camera " + std::to_string(i));
    }
    sizes_.emplace_back(static_cast<int>(w), static_cast<int>(h));
  }
}

FileSource::~FileSource() {
  if (file_ != nullptr) std::fclose(file_);
}

std::optional<FrameSet> FileSource::Next() {
  if (!error_.empty()) return std::nullopt;
  FrameSet set;
  uint32_t count = 0;
  if (!Get(file_, &set.frame_id)) return std::nullopt;  // clean end
  const std::string where = path_ + ": frame set " + std::to_string(sets_read_);
  if (!Get(file_, &set.timestamp_s) || !Get(file_, &count)) {
    error_ = where + ": truncated record header";
    return std::nullopt;
  }
  if (count > sizes_.size()) {
    error_ = where + ": " + std::to_string(count) + " frames for " + std::to_string(sizes_.size()) +
             " cameras";
    return std::nullopt;
  }
  for (uint32_t i = 0; i < count; ++i) {
    Frame f;
    uint32_t cam = 0;
    if (!Get(file_, &cam) || cam >= sizes_.size() || !Get(file_, &f.frame_id) ||
        !Get(file_, &f.timestamp_s)) {
      error_ = where + ": truncated or corrupt frame " + std::to_string(i);
      return std::nullopt;
    }
    f.camera = static_cast<int>(cam);
    f.image = Image(sizes_[cam].first, sizes_[cam].second);
    if (std::fread(f.image.pixels.data(), 1, f.image.pixels.size(), file_) !=
        f.image.pixels.size()) {
      error_ = where + ": truncated image of camera " + std::to_string(cam);
      return std::nullopt;
    }
    set.frames.push_back(std::move(f));
  }
  ++sets_read_;
  return set;
}

}  // namespace mocap::capture
