#include "clients/forecast.h"

#include "agents/acting.h"
#include "agents/agent_factory.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace tcrl::clients {

ForecastShape forecast_shape_of(const std::string& algo, const agents::Settings& settings) {
  const std::vector<agents::FieldDescription> fields = agents::describe_config(algo, settings);
  const agents::FieldDescription* exogenous = agents::find_field(fields, "exogenous");
  const agents::FieldDescription* horizon = agents::find_field(fields, "horizon");
  if (exogenous == nullptr || horizon == nullptr) return {};
  const std::size_t width =
      exogenous->value.empty()
          ? 0
          : 1 + static_cast<std::size_t>(std::count(exogenous->value.begin(), exogenous->value.end(), ','));
  return {width, static_cast<std::size_t>(std::stoul(horizon->value))};
}

std::vector<double> fitted_forecast(std::vector<double> rows, std::size_t width, std::size_t horizon,
                                    std::int64_t steps_left) {
  if (width == 0 || rows.empty()) return {};
  if (rows.size() % width != 0) {
    throw std::invalid_argument("a forecast of " + std::to_string(rows.size()) + " values is not rows of " +
                                std::to_string(width));
  }
  // A plan to the episode's end reads the rows before it; one to the horizon, all of them.
  const auto planned = static_cast<std::size_t>(agents::plan_steps(static_cast<int>(horizon), steps_left));
  const std::size_t wanted = planned < horizon ? planned - 1 : horizon;
  rows.resize(std::min(rows.size(), width * horizon));
  const std::vector<double> last(rows.end() - static_cast<std::ptrdiff_t>(width), rows.end());
  while (rows.size() < width * wanted) rows.insert(rows.end(), last.begin(), last.end());
  return rows;
}

}  // namespace tcrl::clients
