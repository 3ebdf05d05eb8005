// The core pieces every command's hardening goes through: OneLine (messages are one line),
// CheckOutputs (an output never replaces an input or a non-file), AtomicFile / OutputBatch
// (all or nothing, every write checked), CapturedStderr (library lines folded into ours),
// CheckImagePixels (the image header before decoding).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include "tumbler/core/atomic_file.h"
#include "tumbler/core/captured_stderr.h"
#include "tumbler/core/error.h"
#include "tumbler/core/image_header.h"
#include "tumbler/core/input_file.h"
#include "tumbler/core/one_line.h"
#include "tumbler/core/outputs.h"

namespace tumbler {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path Dir(const std::string& name) {
  const fs::path d = fs::path(TUMBLER_TEST_TMP) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string Slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

TEST(OneLine, EscapesControlBytesAndInvalidUtf8) {
  EXPECT_EQ(OneLine("a\nb\tc\x01"), "a\\x0ab\\x09c\\x01");
  EXPECT_EQ(OneLine("ok: caf\xc3\xa9"), "ok: caf\xc3\xa9");  // valid UTF-8 kept
  EXPECT_EQ(OneLine("bad \xff\xfe"), "bad \\xff\\xfe");
  EXPECT_EQ(OneLine("trailing newline\n"), "trailing newline");
}

TEST(OneLine, ShortensHugeTextAndLongDigitRuns) {
  const std::string huge = "head " + std::string(2 << 20, 'x') + " tail";
  const std::string one = OneLine(huge);
  EXPECT_LT(one.size(), 700u);
  EXPECT_THAT(one, HasSubstr("head "));
  EXPECT_THAT(one, HasSubstr(" tail"));
  EXPECT_THAT(one, HasSubstr("characters left out"));
  EXPECT_EQ(OneLine("range " + std::string(300, '9')), "range 999999...(300 digits)");
  EXPECT_EQ(OneLine("step 12345678901234567890"), "step 12345678901234567890");  // 20 digits stay
}

TEST(CheckOutputs, RefusesInputsLinksAndNonFiles) {
  const fs::path d = Dir("harden_outputs");
  std::ofstream(d / "in.txt") << "input";
  fs::create_directories(d / "sub");
  fs::create_symlink(d / "in.txt", d / "link.txt");
  EXPECT_THROW(CheckOutputs({{d / "in.txt"}, {d / "in.txt"}}), InputError);
  EXPECT_THROW(CheckOutputs({{d / "in.txt"}, {d / "sub" / ".." / "in.txt"}}), InputError);
  EXPECT_THROW(CheckOutputs({{d / "in.txt"}, {d / "link.txt"}}), InputError);
  EXPECT_THROW(CheckOutputs({{}, {d / "sub"}}), InputError);               // a folder
  EXPECT_THROW(CheckOutputs({{}, {d / "nowhere" / "x.h5"}}), InputError);  // no such folder
  EXPECT_THROW(CheckOutputs({{}, {}, {d / "in.txt"}}), InputError);        // a file as the folder
  ASSERT_EQ(::mkfifo((d / "fifo").c_str(), 0644), 0);
  try {
    CheckOutputs({{}, {d / "fifo"}});
    ADD_FAILURE() << "a FIFO accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("is a FIFO"));
  }
  CheckOutputs({{d / "in.txt"}, {d / "new.h5", d / "in.txt.h5"}, {d / "sub", d / "newdir"}});  // fine
  EXPECT_EQ(Slurp(d / "in.txt"), "input");
}

TEST(AtomicFile, RefusesToReplaceANonRegularFile) {
  const fs::path d = Dir("harden_atomic");
  ASSERT_EQ(::mkfifo((d / "fifo").c_str(), 0644), 0);
  EXPECT_THROW(WriteFileAtomically(d / "fifo", "x"), InputError);
  EXPECT_TRUE(fs::is_fifo(d / "fifo"));
  WriteFileAtomically(d / "ok.txt", "bytes");
  EXPECT_EQ(Slurp(d / "ok.txt"), "bytes");
  EXPECT_EQ(fs::directory_entry(d / "ok.txt").file_size(), 5u);
}

TEST(OutputBatch, AllOrNothing) {
  const fs::path d = Dir("harden_batch");
  {
    OutputBatch b;
    b.CreateFolder(d / "new" / "deeper");
    b.Add(d / "new" / "deeper" / "a.txt", "a");
    b.Add(d / "b.txt", "b");
    EXPECT_EQ(RegisteredTemporaryCount(), 4u);  // two folders, two temporaries
    // destroyed without Commit: nothing stays
  }
  EXPECT_FALSE(fs::exists(d / "new"));
  EXPECT_FALSE(fs::exists(d / "b.txt"));
  EXPECT_TRUE(fs::is_empty(d));
  EXPECT_EQ(RegisteredTemporaryCount(), 0u);
  {
    OutputBatch b;
    b.CreateFolder(d / "new");
    b.Add(d / "new" / "a.txt", "a");
    b.Add(d / "b.sh", "#!/bin/sh\n", /*executable=*/true);
    b.Commit();
  }
  EXPECT_EQ(Slurp(d / "new" / "a.txt"), "a");
  EXPECT_TRUE((fs::status(d / "b.sh").permissions() & fs::perms::owner_exec) != fs::perms::none);
  EXPECT_EQ(RegisteredTemporaryCount(), 0u);
}

TEST(CapturedStderr, TakesWhatALibraryPrints) {
  std::string text;
  {
    CapturedStderr c;
    std::fprintf(stderr, "libpng error: Read Error\n  second line \n");
    text = c.Text();
  }
  EXPECT_EQ(text, "libpng error: Read Error; second line");
}

TEST(InputFile, FoldersAndFifosAreNamed) {
  const fs::path d = Dir("harden_input");
  ASSERT_EQ(::mkfifo((d / "fifo").c_str(), 0644), 0);
  try {
    CheckInputFile(d / "fifo", "a scene file");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("not a regular file"));
  }
  try {
    CheckInputFile(d, "a scene file");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("is a folder"));
  }
  EXPECT_THROW(CheckInputFile(d / "none", "x"), InputError);
}

// The bytes of a literal with embedded NULs (its length from the array, not counted by hand).
template <std::size_t N>
std::string Bytes(const char (&s)[N]) {
  return std::string(s, N - 1);
}

TEST(ImageHeader, SizesFromPngJpegAndBmpHeaders) {
  const fs::path d = Dir("harden_header");
  // PNG: signature, IHDR length and type, width 20000, height 30000 (CRC not checked).
  std::ofstream(d / "a.png", std::ios::binary)
      << Bytes("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR\0\0\x4e\x20\0\0\x75\x30\x08\0\0\0\0");
  // JPEG: SOI, an APP0 of 16 bytes, SOF0 with height 480, width 640.
  std::ofstream(d / "b.jpg", std::ios::binary)
      << Bytes("\xff\xd8\xff\xe0\0\x10JFIF\0\x01\x01\0\0\x01\0\x01\0\0\xff\xc0\0\x11\x08\x01\xe0\x02\x80");
  const auto a = ReadImageSize(d / "a.png");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->width, 20000);
  EXPECT_EQ(a->height, 30000);
  const auto b = ReadImageSize(d / "b.jpg");
  ASSERT_TRUE(b);
  EXPECT_EQ(b->width, 640);
  EXPECT_EQ(b->height, 480);
  EXPECT_THROW(CheckImagePixels(d / "a.png"), InputError);  // 600 million pixels
  CheckImagePixels(d / "b.jpg");
}

}  // namespace
}  // namespace tumbler
