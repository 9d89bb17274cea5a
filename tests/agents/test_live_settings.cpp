// The configure op's agent half: the settings a live agent may change (learning on/off, the
// update ratio, the learning rates, the exploration schedule), that a change starts from
// where the agent is (no burst of owed gradient steps, exploration from its current value),
// that everything else is refused without changing anything, and that a checkpoint keeps it.
#include <catch2/catch.hpp>

#include <algorithm>
#include <sstream>

#include "acting_agent.h"
#include "agents/agent_factory.h"
#include "agents/ddpg_agent.h"
#include "agents/dqn_agent.h"
#include "agents/config_fields.h"
#include "agents/live_settings.h"
#include "agents/update_schedule.h"

using namespace tcrl;
using testing::feed;
using testing::weights;

namespace {

std::unique_ptr<agents::Agent> make(const std::string& algo, agents::Settings settings) {
  const auto kind = agents::find_algorithm(algo).first_kind();
  const agents::ActionSpace space = kind == agents::ActionKind::discrete ? agents::ActionSpace::discrete(3)
                                    : kind == agents::ActionKind::box   ? agents::ActionSpace::box({-2.0f}, {2.0f})
                                                                        : agents::ActionSpace{3, {-2.0f}, {2.0f}};
  return agents::make_agent({algo, 3, space, std::move(settings), 5});
}

double total_change(const std::vector<float>& before, const std::vector<float>& after) {
  double sum = 0.0;
  for (std::size_t i = 0; i < before.size(); ++i) sum += std::abs(static_cast<double>(after[i]) - before[i]);
  return sum;
}

std::string refusal(const std::string& algo, const agents::Settings& changes) {
  try {
    agents::check_live_settings(algo, changes);
  } catch (const agents::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("the gradient-step schedule counts from a restart and owes nothing while learning is off",
          "[agents][configure]") {
  agents::UpdateSchedule schedule;
  // A new schedule: 0.5 per env step from step learning_starts = 50 on, as before configure existed.
  CHECK(schedule.owed(49, 50, 16, 0.5f, 0) == 0);
  CHECK(schedule.owed(100, 50, 16, 0.5f, 0) == 25);  // steps 50..100: 51 * 0.5
  CHECK(schedule.owed(100, 50, 16, 0.5f, 20) == 5);
  // A new ratio at env step 100, with 5 steps still owed: those stay owed, no more for the past.
  schedule.restart(100, 20, 5);
  CHECK(schedule.owed(100, 50, 16, 2.0f, 20) == 5);
  CHECK(schedule.owed(110, 50, 16, 2.0f, 20) == 25);
  CHECK(schedule.owed(110, 50, 16, 2.0f, 45) == 0);
  // Off: nothing, however many env steps pass. On again at 200: counting starts there.
  schedule.set_learning(false, 150, 45);
  CHECK(!schedule.learning());
  CHECK(schedule.owed(200, 50, 16, 2.0f, 45) == 0);
  schedule.set_learning(true, 200, 45);
  CHECK(schedule.owed(200, 50, 16, 2.0f, 45) == 0);
  CHECK(schedule.owed(203, 50, 16, 2.0f, 45) == 6);
  // A restart before learning_starts changes nothing about when learning begins.
  agents::UpdateSchedule early;
  early.restart(10, 0, 0);
  CHECK(early.owed(49, 50, 16, 1.0f, 0) == 0);
  CHECK(early.owed(50, 50, 16, 1.0f, 0) == 1);
}

TEST_CASE("a live agent's update ratio and learning switch change from where it is", "[agents][configure]") {
  for (const std::string algo : {"tc-dqn", "ddpg"}) {
    INFO(algo);
    auto agent = make(algo, {{"learning_starts", 50.0}, {"batch", 16.0}});
    feed(*agent, 100, 1);
    CHECK(agent->stats().gradient_steps == 51);
    CHECK(agent->stats().learning);

    agent->reconfigure({{"updates_per_step", 2.0}}, 100);
    CHECK(agent->gradient_steps_due() == 0);  // not 2 * 51 for the steps already learned from
    feed(*agent, 10, 2);
    CHECK(agent->stats().gradient_steps == 51 + 20);

    agent->set_learning(false);
    const auto frozen = agent->stats();
    feed(*agent, 30, 3);
    const auto off = agent->stats();
    CHECK(!off.learning);
    CHECK(off.gradient_steps == frozen.gradient_steps);
    CHECK(off.env_steps == frozen.env_steps + 30);
    CHECK(off.replay_size == frozen.replay_size + 30);  // transitions are still kept

    agent->set_learning(true);
    CHECK(agent->gradient_steps_due() == 0);  // nothing owed for the time off
    feed(*agent, 5, 4);
    CHECK(agent->stats().gradient_steps == frozen.gradient_steps + 10);
    CHECK(agent->stats().learning);
  }
}

TEST_CASE("a new learning rate scales the next optimiser step, the moments staying", "[agents][configure]") {
  const agents::Settings settings = {{"learning_starts", 50.0}, {"batch", 16.0}};
  auto a = make("dqn", settings), b = make("dqn", settings);
  feed(*a, 100, 1);
  feed(*b, 100, 1);
  const auto& qa = dynamic_cast<agents::DqnAgent&>(*a).online_net();
  const auto& qb = dynamic_cast<agents::DqnAgent&>(*b).online_net();
  REQUIRE(weights(qa) == weights(qb));
  const agents::Settings applied = b->reconfigure({{"lr", 1.5e-4}}, 100);
  CHECK(applied == agents::Settings{{"lr", 1.5e-4}});
  const auto before = weights(qa);
  feed(*a, 1, 2);
  feed(*b, 1, 2);
  // The same batch and Adam moments: each weight moves a tenth as far.
  CHECK(total_change(before, weights(qb)) == Approx(0.1 * total_change(before, weights(qa))).epsilon(1e-3));
}

TEST_CASE("a new exploration schedule starts now, from the current value unless given", "[agents][configure]") {
  auto agent = make("dqn", {{"eps_decay_steps", 100.0}, {"learning_starts", 1000.0}});
  auto& dqn = dynamic_cast<agents::DqnAgent&>(*agent);
  feed(*agent, 50, 1);
  CHECK(dqn.epsilon() == Approx(0.525));
  const agents::Settings applied = agent->reconfigure({{"eps_end", 0.0}, {"eps_decay_steps", 10.0}}, 50);
  CHECK(std::get<double>(applied.at("eps_start")) == Approx(0.525));
  CHECK(dqn.epsilon() == Approx(0.525));
  feed(*agent, 5, 2);
  CHECK(dqn.epsilon() == Approx(0.2625));
  feed(*agent, 5, 3);
  CHECK(dqn.epsilon() == 0.0f);
  // A given start is taken as it is.
  agent->reconfigure({{"eps_start", 0.3}, {"eps_end", 0.1}}, 60);
  CHECK(dqn.epsilon() == Approx(0.3));
  CHECK(agent->stats().epsilon == Approx(0.3));

  // The policy explores as the agent says once published: with epsilon 0, exploring is greedy.
  agent->reconfigure({{"eps_start", 0.0}, {"eps_end", 0.0}}, 60);
  auto policy = agent->make_policy(9);
  agents::ActorSlot stream;
  nn::Rng rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 200; ++i) {
    const std::vector<double> obs = {u(rng), u(rng), u(rng)};
    CHECK(policy->act({.obs = obs, .explore = true, .env_steps = 60}, stream).discrete == policy->act({.obs = obs, .explore = false, .env_steps = 60}, stream).discrete);
  }
}

TEST_CASE("DDPG noise decays linearly to noise_sigma_end, and a live change restarts it", "[agents][configure]") {
  auto agent = make("ddpg", {{"noise_sigma", 0.2}, {"noise_sigma_end", 0.0}, {"noise_decay_steps", 100.0},
                             {"learning_starts", 10.0}, {"batch", 8.0}});
  CHECK(*agent->stats().noise_scale == Approx(0.4));  // 0.2 half-ranges of a box of half-range 2
  feed(*agent, 50, 1);
  CHECK(*agent->stats().noise_scale == Approx(0.2));
  feed(*agent, 60, 2);
  CHECK(*agent->stats().noise_scale == 0.0f);

  // Without noise, exploring acts greedily (past the warm-up).
  auto policy = agent->make_policy(9);
  agents::ActorSlot stream;
  nn::Rng rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 50; ++i) {
    const std::vector<double> obs = {u(rng), u(rng), u(rng)};
    CHECK(policy->act({.obs = obs, .explore = true, .env_steps = 110}, stream).continuous == policy->act({.obs = obs, .explore = false, .env_steps = 110}, stream).continuous);
  }

  // A constant scale from now on: noise_sigma_end none.
  const auto applied = agent->reconfigure({{"noise_sigma", 0.3}, {"noise_sigma_end", std::string("none")}}, 110);
  CHECK(applied.size() == 2);
  feed(*agent, 100, 3);
  CHECK(*agent->stats().noise_scale == Approx(0.6));
  agent->publish(*policy);
  int differ = 0;
  for (int i = 0; i < 50; ++i) {
    const std::vector<double> obs = {u(rng), u(rng), u(rng)};
    differ += policy->act({.obs = obs, .explore = true, .env_steps = 210}, stream).continuous != policy->act({.obs = obs, .explore = false, .env_steps = 210}, stream).continuous;
  }
  CHECK(differ > 40);
}

TEST_CASE("a hybrid session's live settings go to the head their prefix names", "[agents][configure]") {
  auto agent = make("tc-hybrid", {{"dqn_eps_decay_steps", 100.0}, {"dqn_learning_starts", 1000.0},
                                  {"ddpg_learning_starts", 1000.0}});
  feed(*agent, 50, 1);
  const auto applied = agent->reconfigure({{"dqn_eps_end", 0.0}, {"ddpg_noise_sigma", 0.5}}, 50);
  CHECK(std::get<double>(applied.at("dqn_eps_start")) == Approx(0.525));
  CHECK(std::get<double>(applied.at("ddpg_noise_sigma")) == 0.5);
  CHECK(applied.count("ddpg_noise_sigma_end") == 0);
  CHECK(*agent->stats().noise_scale == Approx(1.0));
  CHECK(*agent->stats().epsilon == Approx(0.525));
  CHECK_THROWS_AS(agent->reconfigure({{"lr", 0.1}}, 50), agents::ConfigError);
  agent->set_learning(false);
  CHECK(!agent->stats().learning);
}

TEST_CASE("settings that cannot change live are refused, saying why, and a bad value changes nothing",
          "[agents][configure]") {
  CHECK_THAT(refusal("tc-dqn", {{"hidden", std::string("8")}}), Catch::Contains("built with these widths"));
  CHECK_THAT(refusal("ddpg", {{"replay_capacity", 10.0}}), Catch::Contains("replay buffer"));
  CHECK_THAT(refusal("dqn", {{"reward_scale", 0.1}}), Catch::Contains("scaled with it"));
  CHECK_THAT(refusal("tc-dqn", {{"gamma", 0.9}}), Catch::Contains("learning rule"));
  CHECK_THAT(refusal("tc-dqn", {{"gamma", 0.9}}), Catch::Contains("A live session takes: learning, lr, updates_per_step"));
  CHECK_THAT(refusal("ddpg", {{"lr", 0.1}}), Catch::Contains("unknown setting 'lr' for ddpg") &&
                                                 Catch::Contains("actor_lr, critic_lr"));
  CHECK_THAT(refusal("dqn", {{"updates_per_stp", 2.0}}), Catch::Contains("(did you mean updates_per_step?)"));
  CHECK_THAT(refusal("tc-hybrid", {{"dqn_hidden", std::string("8")}}), Catch::Contains("dqn_hidden cannot change"));
  CHECK_THAT(refusal("dqn", {{"learning", 1.0}}), Catch::Contains("learning must be true or false"));
  CHECK_THAT(refusal("dqn", {}), Catch::Contains("settings is empty"));
  CHECK(refusal("tc-hybrid", {{"learning", false}, {"dqn_lr", 0.1}, {"ddpg_noise_decay_steps", 5.0}}).empty());

  auto agent = make("dqn", {{"eps_decay_steps", 100.0}, {"learning_starts", 1000.0}});
  auto& dqn = dynamic_cast<agents::DqnAgent&>(*agent);
  feed(*agent, 50, 1);
  CHECK_THROWS_AS(agent->reconfigure({{"eps_end", 0.0}, {"eps_decay_steps", 10.0}, {"lr", -1.0}}, 50),
                  agents::ConfigError);
  CHECK_THROWS_AS(agent->reconfigure({{"hidden", std::string("8")}}, 50), agents::ConfigError);
  feed(*agent, 10, 2);
  CHECK(dqn.epsilon() == Approx(1.0 - 0.6 * 0.95));  // the old schedule runs on
  // A start below the end is refused, and the message says where the start came from.
  try {
    agent->reconfigure({{"eps_end", 0.9}}, 60);
    FAIL("eps_end above the current epsilon was taken");
  } catch (const agents::ConfigError& e) {
    CHECK_THAT(std::string(e.what()), Catch::Contains("eps_start is the current value"));
  }
}

TEST_CASE("a configured agent's checkpoint keeps its learning switch and schedules", "[agents][configure][checkpoint]") {
  for (const std::string algo : {"tc-dqn", "ddpg", "hybrid"}) {
    INFO(algo);
    const bool hybrid = algo == "hybrid";
    const std::string p = hybrid ? "dqn_" : "";
    agents::Settings settings = {{p + "learning_starts", 50.0}, {p + "batch", 16.0}};
    if (hybrid) settings.merge(agents::Settings{{"ddpg_learning_starts", 50.0}, {"ddpg_batch", 16.0}});
    auto original = make(algo, settings);
    feed(*original, 100, 1);
    const agents::Settings changes =
        algo == "ddpg" ? agents::Settings{{"updates_per_step", 2.0}, {"noise_sigma_end", 0.0}}
                       : agents::Settings{{p + "updates_per_step", 2.0}, {p + "eps_end", 0.0}, {p + "eps_decay_steps", 40.0}};
    // The restored agent is built from its settings as they were when saved, as a session's is.
    agents::Settings saved_settings = settings;
    for (const auto& [k, v] : original->reconfigure(changes, 100)) saved_settings[k] = v;
    feed(*original, 30, 2);
    original->set_learning(false);
    feed(*original, 20, 3);
    std::stringstream state;
    nn::StateWriter writer(state);
    original->save_state(writer);
    auto restored = make(algo, saved_settings);
    nn::StateReader reader(state);
    restored->load_state(reader);
    CHECK(!restored->stats().learning);
    CHECK(restored->stats().epsilon == original->stats().epsilon);
    CHECK(restored->stats().noise_scale == original->stats().noise_scale);
    original->set_learning(true);
    restored->set_learning(true);
    feed(*original, 25, 4);
    feed(*restored, 25, 4);
    const auto a = original->stats(), b = restored->stats();
    CHECK(b.gradient_steps == a.gradient_steps);
    CHECK(b.last_td_loss == a.last_td_loss);
    CHECK(b.epsilon == a.epsilon);
    CHECK(b.noise_scale == a.noise_scale);
  }
}

TEST_CASE("a state from before format 6 restores as learning, never configured", "[agents][configure][checkpoint]") {
  auto original = make("tc-dqn", {{"learning_starts", 50.0}, {"batch", 16.0}});
  feed(*original, 100, 1);
  std::stringstream state;
  nn::StateWriter writer(state);
  original->save_state(writer);
  // Format 5 ended where format 6 appends the live state: one u64 and three i64.
  const std::string bytes = state.str();
  std::stringstream old(bytes.substr(0, bytes.size() - 32));
  auto restored = make("tc-dqn", {{"learning_starts", 50.0}, {"batch", 16.0}});
  nn::StateReader reader(old, 5);
  restored->load_state(reader);
  CHECK(restored->stats().learning);
  CHECK(restored->stats().gradient_steps == 51);
  CHECK(restored->gradient_steps_due() == 0);
  CHECK(restored->stats().epsilon == original->stats().epsilon);
}

TEST_CASE("each setting's row says whether it is live, and a fixed one why", "[agents][configure]") {
  for (const auto& algorithm : agents::algorithms()) {
    INFO(algorithm.name);
    std::vector<std::string> live = {"learning"};
    for (const agents::FieldDescription& field : agents::describe_config(algorithm.name, {})) {
      INFO(field.name);
      if (field.live) {
        live.push_back(field.name);
        CHECK(field.fixed_because.empty());
      } else {
        CHECK_FALSE(field.fixed_because.empty());
        // configure refuses it with its row's reason.
        CHECK_THROWS_WITH(agents::check_live_settings(algorithm.name, {{field.name, std::string("1")}}),
                          Catch::Matchers::Contains(field.fixed_because));
      }
    }
    CHECK(agents::live_setting_names(algorithm.name) == live);
  }
  // The hybrid's heads keep their rows' liveness under their prefixes.
  const auto hybrid = agents::live_setting_names("tc-hybrid");
  for (const char* name : {"dqn_lr", "dqn_eps_end", "ddpg_actor_lr", "ddpg_noise_sigma", "ddpg_updates_per_step"}) {
    CHECK(std::find(hybrid.begin(), hybrid.end(), name) != hybrid.end());
  }
}
