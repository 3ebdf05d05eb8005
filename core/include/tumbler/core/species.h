#pragma once
// The species codes of a run's beads: /particles/all/species of a simulation file
// (docs/formats.md), set by the scene builder and read by every observer and renderer.
#include <cstdint>

namespace tumbler {

inline constexpr std::int32_t kSpeciesDark = 0;    // bed beads
inline constexpr std::int32_t kSpeciesLight = 1;   // band beads (z1 < z < z2 at rotation start)
inline constexpr std::int32_t kSpeciesTracer = 2;  // tracer beads
inline constexpr std::int32_t kSpeciesWall = -1;   // rough-wall (fixed) particles; any code < 0 is a wall bead

inline bool IsWallSpecies(std::int32_t species) { return species < 0; }

}  // namespace tumbler
