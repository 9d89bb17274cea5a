#include "clients/fmu/input_series.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>

#include "agents/settings.h"

namespace tcrl::fmu {
namespace {

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      cells.push_back(cell);
      cell.clear();
    } else if (c != '\r') {
      cell += c;
    }
  }
  cells.push_back(cell);
  return cells;
}

double parse_cell(const std::string& cell, const std::string& where) {
  if (cell == "true") return 1.0;
  if (cell == "false") return 0.0;
  char* end = nullptr;
  const double value = std::strtod(cell.c_str(), &end);
  if (cell.empty() || end == cell.c_str() || *end != '\0' || !std::isfinite(value)) {
    throw std::runtime_error(where + ": \"" + cell + "\" is not a number");
  }
  return value;
}

}  // namespace

double InputSeries::value(std::size_t k, double t) const {
  // times go forward (read_input_series checks): the first row after t, found by bisection
  const std::size_t after =
      static_cast<std::size_t>(std::upper_bound(times.begin(), times.end(), t + 1e-12) - times.begin());
  if (after == 0) return rows.front()[k];
  const std::size_t at = after - 1;
  const ScalarVariable& v = *variables[k];
  if (after == times.size() || v.type != VariableType::real || v.variability != "continuous" ||
      times[after] <= times[at]) {
    return rows[at][k];
  }
  const double w = (t - times[at]) / (times[after] - times[at]);
  return rows[at][k] + w * (rows[after][k] - rows[at][k]);
}

InputSeries read_input_series(const std::filesystem::path& path, const ModelDescription& d) {
  const std::string where = path.string();
  std::ifstream in(path);
  if (!in) throw std::runtime_error(where + ": cannot read the file");
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(where + ": is empty; it needs a header: time,NAME,...");
  const std::vector<std::string> header = split_csv_line(line);
  if (header.empty() || header[0] != "time") throw std::runtime_error(where + ":1: the first column must be time");
  InputSeries table;
  std::vector<std::size_t> columns;
  for (std::size_t c = 1; c < header.size(); ++c) {
    const ScalarVariable* v = d.find(header[c]);
    if (v == nullptr) {
      throw std::runtime_error(where + ":1: column " + header[c] + " names no variable of the FMU (near: " +
                               agents::join(d.near_names(header[c]), ", ") + ")");
    }
    if (v->causality != "input") {
      throw std::runtime_error(where + ":1: column " + header[c] + " is a " + v->causality + ", not an input");
    }
    if (!v->numeric()) continue;  // String inputs are not set
    table.variables.push_back(v);
    columns.push_back(c);
  }
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> cells = split_csv_line(line);
    const std::string at = where + ":" + std::to_string(number);
    if (cells.size() != header.size()) {
      throw std::runtime_error(at + ": has " + std::to_string(cells.size()) + " cells, the header " +
                               std::to_string(header.size()));
    }
    const double t = parse_cell(cells[0], at + " time");
    if (!table.times.empty() && t < table.times.back()) throw std::runtime_error(at + ": time goes backwards");
    std::vector<double> row;
    for (std::size_t c : columns) row.push_back(parse_cell(cells[c], at + " " + header[c]));
    table.times.push_back(t);
    table.rows.push_back(std::move(row));
  }
  if (table.rows.empty()) throw std::runtime_error(where + ": has a header and no rows");
  return table;
}

}  // namespace tcrl::fmu
