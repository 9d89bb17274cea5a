// The guard rails on their own: each limit and each fallback rule, and the config's checks.
#include <catch2/catch.hpp>

#include "service/guards.h"

using namespace tcrl;
using service::GuardConfig;
using service::GuardState;
using Catch::Matchers::Contains;

namespace {

const agents::ActionSpace kHybrid{5, {-1.0f, 0.0f}, {1.0f, 10.0f}};

GuardConfig parsed(const nlohmann::json& json) { return service::parse_guards(json, 3, kHybrid); }

agents::Action action(int k, std::vector<float> values) {
  agents::Action a;
  a.discrete = k;
  a.continuous = std::move(values);
  return a;
}

// One step as Session::step runs it: what the plant received last is noted, then the guards decide.
service::GuardDecision step(const GuardConfig& g, GuardState& state, std::vector<double> obs, agents::Action proposal) {
  if (state.last_applied) service::note_applied(state, *state.last_applied);
  return service::guard(g, state, obs, std::move(proposal));
}

// The guards decide and the plant receives their action, noted before the next decision.
service::GuardDecision applied_step(const GuardConfig& g, GuardState& state, std::vector<double> obs,
                                    agents::Action proposal) {
  service::GuardDecision d = service::guard(g, state, obs, std::move(proposal));
  if (!d.fallback) service::note_applied(state, d.action);
  return d;
}

}  // namespace

TEST_CASE("bounds tighter than the action space bring a proposal inside", "[guards]") {
  const GuardConfig g = parsed({{"action_low", {-0.5, 2.0}}, {"action_high", {0.5, 8.0}}, {"discrete_low", 1},
                                {"discrete_high", 3}});
  GuardState state;
  const auto d = applied_step(g, state, {0, 0, 0}, action(4, {-1.0f, 9.0f}));
  CHECK(d.action.continuous == std::vector<float>{-0.5f, 8.0f});
  CHECK(d.action.discrete == 3);
  CHECK(d.clipped);
  CHECK(d.limited);
  CHECK_FALSE(d.fallback);
  const auto inside = applied_step(g, state, {0, 0, 0}, action(2, {0.25f, 5.0f}));
  CHECK_FALSE(inside.clipped);
  CHECK(inside.action.continuous == std::vector<float>{0.25f, 5.0f});
}

TEST_CASE("a continuous value moves at most max_change per step from what the plant last received", "[guards]") {
  const GuardConfig g = parsed({{"max_change", {0.2, 1.0}}});
  GuardState state;
  CHECK_FALSE(applied_step(g, state, {0, 0, 0}, action(0, {0.9f, 9.0f})).clipped);  // nothing before it: free
  const auto d = applied_step(g, state, {0, 0, 0}, action(0, {-1.0f, 0.0f}));
  CHECK(d.clipped);
  CHECK(d.action.continuous[0] == Approx(0.7f));
  CHECK(d.action.continuous[1] == Approx(8.0f));
  // an applied action the client reports is what the next change is measured from
  service::note_applied(state, action(0, {0.0f, 5.0f}));
  const auto after = service::guard(g, state, {0, 0, 0}, action(0, {1.0f, 5.0f}));
  CHECK(after.action.continuous[0] == Approx(0.2f));
  service::start_episode(state);  // a new episode: nothing before it
  CHECK_FALSE(service::guard(g, state, {0, 0, 0}, action(0, {1.0f, 0.0f})).clipped);
}

TEST_CASE("a discrete choice is held for at least min_steps_between_changes steps", "[guards]") {
  const GuardConfig g = parsed({{"min_steps_between_changes", 3}});
  GuardState state;
  std::vector<int> chosen;
  std::vector<bool> held;
  for (int k : {2, 4, 4, 4, 1, 1, 1, 1}) {  // the agent wants a change at once, then again
    const auto d = applied_step(g, state, {0, 0, 0}, action(k, {0.0f, 1.0f}));
    chosen.push_back(d.action.discrete);
    held.push_back(d.held);
  }
  // 2 is applied for three steps before 4 may follow; 4 then holds three steps before 1
  CHECK(chosen == std::vector<int>{2, 2, 2, 4, 4, 4, 1, 1});
  CHECK(held == std::vector<bool>{false, true, true, false, true, true, false, false});
}

TEST_CASE("the bounds win over max_change when what the plant last received lies outside them", "[guards]") {
  const GuardConfig g = parsed({{"action_low", {-0.2, 0.0}}, {"action_high", {0.2, 10.0}}, {"max_change", {0.1, 10.0}},
                                {"discrete_low", 1}, {"discrete_high", 2}, {"min_steps_between_changes", 5}});
  GuardState state;
  // The incumbent applied 0.95 and choice 4 (a fallback, or a wider action space).
  service::note_applied(state, action(4, {0.95f, 5.0f}));
  for (float proposed : {0.95f, 1.0f, 0.0f, -1.0f}) {
    const auto d = step(g, state, {0, 0, 0}, action(4, {proposed, 5.0f}));
    INFO("proposed " << proposed);
    CHECK(d.action.continuous[0] >= -0.2f);
    CHECK(d.action.continuous[0] <= 0.2f);
    CHECK(d.action.discrete >= 1);  // not held at 4: outside discrete_high
    CHECK(d.action.discrete <= 2);
    state.last_applied = action(4, {0.95f, 5.0f});  // the incumbent again
  }
}

TEST_CASE("an observation outside its safe range answers fallback while out and for the hold after", "[guards]") {
  const GuardConfig g = parsed({{"safe_ranges", {{{"obs", 1}, {"low", 20.0}, {"high", 26.0}}}}, {"fallback_hold_steps", 2}});
  GuardState state;
  std::vector<bool> fallback, entered;
  for (double t : {22.0, 27.5, 28.0, 24.0, 24.0, 24.0, 19.0}) {
    const auto d = step(g, state, {0, t, 0}, action(1, {0.0f, 1.0f}));
    fallback.push_back(d.fallback);
    entered.push_back(d.entered_fallback);
    if (d.entered_fallback) CHECK_THAT(d.why, Contains("obs[1] = ") && Contains("[20.000000, 26.000000]"));
  }
  CHECK(fallback == std::vector<bool>{false, true, true, true, true, false, true});
  CHECK(entered == std::vector<bool>{false, true, false, false, false, false, true});
}

TEST_CASE("guard rails that do not fit the session are refused with the field named", "[guards]") {
  auto error = [](const nlohmann::json& json) {
    try {
      service::parse_guards(json, 3, kHybrid);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK_THAT(error({{"action_low", {0.0}}}), Contains("action_low has 1 values; the action has 2"));
  CHECK_THAT(error({{"action_low", {-2.0, 0.0}}}), Contains("inside the action space"));
  CHECK_THAT(error({{"action_low", {0.5, 0.0}}, {"action_high", {0.0, 1.0}}}), Contains("low <= high"));
  CHECK_THAT(error({{"max_change", {0.0, 1.0}}}), Contains("max_change[0] must be positive"));
  CHECK_THAT(error({{"discrete_low", 5}}), Contains("discrete_low must be an integer in 0..4"));
  CHECK_THAT(error({{"discrete_low", 3}, {"discrete_high", 2}}), Contains("above"));
  CHECK_THAT(error({{"safe_ranges", {{{"obs", 3}, {"low", 0}, {"high", 1}}}}}), Contains("observation index 0..2"));
  CHECK_THAT(error({{"safe_ranges", {{{"obs", 0}, {"low", 1}, {"high", 1}}}}}), Contains("low < high"));
  CHECK_THAT(error({{"fallback_hold_steps", -1}}), Contains("fallback_hold_steps"));
  CHECK_THAT(error({{"max_chnge", {1.0, 1.0}}}), Contains("no field \"max_chnge\""));
  try {
    service::parse_guards(nlohmann::json{{"discrete_low", 1}}, 2, agents::ActionSpace{0, {-1.0f}, {1.0f}});
    FAIL("a discrete guard on a box action was taken");
  } catch (const std::invalid_argument& e) {
    CHECK_THAT(std::string(e.what()), Contains("this action has none"));
  }
  const GuardConfig g = parsed({{"max_change", {0.5, 2.0}}, {"safe_ranges", {{{"obs", 2}, {"low", -1}, {"high", 1}}}}});
  CHECK(service::guards_json(parsed(service::guards_json(g))) == service::guards_json(g));  // round trip
  CHECK(parsed(nlohmann::json::object()).empty());
  CHECK(service::parse_guards(nlohmann::json::object(), 2, agents::ActionSpace{0, {-1.0f}, {1.0f}}).empty());  // a box action
}
