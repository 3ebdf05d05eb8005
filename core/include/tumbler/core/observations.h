#pragma once
// Observation tables: the one schema shared by the experiment side (tumbler track / band /
// section) and the simulation observers, so `compare` never cares where a number came from.
//
// In a file (see store.h) a table is the HDF5 group /observations/<name>/ holding one 1-D
// dataset per column (float64 or int64, all the same length = rows), each with a string
// attribute `unit`, and a group attribute `columns` (the column names, in order). Free
// key/value strings of the table go to group attributes too (e.g. "fps", "source").
//
// Tables planned (name: columns [unit]); producers may add columns, never rename these:
//   passes:       z [m], dz [m], n_passes [1] (int), t_first [s], t_second [s], id [1] (int)
//                 (one row per fixed-bed pass of a particle seen at the wall/surface: z at the
//                 first sighting, dz = axial drift to the next one)
//   band:         rotations [1], center [m], sigma [m], center_err [m]
//   section_band: plane_x [m], depth [m], y [m], left [m], right [m], level [1], left_at_wall,
//                 right_at_wall [1] (int) -- core/section_band.h, the one writer of both sides
//   detections:   frame [1] (int), x [px], y [px], ... (pixels: OpenCV convention, sub-pixel)
//   sightings:    first_frame [1] (int), last_frame [1] (int), x [px], y [px], ...
//   residence:    tau_over_T [1], tau_fl_over_T [1], z [m], t_begin [s], cycle_over_T [1]
//                 (one row per cycle of the tracer: the time it is seen at the wall, the time away
//                 from it, their sum; attribute method = "wall" on both sides by default)
// Units are strings: SI ("m", "s", "m/s", "rad", "kg"), "1" for dimensionless, "px" for pixels.
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace tumbler {

// Well-known table names (use these spellings).
namespace tables {
inline constexpr const char* kPasses = "passes";
inline constexpr const char* kBand = "band";
inline constexpr const char* kSectionBand = "section_band";
inline constexpr const char* kDetections = "detections";
inline constexpr const char* kSightings = "sightings";
inline constexpr const char* kResidence = "residence";
}  // namespace tables

enum class ColumnType { kFloat64, kInt64 };

// One column of a table. Exactly one of `real` / `integer` is used, chosen by `type`.
struct Column {
  std::string name;  // a plain HDF5 link name: non-empty, no '/', not "." (e.g. "dz")
  std::string unit;  // "m", "s", "px", "1" (dimensionless), ...
  ColumnType type = ColumnType::kFloat64;
  std::vector<double> real;           // (rows), in `unit`; used when type == kFloat64
  std::vector<std::int64_t> integer;  // (rows), in `unit`; used when type == kInt64

  std::size_t size() const { return type == ColumnType::kFloat64 ? real.size() : integer.size(); }
};

// A table: ordered columns of equal length. A plain value type: build it, then hand it to
// StoreWriter::WriteTable; StoreReader::ReadTable gives it back.
struct ObservationTable {
  std::string name;                               // group name under /observations (see tables::)
  std::vector<Column> columns;                    // in order; names unique
  std::map<std::string, std::string> attributes;  // free key/value strings (group attributes)

  // Appends a column and returns it. (No validation here; see IsValid.)
  Column& AddReal(std::string column_name, std::string unit, std::vector<double> values);
  Column& AddInteger(std::string column_name, std::string unit, std::vector<std::int64_t> values);

  // nullptr when absent.
  const Column* Find(const std::string& column_name) const;
  // The column's values; throw InputError "<table>: no column '<name>' of type float64/int64"
  // when it is absent or of the other type. On a temporary table (`reader.ReadTable(t).Real(c)`)
  // the column is moved out and returned by value, so a range-for over it cannot dangle.
  const std::vector<double>& Real(const std::string& column_name) const&;
  const std::vector<std::int64_t>& Integer(const std::string& column_name) const&;
  std::vector<double> Real(const std::string& column_name) &&;
  std::vector<std::int64_t> Integer(const std::string& column_name) &&;

  std::size_t rows() const { return columns.empty() ? 0 : columns.front().size(); }
  // Name valid, column names valid and unique, all columns the same length.
  bool IsValid(std::string* why) const;
};

// An n-dimensional array of numbers that is not a table (e.g. a mean velocity field
// (nx x ny x nz x 3), a checkpoint's state arrays). Stored as one dataset at any path.
struct Array {
  std::vector<std::size_t> shape;     // row-major (C order); empty = scalar
  std::string unit;                   // as for columns
  ColumnType type = ColumnType::kFloat64;
  std::vector<double> real;           // (prod(shape)), used when type == kFloat64
  std::vector<std::int64_t> integer;  // (prod(shape)), used when type == kInt64

  std::size_t size() const { return type == ColumnType::kFloat64 ? real.size() : integer.size(); }
  // size() equals the product of shape (1 for a scalar).
  bool IsValid(std::string* why) const;
};

}  // namespace tumbler
