#include "tumbler/core/observations.h"

#include <set>
#include <utility>

#include "tumbler/core/error.h"

namespace tumbler {

namespace {

bool ValidLinkName(const std::string& name) {
  return !name.empty() && name != "." && name != ".." && name.find('/') == std::string::npos;
}

}  // namespace

Column& ObservationTable::AddReal(std::string column_name, std::string unit,
                                  std::vector<double> values) {
  Column c;
  c.name = std::move(column_name);
  c.unit = std::move(unit);
  c.type = ColumnType::kFloat64;
  c.real = std::move(values);
  columns.push_back(std::move(c));
  return columns.back();
}

Column& ObservationTable::AddInteger(std::string column_name, std::string unit,
                                     std::vector<std::int64_t> values) {
  Column c;
  c.name = std::move(column_name);
  c.unit = std::move(unit);
  c.type = ColumnType::kInt64;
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
  if (c == nullptr || c->type != ColumnType::kInt64) {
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

bool ObservationTable::IsValid(std::string* why) const {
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
      return fail(name + ": column '" + c.name + "' has " + std::to_string(c.size()) +
                  " rows, expected " + std::to_string(rows()) + " like '" + columns.front().name + "'");
    }
  }
  for (const auto& [key, value] : attributes) {
    (void)value;
    if (key.empty() || key == "columns") return fail(name + ": attribute name '" + key + "' is reserved or empty");
  }
  return true;
}

bool Array::IsValid(std::string* why) const {
  std::size_t n = 1;
  for (std::size_t d : shape) n *= d;
  if (n != size()) {
    if (why != nullptr) {
      *why = "array of " + std::to_string(size()) + " values does not match its shape (" +
             std::to_string(n) + " values)";
    }
    return false;
  }
  return true;
}

}  // namespace tumbler
