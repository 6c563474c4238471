#include "gridwalk/report/table.hpp"

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "gridwalk/core/error.hpp"

namespace gridwalk::report {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::stringstream s(line);
  while (std::getline(s, field, ',')) out.push_back(field);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

}  // namespace

Table Table::read(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open (missing or unreadable)");
  Table t;
  t.path_ = path;
  std::string line;
  if (!std::getline(in, line) || line.empty()) throw InputError(path + ": empty (no header row)");
  if (line.back() == '\r') line.pop_back();
  t.names_ = split(line);
  t.columns_.resize(t.names_.size());
  for (std::size_t lineno = 2; std::getline(in, line); ++lineno) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string> fields = split(line);
    if (fields.size() != t.names_.size())
      throw InputError(path + ":" + std::to_string(lineno) + ": " + std::to_string(fields.size()) +
                       " fields (the header has " + std::to_string(t.names_.size()) + ")");
    for (std::size_t c = 0; c < fields.size(); ++c) {
      const char* begin = fields[c].c_str();
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(begin, &end);
      if (end == begin || *end != '\0' || errno == ERANGE)
        throw InputError(path + ":" + std::to_string(lineno) + ": " + t.names_[c] + " = '" +
                         fields[c] + "' (not a number)");
      t.columns_[c].push_back(v);
    }
    ++t.rows_;
  }
  return t;
}

bool Table::has(const std::string& name) const {
  for (const std::string& n : names_)
    if (n == name) return true;
  return false;
}

const std::vector<double>& Table::column(const std::string& name) const {
  for (std::size_t c = 0; c < names_.size(); ++c)
    if (names_[c] == name) return columns_[c];
  throw InputError(path_ + ": no column " + name);
}

}  // namespace gridwalk::report
