#include "capture/frame_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"

namespace mocap::capture {
namespace {

FrameSet MakeSet(int64_t id) {
  FrameSet s{id, id / 262.0, {}};
  for (int c = 0; c < 2; ++c) {
    Frame f{c, id, id / 262.0, Image(8, 4)};
    for (size_t i = 0; i < f.image.pixels.size(); ++i)
      f.image.pixels[i] = static_cast<uint8_t>(i * 7 + id + c);
    s.frames.push_back(std::move(f));
  }
  return s;
}

TEST(FrameFile, WriteThenReplay) {
  const std::string path = testing::TempDir() + "/frames.bin";
  {
    FrameFileWriter w(path, {{8, 4}, {8, 4}});
    for (int i = 0; i < 5; ++i) w.Write(MakeSet(i));
  }
  FileSource src(path);
  EXPECT_EQ(src.num_cameras(), 2);
  for (int i = 0; i < 5; ++i) {
    const auto s = src.Next();
    ASSERT_TRUE(s);
    EXPECT_EQ(s->frame_id, i);
    ASSERT_EQ(s->frames.size(), 2u);
    EXPECT_EQ(s->frames[1].image, MakeSet(i).frames[1].image);
  }
  EXPECT_FALSE(src.Next());
  EXPECT_TRUE(src.error().empty());
}

TEST(FrameFile, TruncatedFileReplaysWhatIsWholeAndSaysWhere) {
  const std::string path = testing::TempDir() + "/frames_cut.bin";
  {
    FrameFileWriter w(path, {{8, 4}, {8, 4}});
    for (int i = 0; i < 3; ++i) w.Write(MakeSet(i));
  }
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 10);
  FileSource src(path);
  EXPECT_TRUE(src.Next());
  EXPECT_TRUE(src.Next());
  EXPECT_FALSE(src.Next());
  EXPECT_NE(src.error().find("frame set 2"), std::string::npos) << src.error();
}

TEST(FrameFile, NotAContainerIsAnInputError) {
  const std::string path = testing::TempDir() + "/not_frames.bin";
  std::ofstream(path) << "hello world, not frames";
  EXPECT_THROW(FileSource{path}, InputError);
  EXPECT_THROW(FileSource{"/nonexistent/frames.bin"}, InputError);
}

}  // namespace
}  // namespace mocap::capture
