#include "clients/fmu/fmu_simulate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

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

// The inputs' time series, read from a CSV file.
struct InputTable {
  std::vector<const ScalarVariable*> variables;
  std::vector<double> times;
  std::vector<std::vector<double>> rows;

  // The value of input k at time t: linear between rows for a continuous Real, else the
  // last row at or before t (the later of rows with the same time).
  double value(std::size_t k, double t) const {
    // times go forward (read_inputs checks): the first row after t, found by bisection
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
};

InputTable read_inputs(const std::filesystem::path& path, const ModelDescription& d) {
  const std::string where = path.string();
  std::ifstream in(path);
  if (!in) throw std::runtime_error(where + ": cannot read the inputs file");
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(where + ": is empty; it needs a header: time,NAME,...");
  const std::vector<std::string> header = split_csv_line(line);
  if (header.empty() || header[0] != "time") throw std::runtime_error(where + ":1: the first column must be time");
  InputTable table;
  std::vector<std::size_t> columns;
  std::vector<std::string> skipped;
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

void apply_inputs(FmuInstance& instance, const std::optional<InputTable>& inputs, double t) {
  if (!inputs) return;
  for (std::size_t k = 0; k < inputs->variables.size(); ++k) instance.set(*inputs->variables[k], inputs->value(k, t));
}

void write_row(std::ofstream& out, double t, const std::vector<double>& values, const std::vector<const ScalarVariable*>& vars) {
  char cell[64];
  std::snprintf(cell, sizeof cell, "%.17g", t);
  out << cell;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (vars[i]->type == VariableType::real) {
      std::snprintf(cell, sizeof cell, "%.17g", values[i]);
    } else {
      std::snprintf(cell, sizeof cell, "%lld", static_cast<long long>(values[i]));
    }
    out << ',' << cell;
  }
  out << '\n';
}

}  // namespace

SimulationReport simulate(FmuPackage& package, const SimulationPlan& plan, const FmuLogSink& sink) {
  const ModelDescription& d = package.description();
  const double start = d.start_time.value_or(0.0);
  SimulationReport report;
  report.stop_time = plan.stop_time ? *plan.stop_time : d.stop_time.value_or(1.0);
  report.step = plan.step ? *plan.step : d.step_size.value_or((report.stop_time - start) / 500.0);
  if (!(report.step > 0)) throw std::runtime_error("--step must be positive");
  if (!(report.stop_time > start)) {
    throw std::runtime_error("--stop-time " + std::to_string(report.stop_time) + " is not after the start time " +
                             std::to_string(start));
  }
  std::optional<InputTable> inputs;
  if (plan.inputs) inputs = read_inputs(*plan.inputs, d);
  std::vector<const ScalarVariable*> outputs;
  for (const auto& v : d.variables) {
    if (v.causality != "output") continue;
    if (v.numeric()) {
      outputs.push_back(&v);
      report.columns.push_back(v.name);
    } else {
      report.skipped.push_back(v.name);
    }
  }
  std::ofstream out(plan.output);
  if (!out) throw std::runtime_error(plan.output.string() + ": cannot write the output file");
  out << "time";
  for (const auto* v : outputs) out << ',' << v->name;
  out << '\n';

  auto instance = package.instantiate(sink);
  instance->setup_experiment(start, report.stop_time);
  instance->enter_initialization_mode();
  apply_inputs(*instance, inputs, start);
  instance->exit_initialization_mode();
  std::vector<double> values;
  instance->get(outputs, values);
  write_row(out, start, values, outputs);
  const long steps = std::lround(std::ceil((report.stop_time - start) / report.step - 1e-9));
  for (long k = 0; k < steps; ++k) {
    const double t = start + static_cast<double>(k) * report.step;
    const double next = std::min(start + static_cast<double>(k + 1) * report.step, report.stop_time);
    const double h = next - t;
    apply_inputs(*instance, inputs, t);
    const fmi2Status status = instance->do_step(t, h);
    if (status == fmi2Discard && instance->model_terminated()) {  // the model ended the run, as fmusim stops
      instance->get(outputs, values);
      write_row(out, next, values, outputs);
      ++report.steps;
      report.stop_time = next;
      report.ended_by_model = true;
      break;
    }
    if (status != fmi2OK && status != fmi2Warning) {
      throw std::runtime_error(package.where() + ": fmi2DoStep at t = " + std::to_string(t) + " returned " +
                               status_name(status) + instance->recent_messages());
    }
    instance->get(outputs, values);
    write_row(out, next, values, outputs);
    ++report.steps;
  }
  instance->terminate();
  if (!out) throw std::runtime_error(plan.output.string() + ": writing failed");
  return report;
}

}  // namespace tcrl::fmu
