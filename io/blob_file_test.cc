#include "io/blob_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "core/error.h"

namespace mocap::io {
namespace {

recon::ObservationFrame RandomFrame(int64_t id, int cameras, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> px(0, 512);
  recon::ObservationFrame f;
  f.frame_id = id;
  f.cameras.resize(cameras);
  for (int c = 0; c < cameras; ++c) {
    for (int k = 0; k < static_cast<int>((*rng)() % 30); ++k) {
      recon::ImagePoint p;
      p.pixel = {px(*rng), px(*rng)};
      p.merged = (*rng)() % 7 == 0;
      p.roundness = static_cast<float>(px(*rng) / 512);
      if (p.merged)
        p.split_px = {static_cast<float>(px(*rng) / 100 - 2.5),
                      static_cast<float>(px(*rng) / 100 - 2.5)};
      p.intensity = static_cast<float>(px(*rng) * 10);
      f.cameras[c].push_back(p);
    }
  }
  return f;
}

void ExpectSame(const recon::ObservationFrame& a, const recon::ObservationFrame& b) {
  ASSERT_EQ(a.frame_id, b.frame_id);
  ASSERT_EQ(a.cameras.size(), b.cameras.size());
  for (size_t c = 0; c < a.cameras.size(); ++c) {
    ASSERT_EQ(a.cameras[c].size(), b.cameras[c].size());
    for (size_t k = 0; k < a.cameras[c].size(); ++k) {
      EXPECT_EQ(a.cameras[c][k].pixel, b.cameras[c][k].pixel);  // bit for bit
      EXPECT_EQ(a.cameras[c][k].roundness, b.cameras[c][k].roundness);
      EXPECT_EQ(a.cameras[c][k].merged, b.cameras[c][k].merged);
      EXPECT_EQ(a.cameras[c][k].split_px, b.cameras[c][k].split_px);
      EXPECT_EQ(a.cameras[c][k].intensity, b.cameras[c][k].intensity);
    }
  }
}

TEST(BlobFile, WriteThenReadGivesBackEveryBit) {
  std::mt19937_64 rng(3);
  const std::string path = testing::TempDir() + "/blobs.bin";
  std::vector<recon::ObservationFrame> frames;
  {
    BlobFileWriter w(path, 6);
    for (int i = 0; i < 200; ++i) {
      frames.push_back(RandomFrame(1000 + i, 6, &rng));
      w.Write(frames.back(), (1000 + i) / 262.0);
    }
    w.Close();
  }
  BlobFileReader r(path);
  EXPECT_EQ(r.num_cameras(), 6);
  for (const recon::ObservationFrame& f : frames) {
    double t = 0;
    const auto back = r.Next(&t);
    ASSERT_TRUE(back.has_value()) << r.error();
    ExpectSame(f, *back);
    EXPECT_EQ(t, f.frame_id / 262.0);
  }
  EXPECT_FALSE(r.Next().has_value());
  EXPECT_TRUE(r.error().empty()) << r.error();
}

TEST(BlobFile, ATruncatedFileKeepsItsWholeSetsAndSaysWhere) {
  std::mt19937_64 rng(4);
  const std::string path = testing::TempDir() + "/blobs_cut.bin";
  {
    BlobFileWriter w(path, 3);
    for (int i = 0; i < 10; ++i) w.Write(RandomFrame(i, 3, &rng), i / 262.0);
  }
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 5);
  BlobFileReader r(path);
  int sets = 0;
  while (r.Next()) ++sets;
  EXPECT_EQ(sets, 9);
  EXPECT_NE(r.error().find("set 9"), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("truncated"), std::string::npos) << r.error();
}

// Recordings made before merged blobs carried their split (packet version 1) still replay.
TEST(BlobPacket, AVersionOnePacketIsReadWithItsSplitsZero) {
  std::vector<uint8_t> v1 = {'M', 'B', 'L', 'B', 1, 0, 3, 0};  // version 1, camera 3
  for (int k = 0; k < 8; ++k) v1.push_back(k == 0 ? 9 : 0);    // frame 9
  for (int k = 0; k < 8; ++k) v1.push_back(0);                 // timestamp 0
  v1.insert(v1.end(), {1, 0, 0, 0});                           // one point
  auto put = [&](const void* bytes, size_t n) {  // the test runs on little-endian hosts
    v1.insert(v1.end(), static_cast<const uint8_t*>(bytes), static_cast<const uint8_t*>(bytes) + n);
  };
  const double u = 100.25, v = 7.5;
  const float roundness = 0.4f;
  put(&u, 8);
  put(&v, 8);
  put(&roundness, 4);
  v1.push_back(1);  // merged
  const BlobPacket p = DecodeBlobPacket(v1.data(), v1.size(), "v1");
  EXPECT_EQ(p.camera, 3);
  EXPECT_EQ(p.frame_id, 9);
  ASSERT_EQ(p.points.size(), 1u);
  EXPECT_EQ(p.points[0].pixel, Eigen::Vector2d(100.25, 7.5));
  EXPECT_EQ(p.points[0].roundness, 0.4f);
  EXPECT_TRUE(p.points[0].merged);
  EXPECT_TRUE(p.points[0].split_px.isZero());
  v1[4] = 4;  // a version this build does not know
  try {
    DecodeBlobPacket(v1.data(), v1.size(), "v4");
    ADD_FAILURE() << "version 4 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("version 4"), std::string::npos) << e.what();
  }
}

// Recordings made before points carried their intensity (packet version 2) still replay.
TEST(BlobPacket, AVersionTwoPacketIsReadWithItsIntensitiesZero) {
  std::mt19937_64 rng(11);
  BlobPacket p{2, 17, 0.5, RandomFrame(17, 1, &rng).cameras[0]};
  p.points.resize(std::max<size_t>(p.points.size(), 1));
  const std::vector<uint8_t> v3 = EncodeBlobPacket(p);
  // Version 2: the same bytes without each point's last four (its intensity).
  constexpr size_t kHeader = 28, kPointV3 = 33;
  std::vector<uint8_t> v2(v3.begin(), v3.begin() + kHeader);
  v2[4] = 2;
  for (size_t k = 0; k < p.points.size(); ++k) {
    const auto point = v3.begin() + kHeader + k * kPointV3;
    v2.insert(v2.end(), point, point + kPointV3 - 4);
  }
  const BlobPacket back = DecodeBlobPacket(v2.data(), v2.size(), "v2");
  ASSERT_EQ(back.points.size(), p.points.size());
  for (size_t k = 0; k < p.points.size(); ++k) {
    EXPECT_EQ(back.points[k].pixel, p.points[k].pixel);
    EXPECT_EQ(back.points[k].split_px, p.points[k].split_px);
    EXPECT_EQ(back.points[k].intensity, 0.0f);
  }
}

TEST(BlobPacket, HostileBytesAreRefusedWithAReasonNeverReadPastTheEnd) {
  std::mt19937_64 rng(5);
  BlobPacket p;
  p.camera = 2;
  p.frame_id = 77;
  p.timestamp_s = 0.25;
  p.points = RandomFrame(0, 1, &rng).cameras[0];
  const std::vector<uint8_t> good = EncodeBlobPacket(p);
  const BlobPacket back = DecodeBlobPacket(good.data(), good.size(), "test");
  EXPECT_EQ(back.camera, 2);
  EXPECT_EQ(back.frame_id, 77);
  EXPECT_EQ(back.points.size(), p.points.size());
  // Every truncation, and random bytes flipped: an InputError or a packet, never a crash.
  for (size_t n = 0; n < good.size(); ++n) {
    std::vector<uint8_t> cut(good.begin(),
                             good.begin() + n);  // its own buffer: ASan sees overreads
    EXPECT_THROW(DecodeBlobPacket(cut.data(), cut.size(), "cut"), InputError) << n;
  }
  int refused = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::vector<uint8_t> bad = good;
    for (int k = 0; k < 3; ++k) bad[rng() % bad.size()] = static_cast<uint8_t>(rng());
    try {
      DecodeBlobPacket(bad.data(), bad.size(), "corrupt");
    } catch (const InputError& e) {
      ++refused;
      EXPECT_NE(std::string(e.what()).find("corrupt"), std::string::npos);
    }
  }
  EXPECT_GT(refused, 0);
  const uint8_t huge[] = {'M', 'B', 'L', 'B', 1, 0, 0, 0, 0, 0, 0,    0,    0,    0,
                          0,   0,   0,   0,   0, 0, 0, 0, 0, 0, 0xff, 0xff, 0xff, 0x7f};
  EXPECT_THROW(DecodeBlobPacket(huge, sizeof huge, "huge"), InputError);
}

}  // namespace
}  // namespace mocap::io
