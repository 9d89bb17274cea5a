#include <catch2/catch.hpp>

#include "clients/run_report.h"

using namespace tcrl;

TEST_CASE("cart-pole is solved when the mean of the last 10 returns exceeds 490", "[report]") {
  clients::RunReport report("cartpole", "tc-dqn", 1);
  for (int i = 0; i < 9; ++i) report.add_episode(500, 500, 500 * (i + 1));
  CHECK_FALSE(report.solved());  // only 9 episodes
  report.add_episode(400, 400, 4900);  // mean 490: not above
  CHECK_FALSE(report.solved());
  for (int i = 0; i < 9; ++i) {
    report.add_episode(500, 500, 5400 + 500 * i);  // nine 500s and the 400: still 490
    CHECK_FALSE(report.solved());
  }
  report.add_episode(500, 500, 9900);  // the 400 has left the window
  CHECK(report.solved());
  CHECK(report.solved_at_step() == 9900);
  const auto summary = report.summary(10000, 1.0, {});
  CHECK(summary["solved"] == true);
  CHECK(summary["gym_solved"] == false);  // Gymnasium needs 100 episodes
  CHECK(summary["final_mean_return"] == 500.0);
  CHECK(summary["returns"].size() == 20);
}

TEST_CASE("the solve step is the end of the first episode that meets the rule", "[report]") {
  clients::RunReport report("cartpole", "dqn", 1);
  std::int64_t step = 0;
  for (int i = 0; i < 10; ++i) report.add_episode(495, 495, step += 495);
  CHECK(report.solved_at_step() == 4950);
  report.add_episode(10, 10, step += 10);
  CHECK(report.solved_at_step() == 4950);  // stays the first time
}

TEST_CASE("Gymnasium's rule needs a mean of 475 over 100 episodes", "[report]") {
  clients::RunReport report("cartpole", "dqn", 1);
  for (int i = 0; i < 100; ++i) report.add_episode(475, 475, 475 * (i + 1));
  const auto summary = report.summary(47500, 2.0, {{"updates", 7}});
  CHECK(summary["gym_solved"] == true);
  CHECK(summary["gym_solved_at_step"] == 47500);
  CHECK(summary["solved"] == false);
  CHECK(summary["updates"] == 7);
  CHECK(summary["env_steps_per_s"] == 23750.0);
}

TEST_CASE("pendulum uses tcrl's rule and has no Gymnasium threshold", "[report]") {
  clients::RunReport report("pendulum", "tc-ddpg", 1);
  for (int i = 0; i < 10; ++i) report.add_episode(-200, 200, 200 * (i + 1));
  CHECK(report.solved());  // >= -200
  CHECK(report.summary(2000, 1.0, {})["gym_solved"].is_null());
  report.set_eval_returns({-100, -200});
  CHECK(report.summary(2000, 1.0, {})["eval_mean_return"] == -150.0);
}
