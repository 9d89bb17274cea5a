#include <catch2/catch.hpp>

#include <cmath>
#include <sstream>

#include "agents/config_fields.h"
#include "agents/input_scaler.h"

using namespace tcrl;

namespace {

agents::InputConfig running(int freeze_after = 0) {
  agents::InputConfig c;
  c.obs_scaling = agents::ObsScaling::running;
  c.obs_freeze_after = freeze_after;
  return c;
}

}  // namespace

TEST_CASE("running scaling standardises raw plant values computed in double", "[input]") {
  agents::InputScaler scaler(running(), 2);
  // 1e7 W with swings of a few watts, and a pressure near 1e5 Pa: float32 alone would round
  // away most of the first signal's variation.
  const double w[] = {1e7 + 1.0, 1e7 - 1.0, 1e7 + 3.0, 1e7 - 3.0};
  const double p[] = {1.0e5, 1.2e5, 0.8e5, 1.0e5};
  for (int i = 0; i < 4; ++i) scaler.observe(std::vector<double>{w[i], p[i]});
  CHECK(scaler.mean()[0] == Approx(1e7).epsilon(1e-15));
  CHECK(scaler.std()[0] == Approx(std::sqrt(5.0)).epsilon(1e-9));  // population std of ±1, ±3
  CHECK(scaler.std()[1] == Approx(std::sqrt(2e8)).epsilon(1e-9));
  const auto scaled = scaler.scale(std::vector<double>{1e7 + std::sqrt(5.0), 1.0e5});
  CHECK(scaled[0] == Approx(1.0f).epsilon(1e-6));
  CHECK(scaled[1] == Approx(0.0f).margin(1e-6));
  // Far outside what was seen: clipped to ±obs_clip.
  CHECK(scaler.scale(std::vector<double>{-1e20, 1e20}) == std::vector<float>{-10.0f, 10.0f});
}

TEST_CASE("running statistics stop changing once frozen", "[input]") {
  agents::InputScaler scaler(running(3), 1);
  for (double x : {1.0, 2.0, 3.0}) scaler.observe(std::vector<double>{x});
  CHECK(scaler.frozen());
  const auto mean = scaler.mean();
  scaler.observe(std::vector<double>{1000.0});
  CHECK(scaler.count() == 3);
  CHECK(scaler.mean() == mean);
}

TEST_CASE("declared ranges map to [-1, 1] and must have one bound per signal", "[input]") {
  agents::InputConfig c;
  c.obs_scaling = agents::ObsScaling::range;
  c.obs_low = {10.0, -5e6};
  c.obs_high = {30.0, 5e6};
  agents::InputScaler scaler(c, 2);
  CHECK(scaler.scale(std::vector<double>{10.0, 5e6}) == std::vector<float>{-1.0f, 1.0f});
  CHECK(scaler.scale(std::vector<double>{20.0, 0.0}) == std::vector<float>{0.0f, 0.0f});
  CHECK(scaler.scale(std::vector<double>{50.0, 0.0})[0] == 3.0f);  // beyond the range, within the clip
  CHECK_THROWS_AS(agents::InputScaler(c, 3), agents::ConfigError);
}

TEST_CASE("input settings are checked with the algorithm's config", "[input][config]") {
  auto field_of = [](const agents::Settings& settings) {
    agents::TcDdpgConfig c;
    try {
      agents::apply_settings(c, settings, "tc-ddpg");
    } catch (const agents::ConfigError& e) {
      return e.field();
    }
    return std::string("accepted");
  };
  CHECK(field_of({{"obs_scaling", std::string("range")}, {"obs_low", std::string("0,1")}, {"obs_high", std::string("1,2")}}) ==
        "accepted");
  CHECK(field_of({{"obs_scaling", std::string("range")}}) == "obs_low");  // no ranges
  CHECK(field_of({{"obs_scaling", std::string("range")}, {"obs_low", std::vector<double>{1}}, {"obs_high", std::vector<double>{1}}}) ==
        "obs_low");  // low not below high
  CHECK(field_of({{"obs_low", std::vector<double>{0}}, {"obs_high", std::vector<double>{1}}}) == "obs_low");  // not range
  CHECK(field_of({{"obs_scaling", std::string("zscore")}}) == "obs_scaling");
  CHECK(field_of({{"reward_scale", 0.0}}) == "reward_scale");
  CHECK(field_of({{"obs_low", std::string("1,nan")}}) == "obs_low");
}

TEST_CASE("an unscaled session is warned once of inputs far from order 1", "[input]") {
  agents::InputScaler plain(agents::InputConfig{}, 2);
  CHECK_FALSE(plain.check_unscaled(std::vector<double>{0.5, -20.0}, 1.0));
  const auto warning = plain.check_unscaled(std::vector<double>{0.5, 2500.0}, 1.0);
  REQUIRE(warning);
  CHECK_THAT(*warning, Catch::Matchers::Contains("observation 1 reached 2.5e+03") &&
                           Catch::Matchers::Contains("obs_scaling"));
  CHECK_FALSE(plain.check_unscaled(std::vector<double>{0.5, 2500.0}, 1.0));  // once
  agents::InputScaler scaled(running(), 1);
  CHECK_FALSE(scaled.check_unscaled(std::vector<double>{1e7}, 1.0));  // it scales: nothing to say
  const auto reward = agents::InputScaler(running(), 1).check_unscaled(std::vector<double>{1e7}, -4000.0);
  REQUIRE(reward);
  CHECK_THAT(*reward, Catch::Matchers::Contains("reward_scale"));
}

TEST_CASE("the running statistics survive a save and load exactly", "[input]") {
  agents::InputScaler a(running(), 2);
  for (int i = 0; i < 10; ++i) a.observe(std::vector<double>{1e7 + i * 0.1, -3.0 * i});
  std::stringstream bytes;
  nn::StateWriter out(bytes);
  a.save_state(out);
  agents::InputScaler b(running(), 2);
  nn::StateReader in(bytes);
  b.load_state(in);
  CHECK(b.count() == 10);
  CHECK(b.mean() == a.mean());
  CHECK(b.std() == a.std());
  agents::InputScaler wrong(running(), 3);
  std::stringstream again(bytes.str());
  nn::StateReader in2(again);
  CHECK_THROWS_AS(wrong.load_state(in2), std::runtime_error);
}
