#pragma once
// Reads a scene TOML (docs/scenes.md) into a validated Scene. The only place that parses
// scene text. Every mistake throws tumbler::InputError with one line naming the file, the
// line, the key and what was expected, e.g.
//   "scene.toml:12: [material] restitution: expected a number in (0, 1], got 1.3"
// Checked: TOML syntax, unknown keys (anywhere), wrong types, missing required keys, ranges
// (restitution in (0, 1], positive diameters, densities, ...), dt below the collision time
// (dt >= t_c/5 is refused), mixing the two layouts, particles outside the walls of an
// explicit scene.
#include <filesystem>
#include <string>

#include "tumbler/sim/scene.h"

namespace tumbler::sim {

// `name` is used in messages and kept as Scene::source_name.
Scene ParseScene(const std::string& text, const std::string& name);
// Reads the file (InputError if it cannot be read) and parses it.
Scene LoadScene(const std::filesystem::path& path);

// The settled-bed particle count for a tumbler scene: round(f phi V_tumbler / V_particle).
std::size_t BedParticleCount(const Scene& scene);

}  // namespace tumbler::sim
