// How the report names its inputs: relative to the report's folder, or by file name.
#include <string>

#include "tumbler/report/report.h"

namespace tumbler::report {
namespace {

namespace fs = std::filesystem;

fs::path Normal(const fs::path& p) {
  std::error_code ec;
  const fs::path a = fs::absolute(p, ec);
  return (ec ? p : a).lexically_normal();
}

// Characters that end a path token in free text.
bool Ends(char c) {
  switch (c) {
    case ' ':
    case '\t':
    case '\n':
    case '\r':
    case '"':
    case '\'':
    case '<':
    case '>':
    case ',':
    case ';':
    case '|':
    case '(':
    case ')':
    case '[':
    case ']':
    case '`':
      return true;
    default:
      return false;
  }
}

// Characters after which a '/' starts a path token (not "m/s" or "1/T").
bool Starts(char c) { return Ends(c) || c == '=' || c == ':'; }

}  // namespace

PathNamer::PathNamer(fs::path report_dir) : dir_(Normal(report_dir.empty() ? fs::path(".") : report_dir)) {}

std::string PathNamer::Name(const fs::path& p) const {
  if (p.empty()) return "";
  const fs::path a = Normal(p);
  const fs::path rel = a.lexically_relative(dir_);
  if (!rel.empty() && *rel.begin() != "..") return rel.generic_string();
  return a.filename().string();
}

std::string PathNamer::Scrub(const std::string& text) const {
  std::string out;
  out.reserve(text.size());
  std::size_t i = 0;
  while (i < text.size()) {
    if (text[i] == '/' && (i == 0 || Starts(text[i - 1]))) {
      std::size_t j = i;
      while (j < text.size() && !Ends(text[j])) ++j;
      std::string token = text.substr(i, j - i);
      // A sentence's full stop or colon after the path is not part of it.
      std::string tail;
      while (!token.empty() && (token.back() == '.' || token.back() == ':')) {
        tail.insert(tail.begin(), token.back());
        token.pop_back();
      }
      // Only a path of this machine (it, or its folder, exists): "/observations/passes" is a
      // dataset in an HDF5 file, not a file.
      std::error_code ec;
      const fs::path tp(token);
      if (token.find('/', 1) != std::string::npos && (fs::exists(tp, ec) || fs::is_directory(tp.parent_path(), ec))) {
        out += Name(token) + tail;
        i = j;
        continue;
      }
    }
    out += text[i];
    ++i;
  }
  return out;
}

}  // namespace tumbler::report
