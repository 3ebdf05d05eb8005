#pragma once
// What a material fit varies: a [material] key of the scene and its range, and the scene of one
// evaluation (the scene text with those keys set, the observers the experiment calls for, the
// budget's rotations and the evaluation's seed).
//
//   VaryRange r = ParseVary("friction=0.3:1.0");   // InputError for a bad key or range
//   std::string text = EvaluationSceneText(scene_text, "scene.toml", {r}, {0.5}, setup);
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace tumbler::material {

// A [material] key a fit may vary, and the range the scene loader accepts for it.
struct VaryKey {
  const char* key;      // "friction" | "restitution" | "wall_friction"
  double min, max;      // valid values (inclusive, except restitution's open 0)
  bool min_open;        // true: min itself is not valid
  const char* meaning;  // for --help and messages
};
const std::vector<VaryKey>& VaryKeys();

struct VaryRange {
  std::string key;  // one of VaryKeys()
  double lo = 0.0, hi = 0.0;
};

// "KEY=LO:HI" (e.g. "restitution=0.4:0.95"). Throws InputError naming the text and what is wrong:
// an unknown key, LO >= HI, or a range outside the key's valid values.
VaryRange ParseVary(const std::string& text);

// What one evaluation changes in the scene besides the varied keys.
struct EvaluationSetup {
  std::optional<double> rotations;     // [integration] rotations (replaces duration); absent: the scene's
  std::optional<std::uint64_t> seed;   // the scene's seed; absent: the scene's
  bool passes = false;                 // [observe] passes = true (kept when the scene sets options)
  std::optional<bool> repose;          // [observe] repose (absent: the scene's)
  std::vector<double> band_rotations;  // [observe] band_rotations (empty: the scene's)
  std::vector<double> sections;        // [observe] sections: x of the cut planes, m (empty: the scene's)
};

// The scene text of one evaluation: `text` (a tumbler scene, TOML) with [material] key = value for
// each range, and `setup` applied. The result is TOML that ParseScene accepts (comments are not
// kept); throws InputError ("<name>: ...") when `text` is not TOML or not a tumbler scene.
std::string EvaluationSceneText(const std::string& text, const std::string& name, const std::vector<VaryRange>& ranges,
                                const std::vector<double>& values, const EvaluationSetup& setup);

}  // namespace tumbler::material
