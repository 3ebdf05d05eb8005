#pragma once
// The tumbler a file is about, as /meta extra keys: the HDF5 producers (tumbler sim, track,
// observe, import) write them, and the consumers (observe, render, compare) read them, so no one
// re-parses a scene TOML or guesses the geometry. (band and section write none yet: a photo
// gives the rim diameter, not the inner diameter or the fill.)
//
//   tumbler.shape             sphere | double-cone | cylinder
//   tumbler.diameter          m (sphere, cylinder)
//   tumbler.equator_diameter  m (double cone D_e)
//   tumbler.pole_diameter     m (double cone D_p)
//   tumbler.width             m (double cone 2W, cylinder length)
//   tumbler.fill              fraction of the volume, (0, 1)
//   tumbler.rpm               rev/min
//   particles.diameter        m
//   particles.band_z1/_z2     m (the initial colored band), when there is one
// Numbers are float64 attributes (text in files written before numbers were typed: both
// read); absent keys are simply not written.
#include <optional>
#include <string>

#include "tumbler/core/geometry.h"
#include "tumbler/core/store.h"

namespace tumbler {

struct TumblerKeys {
  TumblerGeometry tumbler;                 // shape and size, m
  double fill = 0.0;                       // (0, 1); 0 = not given
  double rpm = 0.0;                        // rev/min; 0 = not given
  double particle_diameter = 0.0;          // d, m; 0 = not given
  std::optional<double> band_z1, band_z2;  // m
};

// Adds the keys to meta.extra (overwriting those present).
void WriteTumblerKeys(const TumblerKeys& keys, FileMeta* meta);

// The keys of meta.extra; nullopt when there is no "tumbler.shape" key. Throws InputError
// "/meta tumbler.<key>: expected ..., got '...'" for a malformed value.
std::optional<TumblerKeys> ReadTumblerKeys(const FileMeta& meta);

}  // namespace tumbler
