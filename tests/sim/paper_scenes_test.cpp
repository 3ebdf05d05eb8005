// Every scene under scenes/paper/ (and its causes/ folder) loads (the loader's checks, the
// contact derivation) and is a tumbler scene with the paper's conditions where they are fixed:
// Table I density, 2 mm beads, a rotation rate in the paper's 10-30 rpm (30 rpm but for the
// rate checks at 10 and 20 rpm), the fill matched,
// checkpoints on (they run for hours).
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tumbler/sim/scene_loader.h"

namespace tumbler::sim {
namespace {

namespace fs = std::filesystem;

TEST(PaperScenes, AllLoadWithThePapersConditions) {
  std::vector<fs::path> scenes;
  for (const auto& e : fs::recursive_directory_iterator(fs::path(TUMBLER_SOURCE_DIR) / "scenes" / "paper"))
    if (e.path().extension() == ".toml") scenes.push_back(e.path());
  ASSERT_GE(scenes.size(), 16u);
  for (const fs::path& p : scenes) {
    SCOPED_TRACE(p.filename().string());
    const Scene s = LoadScene(p);
    ASSERT_TRUE(s.tumbler.has_value());
    EXPECT_DOUBLE_EQ(s.material.density, 1308.0);
    EXPECT_DOUBLE_EQ(s.bed.diameter, 0.002);
    EXPECT_TRUE(s.tumbler->rpm >= 10.0 && s.tumbler->rpm <= 30.0) << s.tumbler->rpm;
    EXPECT_TRUE(s.fill.match_level);
    EXPECT_TRUE(s.output.checkpoint_interval.has_value());
    EXPECT_TRUE(s.observe.passes);
    EXPECT_GT(BedParticleCount(s), 1000u);
  }
}

}  // namespace
}  // namespace tumbler::sim
