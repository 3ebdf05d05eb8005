#pragma once
// Observation tables: the one schema shared by the experiment side (tumbler track / band /
// section) and the simulation observers, so `compare` never cares where a number came from.
//
// In a file (see store.h) a table is the HDF5 group /observations/<name>/ holding one 1-D
// dataset per column, all the same length = rows, and a group attribute `columns` (the column
// names, in order). A column is float64, int64, or boolean (an HDF5 enum {FALSE = 0, TRUE = 1}
// over int8: h5py reads it as numpy bool). Each column has a fixed-length ASCII attribute
// `unit` in the H5MD units grammar (IsH5mdUnit; booleans have none) and, when its values can
// be NaN, a string attribute `nan_meaning` saying what a NaN there means. Free key/value
// strings of the table go to group attributes (e.g. "fps", "source"). docs/formats.md lists
// every table, column, unit and NaN.
//
// Tables planned (name: columns [unit]); producers may add columns, never rename these:
//   passes:       z [m], dz [m], n_passes [1] (int), t_first [s], t_second [s], id [1] (int)
//                 (one row per fixed-bed pass of a particle seen at the wall/surface: z at the
//                 first sighting, dz = axial drift to the next one)
//   band:         rotations [1], center [m], sigma [m], center_err [m]
//   section_band: plane_x [m], depth [m], y [m], left [m], right [m], level [1], left_at_wall,
//                 right_at_wall (bool) -- core/section_band.h, the one writer of both sides
//   detections:   frame [1] (int), x [px], y [px], ... (pixels: OpenCV convention, sub-pixel)
//   sightings:    first_frame [1] (int), last_frame [1] (int), x [px], y [px], ...
//   residence:    tau_over_T [1], tau_fl_over_T [1], z [m], t_begin [s], cycle_over_T [1]
//                 (one row per cycle of the tracer: the time it is seen at the wall, the time away
//                 from it, their sum; attribute method = "wall" on both sides by default)
// Units (H5MD units module, "SI" system): unit factors separated by one space, each a symbol
// with an optional signed power ("m", "m s-1", "rad s-1", "px+2"), "1" for dimensionless;
// "px" (pixel) and "frame" are the experiment side's non-SI symbols.
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <type_traits>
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

enum class ColumnType { kFloat64, kInt64, kBool };

// One column of a table. Exactly one of `real` / `integer` is used, chosen by `type`.
struct Column {
  std::string name;  // a plain HDF5 link name: non-empty, no '/', not "." (e.g. "dz")
  std::string unit;  // H5MD unit string: "m", "s", "m s-1", "px", "1" (dimensionless); "" = none
  ColumnType type = ColumnType::kFloat64;
  std::vector<double> real;           // (rows), in `unit`; used when type == kFloat64
  std::vector<std::int64_t> integer;  // (rows), in `unit`; used when type == kInt64, and
                                      // 0 / 1 when type == kBool
  std::string nan_meaning;            // float64: what a NaN in this column means ("" = it holds none)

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
  // A boolean column (no unit): nonzero values are true.
  Column& AddBool(std::string column_name, std::vector<std::int64_t> values);
  // The column builder of a struct-to-table converter: one value per row, `value(row)`, whose
  // type picks the column's: bool -> boolean (`unit` must be ""), integral -> int64, else
  // float64. E.g. t.AddColumn("z", "m", passes, [](const Pass& p) { return p.z; }).
  template <class Rows, class Value>
  Column& AddColumn(std::string column_name, std::string unit, const Rows& rows, Value value);

  // nullptr when absent.
  const Column* Find(const std::string& column_name) const;
  // The column's values; throw InputError "<table>: no column '<name>' of type float64/int64"
  // when it is absent or of another type (a boolean column reads as Integer, 0 / 1, so files
  // written before booleans were typed, with int64 0 / 1, read alike). On a temporary table
  // (`reader.ReadTable(t).Real(c)`) the column is moved out and returned by value, so a range-for over it cannot
  // dangle.
  const std::vector<double>& Real(const std::string& column_name) const&;
  const std::vector<std::int64_t>& Integer(const std::string& column_name) const&;
  std::vector<double> Real(const std::string& column_name) &&;
  std::vector<std::int64_t> Integer(const std::string& column_name) &&;

  std::size_t rows() const { return columns.empty() ? 0 : columns.front().size(); }
  // Name valid, column names valid and unique, all columns the same length, units in the
  // H5MD grammar (IsH5mdUnit): what StoreWriter::WriteTable asks.
  bool IsValid(std::string* why) const;
  // As IsValid without the units (what StoreReader::ReadTable asks of a file's table).
  bool HasValidShape(std::string* why) const;
};

template <class Rows, class Value>
Column& ObservationTable::AddColumn(std::string column_name, std::string unit, const Rows& rows, Value value) {
  using V = std::decay_t<decltype(value(*std::begin(rows)))>;
  if constexpr (std::is_same_v<V, bool> || std::is_integral_v<V>) {
    std::vector<std::int64_t> v;
    v.reserve(std::size(rows));
    for (const auto& row : rows) v.push_back(static_cast<std::int64_t>(value(row)));
    if constexpr (std::is_same_v<V, bool>)
      return AddBool(std::move(column_name), std::move(v));
    else
      return AddInteger(std::move(column_name), std::move(unit), std::move(v));
  } else {
    std::vector<double> v;
    v.reserve(std::size(rows));
    for (const auto& row : rows) v.push_back(static_cast<double>(value(row)));
    return AddReal(std::move(column_name), std::move(unit), std::move(v));
  }
}

// True for "" (no unit) and for a unit string in the grammar of the H5MD units module: unit
// factors separated by one space; at most one number, first ("60", "1", "10+3"); each other
// factor a symbol of letters used once, optionally raised to a signed non-zero integer power
// ("m", "s-1", "nm+3"). "m/s", "px^2" and "m2" are not. `why` says what is wrong.
bool IsH5mdUnit(const std::string& unit, std::string* why = nullptr);

// The unit strings of files written before units followed the grammar, in it: "m/s" ->
// "m s-1", "px/frame" -> "px frame-1", "px^2" -> "px+2"; any other unit unchanged.
std::string UpdatedUnit(const std::string& unit);

// An n-dimensional array of numbers that is not a table (e.g. a mean velocity field
// (nx x ny x nz x 3), a checkpoint's state arrays). Stored as one dataset at any path.
struct Array {
  std::vector<std::size_t> shape;          // row-major (C order); empty = scalar
  std::string unit;                        // as for columns
  ColumnType type = ColumnType::kFloat64;  // kFloat64 or kInt64
  std::vector<double> real;                // (prod(shape)), used when type == kFloat64
  std::vector<std::int64_t> integer;       // (prod(shape)), used when type == kInt64

  std::size_t size() const { return type == ColumnType::kFloat64 ? real.size() : integer.size(); }
  // size() equals the product of shape (1 for a scalar); the unit in the H5MD grammar.
  bool IsValid(std::string* why) const;
};

}  // namespace tumbler
