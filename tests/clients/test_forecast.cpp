// A planning session's forecast from an env's: fitted to the plan's horizon, the last row
// repeated near the episode's end, and what a bundled plant forecasts is what it then does
// in its exogenous signals.
#include <catch2/catch.hpp>

#include "clients/forecast.h"
#include "envs/environment.h"

using namespace tcrl;

TEST_CASE("an env's forecast is fitted to the plan's horizon", "[clients][forecast]") {
  const std::vector<double> rows = {1, 10, 2, 20, 3, 30};  // three rows of two
  CHECK(clients::fitted_forecast(rows, 2, 2) == std::vector<double>{1, 10, 2, 20});
  CHECK(clients::fitted_forecast(rows, 2, 5) == std::vector<double>{1, 10, 2, 20, 3, 30, 3, 30, 3, 30});
  CHECK(clients::fitted_forecast({}, 2, 5).empty());   // the episode's last step: none
  CHECK(clients::fitted_forecast(rows, 0, 5).empty());  // a session that reads none
  CHECK_THROWS_AS(clients::fitted_forecast({1, 2, 3}, 2, 5), std::invalid_argument);
  // Told the episode's end, a plan reads the rows before it, unrepeated.
  CHECK(clients::fitted_forecast(rows, 2, 5, 4) == rows);
  CHECK(clients::fitted_forecast(rows, 2, 5, 2) == rows);  // one row is needed; the rest are allowed
  CHECK(clients::fitted_forecast(rows, 2, 2, 9) == std::vector<double>{1, 10, 2, 20});  // the end is past the horizon
  CHECK(clients::fitted_forecast({1, 10}, 2, 5, 3) == std::vector<double>{1, 10, 1, 10});  // a short one is repeated
}

TEST_CASE("a session's forecast shape comes from its settings", "[clients][forecast]") {
  const auto shape = clients::forecast_shape_of("mpc", {{"exogenous", std::vector<double>{2, 4}}, {"horizon", 12.0}});
  CHECK(shape.width == 2);
  CHECK(shape.horizon == 12);
  CHECK(clients::forecast_shape_of("mpc", {}).width == 0);  // it plans, with no forecast
  CHECK(clients::forecast_shape_of("mpc", {}).horizon > 0);
  CHECK(clients::forecast_shape_of("tc-dqn", {}).width == 0);
  CHECK(clients::forecast_shape_of("tc-dqn", {}).horizon == 0);
}

TEST_CASE("the cooling plant forecasts its price and hour exactly and its loads near", "[clients][forecast]") {
  auto env = envs::make_environment("cooling");
  const std::vector<int> exogenous = env->spec().exogenous;
  REQUIRE(exogenous == std::vector<int>{2, 3, 4, 5, 6});
  env->reset(std::uint64_t{5});
  for (int t = 0; t < 40; ++t) env->step({2, {0.0, 0.0}});
  const std::vector<double> forecast = env->forecast();
  REQUIRE(forecast.size() == (96 - 40 - 1) * exogenous.size());
  const std::vector<double> next = env->step({2, {0.0, 0.0}}).obs;
  for (std::size_t c = 0; c < exogenous.size(); ++c) {
    INFO("component " << exogenous[c]);
    const double tolerance = exogenous[c] <= 3 ? 5.0 : 1e-12;  // kW of load noise; the price and hour are known
    CHECK(forecast[c] == Approx(next[static_cast<std::size_t>(exogenous[c])]).margin(tolerance));
  }
  CHECK(envs::make_environment("cartpole")->forecast().empty());
}
