#include "clients/fmu/fmu_simulate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "clients/fmu/input_series.h"

namespace tcrl::fmu {
namespace {

void apply_inputs(FmuInstance& instance, const std::optional<InputSeries>& inputs, double t) {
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
  std::optional<InputSeries> inputs;
  if (plan.inputs) inputs = read_input_series(*plan.inputs, d);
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
