#include "tumbler/core/observations.h"

#include <algorithm>
#include <set>
#include <utility>

#include "tumbler/core/error.h"

namespace tumbler {

namespace {

bool ValidLinkName(const std::string& name) {
  return !name.empty() && name != "." && name != ".." && name.find('/') == std::string::npos;
}

bool Digits(const std::string& s, std::size_t b, std::size_t e) {
  if (b >= e) return false;
  for (std::size_t i = b; i < e; ++i)
    if (s[i] < '0' || s[i] > '9') return false;
  return true;
}

// "+3", "-1": a sign and a non-zero integer.
bool SignedPower(const std::string& s, std::size_t b, std::size_t e) {
  if (b >= e || (s[b] != '+' && s[b] != '-') || !Digits(s, b + 1, e)) return false;
  for (std::size_t i = b + 1; i < e; ++i)
    if (s[i] != '0') return true;
  return false;
}

}  // namespace

bool IsH5mdUnit(const std::string& unit, std::string* why) {
  auto fail = [&](const std::string& m) {
    if (why != nullptr) *why = "unit '" + unit + "': " + m + " (H5MD unit grammar, e.g. 'm s-1')";
    return false;
  };
  if (unit.empty()) return true;
  std::set<std::string> symbols;
  std::size_t b = 0;
  for (int k = 0;; ++k) {
    const std::size_t e = std::min(unit.find(' ', b), unit.size());
    if (e == b) return fail("empty factor (factors are separated by one space)");
    const std::string f = unit.substr(b, e - b);
    if (f[0] >= '0' && f[0] <= '9') {
      // A number: integer or decimal fraction, optionally with a signed power of ten ("10+3").
      if (k != 0) return fail("a number may only be the first factor");
      std::size_t p = f.find_first_of("+-");
      const std::string mant = f.substr(0, p);
      const std::size_t dot = mant.find('.');
      const bool ok = dot == std::string::npos ? Digits(mant, 0, mant.size())
                                               : Digits(mant, 0, dot) && Digits(mant, dot + 1, mant.size());
      if (!ok || (p != std::string::npos && !SignedPower(f, p, f.size()))) return fail("'" + f + "' is not a number");
    } else {
      std::size_t p = 0;
      while (p < f.size() && ((f[p] >= 'a' && f[p] <= 'z') || (f[p] >= 'A' && f[p] <= 'Z'))) ++p;
      if (p == 0) return fail("'" + f + "' is not a unit symbol");
      if (p < f.size() && !SignedPower(f, p, f.size()))
        return fail("'" + f + "': a power is a sign and a non-zero integer ('s-1', 'm+2')");
      if (!symbols.insert(f.substr(0, p)).second) return fail("symbol '" + f.substr(0, p) + "' appears twice");
    }
    if (e == unit.size()) return true;
    b = e + 1;
  }
}

Column& ObservationTable::AddReal(std::string column_name, std::string unit, std::vector<double> values) {
  Column c;
  c.name = std::move(column_name);
  c.unit = std::move(unit);
  c.type = ColumnType::kFloat64;
  c.real = std::move(values);
  columns.push_back(std::move(c));
  return columns.back();
}

Column& ObservationTable::AddInteger(std::string column_name, std::string unit, std::vector<std::int64_t> values) {
  Column c;
  c.name = std::move(column_name);
  c.unit = std::move(unit);
  c.type = ColumnType::kInt64;
  c.integer = std::move(values);
  columns.push_back(std::move(c));
  return columns.back();
}

Column& ObservationTable::AddBool(std::string column_name, std::vector<std::int64_t> values) {
  Column c;
  c.name = std::move(column_name);
  c.type = ColumnType::kBool;
  for (std::int64_t& v : values) v = v != 0 ? 1 : 0;
  c.integer = std::move(values);
  columns.push_back(std::move(c));
  return columns.back();
}

const Column* ObservationTable::Find(const std::string& column_name) const {
  for (const Column& c : columns) {
    if (c.name == column_name) return &c;
  }
  return nullptr;
}

const std::vector<double>& ObservationTable::Real(const std::string& column_name) const& {
  const Column* c = Find(column_name);
  if (c == nullptr || c->type != ColumnType::kFloat64) {
    throw InputError(name + ": no column '" + column_name + "' of type float64");
  }
  return c->real;
}

const std::vector<std::int64_t>& ObservationTable::Integer(const std::string& column_name) const& {
  const Column* c = Find(column_name);
  if (c == nullptr || c->type == ColumnType::kFloat64) {
    throw InputError(name + ": no column '" + column_name + "' of type int64");
  }
  return c->integer;
}

std::vector<double> ObservationTable::Real(const std::string& column_name) && {
  const std::vector<double>& values = std::as_const(*this).Real(column_name);
  return std::move(const_cast<std::vector<double>&>(values));
}

std::vector<std::int64_t> ObservationTable::Integer(const std::string& column_name) && {
  const std::vector<std::int64_t>& values = std::as_const(*this).Integer(column_name);
  return std::move(const_cast<std::vector<std::int64_t>&>(values));
}

std::string UpdatedUnit(const std::string& unit) {
  if (unit == "m/s") return "m s-1";
  if (unit == "px/frame") return "px frame-1";
  if (unit == "px^2") return "px+2";
  return unit;
}

bool ObservationTable::IsValid(std::string* why) const {
  if (!HasValidShape(why)) return false;
  for (const Column& c : columns) {
    std::string unit_why;
    if (!IsH5mdUnit(c.unit, &unit_why)) {
      if (why != nullptr) *why = name + ": column '" + c.name + "': " + unit_why;
      return false;
    }
    if (c.type == ColumnType::kBool && !c.unit.empty()) {
      if (why != nullptr) *why = name + ": column '" + c.name + "': a boolean column has no unit";
      return false;
    }
  }
  return true;
}

bool ObservationTable::HasValidShape(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  if (!ValidLinkName(name)) return fail("table name '" + name + "': expected a non-empty name without '/'");
  std::set<std::string> seen;
  for (const Column& c : columns) {
    if (!ValidLinkName(c.name)) {
      return fail(name + ": column name '" + c.name + "': expected a non-empty name without '/'");
    }
    if (!seen.insert(c.name).second) return fail(name + ": column '" + c.name + "' appears twice");
    if (c.size() != rows()) {
      return fail(name + ": column '" + c.name + "' has " + std::to_string(c.size()) + " rows, expected " +
                  std::to_string(rows()) + " like '" + columns.front().name + "'");
    }
  }
  for (const auto& [key, value] : attributes) {
    (void)value;
    if (key.empty() || key == "columns") return fail(name + ": attribute name '" + key + "' is reserved or empty");
  }
  return true;
}

bool Array::IsValid(std::string* why) const {
  if (!IsH5mdUnit(unit, why)) return false;
  if (type == ColumnType::kBool) {
    if (why != nullptr) *why = "arrays are float64 or int64";
    return false;
  }
  std::size_t n = 1;
  for (std::size_t d : shape) n *= d;
  if (n != size()) {
    if (why != nullptr) {
      *why =
          "array of " + std::to_string(size()) + " values does not match its shape (" + std::to_string(n) + " values)";
    }
    return false;
  }
  return true;
}

}  // namespace tumbler
