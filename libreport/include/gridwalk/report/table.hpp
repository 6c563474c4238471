#pragma once
/// @file
/// Numeric CSV tables with a header row (the run folders' trace.csv, fig13_*.csv, ...).

#include <string>
#include <vector>

namespace gridwalk::report {

class Table {
 public:
  /// @throws InputError naming the file (and the line and column) when it is missing, empty, has
  /// no header, a row of the wrong length, or a field that is not a number.
  static Table read(const std::string& path);
  /// The values of a column.
  /// @throws InputError naming the file and the column when there is none of that name.
  const std::vector<double>& column(const std::string& name) const;
  bool has(const std::string& name) const;
  std::size_t rows() const { return rows_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::vector<std::string> names_;
  std::vector<std::vector<double>> columns_;
  std::size_t rows_ = 0;
};

}  // namespace gridwalk::report
