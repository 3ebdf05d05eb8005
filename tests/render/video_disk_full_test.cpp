// VideoOutput on a full disk: OpenCV's video writer reports no write error, so Commit() reads the
// video back and refuses a short one (before: a truncated video was committed). On a tmpfs the
// test mounts; skipped where mounting is not permitted.
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/mount.h>

#include "tumbler/core/error.h"
#include "tumbler/render/video.h"

namespace tumbler::render {
namespace {

namespace fs = std::filesystem;

TEST(VideoDiskFull, ShortVideoIsRefusedAtCommit) {
  const fs::path dir = fs::path(TUMBLER_TEST_TMP) / "video_disk_full";
  ::umount2(dir.c_str(), MNT_DETACH);
  fs::remove_all(dir);
  fs::create_directories(dir);
  if (::mount("tmpfs", dir.c_str(), "tmpfs", 0, "size=200k") != 0)
    GTEST_SKIP() << "cannot mount a tmpfs on " << dir << " (" << std::strerror(errno) << "); run as root";
  calibration::Raster img;
  img.width = 160;
  img.height = 120;
  img.channels = 3;
  img.data.resize(160 * 120 * 3);
  std::mt19937 rng(1);
  {
    VideoOutput v((dir / "v.mkv").string(), 30.0, 160, 120);
    for (int k = 0; k < 40; ++k) {  // ~57 kB of noise per frame (FFV1 cannot compress it): 2 MB
      for (auto& b : img.data) b = static_cast<std::uint8_t>(rng());
      v.Write(img);
    }
    try {
      v.Commit();
      ADD_FAILURE() << "a video that does not fit was committed";
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), ::testing::HasSubstr("v.mkv: cannot finish writing"));
      EXPECT_THAT(e.what(), ::testing::HasSubstr("of 40 frames readable"));
    }
  }
  EXPECT_TRUE(fs::is_empty(dir));
  ::umount2(dir.c_str(), MNT_DETACH);
}

}  // namespace
}  // namespace tumbler::render
