// The target update: hard copies on schedule or at episode ends, none lost to a dropped step.
#include <catch2/catch.hpp>

#include "agents/agent_factory.h"
#include "agents/target_update.h"

using namespace tcrl;

namespace {

bool same_weights(const nn::Mlp& a, const nn::Mlp& b) {
  const auto pa = a.parameters(), pb = b.parameters();
  for (std::size_t i = 0; i < pa.size(); ++i) {
    if (pa[i]->value != pb[i]->value) return false;
  }
  return true;
}

struct Nets {
  nn::Rng rng{3};
  nn::Mlp online{{3, {4}, 2}, 1, rng};
  nn::Mlp target{{3, {4}, 2}, 1, rng};
};

// One gradient step of the schedule: counts it, then lets the updater act.
void step(agents::TargetUpdater& updater, bool applied, Nets& nets, agents::AgentStats& stats) {
  ++stats.gradient_steps;
  updater.after_step(applied, 0.0f, nets.online, nets.target, stats);
}

}  // namespace

TEST_CASE("a hard copy that falls due on a dropped step is taken at the next applied step", "[agents][target]") {
  Nets nets;
  agents::TargetUpdater updater({agents::TargetUpdate::hard, 5, 0.005f, std::nullopt});
  agents::AgentStats stats;
  for (int i = 0; i < 4; ++i) step(updater, true, nets, stats);
  CHECK_FALSE(same_weights(nets.online, nets.target));
  step(updater, false, nets, stats);  // step 5: due, but dropped
  CHECK(stats.target_updates == 0);
  CHECK(updater.copy_owed());
  CHECK_FALSE(same_weights(nets.online, nets.target));
  step(updater, false, nets, stats);  // still dropped: still owed
  CHECK(updater.copy_owed());
  step(updater, true, nets, stats);  // step 7: taken
  CHECK(stats.target_updates == 1);
  CHECK_FALSE(updater.copy_owed());
  CHECK(same_weights(nets.online, nets.target));
  for (int i = 0; i < 3; ++i) step(updater, true, nets, stats);  // step 10 keeps the schedule
  CHECK(stats.target_updates == 2);
}

TEST_CASE("the episode rule copies after the step that follows each episode end", "[agents][target]") {
  Nets nets;
  agents::TargetUpdater updater({agents::TargetUpdate::episode, 5, 0.005f, std::nullopt});
  agents::AgentStats stats;
  for (int i = 0; i < 12; ++i) step(updater, true, nets, stats);  // the period does not apply
  CHECK(stats.target_updates == 0);
  updater.episode_ended();
  updater.episode_ended();  // two ends before one step: one copy
  step(updater, true, nets, stats);
  CHECK(stats.target_updates == 1);
  CHECK(same_weights(nets.online, nets.target));
  step(updater, true, nets, stats);
  CHECK(stats.target_updates == 1);
}

TEST_CASE("the gate's refusal of an owed copy is counted and the copy is not retried", "[agents][target]") {
  Nets nets;
  agents::TargetUpdater updater({agents::TargetUpdate::hard, 2, 0.005f, 0.5f});
  agents::AgentStats stats;
  ++stats.gradient_steps;
  updater.after_step(true, 1.0f, nets.online, nets.target, stats);
  ++stats.gradient_steps;
  updater.after_step(true, 1.0f, nets.online, nets.target, stats);  // due, L_TC 1 > eta 0.5
  CHECK(stats.skipped_target_updates == 1);
  CHECK_FALSE(updater.copy_owed());
  ++stats.gradient_steps;
  updater.after_step(true, 0.1f, nets.online, nets.target, stats);
  CHECK(stats.target_updates == 0);
}

TEST_CASE("agents take a target copy that fell due while their loss overflowed", "[agents][target]") {
  for (const std::string algo : {"tc-dqn", "tc-ddpg"}) {
    INFO(algo);
    const bool discrete = algo == "tc-dqn";
    auto agent = agents::make_agent(
        {algo, 3, discrete ? agents::ActionSpace::discrete(2) : agents::ActionSpace::box({-1.0f}, {1.0f}),
         {{"learning_starts", 4.0}, {"batch", 4.0}, {"replay_capacity", 4.0}, {"target_every", 6.0}},
         1});
    const std::vector<float> obs = {0.1f, 0.2f, 0.3f};
    const agents::Action action = discrete ? agents::Action{1, {}} : agents::Action{-1, {0.5f}};
    auto feed = [&](float reward) {
      agent->observe({obs, action, reward, obs, false, false});
      agent->train_due();
    };
    for (int i = 0; i < 9; ++i) feed(3.0e38f);  // gradient steps 1-6 all overflow; step 6 owes a copy
    REQUIRE(agent->stats().gradient_steps == 6);
    CHECK(agent->stats().nonfinite_steps == 6);
    CHECK(agent->stats().target_updates == 0);
    for (int i = 0; i < 4; ++i) feed(1.0f);  // steps 7-10; by step 10 the buffer holds only good ones
    const auto s = agent->stats();
    CHECK(s.gradient_steps == 10);
    CHECK(s.nonfinite_steps < 10);
    CHECK(s.target_updates == 1);  // the copy due at step 6, taken at the first good step
  }
}

TEST_CASE("target_update episode copies the Q-network after each episode end", "[agents][target]") {
  auto agent = agents::make_agent({"dqn", 3, agents::ActionSpace::discrete(2),
                                   {{"learning_starts", 20.0}, {"batch", 16.0}, {"target_update", std::string("episode")}},
                                   2});
  const std::vector<float> obs = {0.1f, 0.2f, 0.3f};
  for (int t = 0; t < 120; ++t) {
    agent->observe({obs, agents::Action{t % 2, {}}, 1.0f, obs, t % 17 == 16, false});
    agent->train_due();
  }
  // Ends at t = 16 (before learning: one copy owed, taken at the first step), 33, 50, ..., 118.
  CHECK(agent->stats().target_updates == 7);
}
