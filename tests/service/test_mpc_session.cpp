// An mpc session over the wire: it is created with its exogenous observations and comfort
// band, plans from its steps' forecasts, reports its model's one-step error, comes back
// from its checkpoint, and refuses what does not apply to it (a malformed forecast, a
// forecast to another algorithm, offline passes, export) with a clear error.
#include <catch2/catch.hpp>

#include <filesystem>

#include "raw_client.h"
#include "reply_fields.h"
#include "test_server.h"
#include "proto/value_json.h"

using namespace tcrl;
using Catch::Matchers::Contains;
using proto::Array;
using proto::Map;
using proto::Value;
using testing::array;
using testing::at;
using testing::error_code;
using testing::RawClient;
using testing::text;

namespace {

// obs = [charge, price], as in tests/agents/test_mpc_agent.cpp; planner settings as given.
Map create_body(double horizon = 6, double samples = 256, double iterations = 8) {
  return {{"op", "create"}, {"algo", "mpc"}, {"obs_dim", 2}, {"action", Map{{"low", Array{0.0}}, {"high", Array{1.0}}}},
          {"seed", 3},
          {"config", Map{{"learning_starts", 60.0}, {"exogenous", Array{1.0}},
                         {"comfort_bands", Array{0.0, 1.0, 3.0, 5.0}}, {"horizon", horizon}, {"samples", samples},
                         {"iterations", iterations}, {"elites", 16.0}, {"explore_probability", 0.0}}}};
}

std::string message(const Value& reply) { return text(at(reply, "error"), "message"); }

double first_action(const Value& reply) {
  INFO(proto::to_json(reply).dump());
  return array(reply, "action").at(0).number();
}

}  // namespace

TEST_CASE("an mpc session plans from its steps' forecasts and refuses a malformed one", "[mpc][ops]") {
  const std::string dir = (std::filesystem::temp_directory_path() / "tcrl_test_mpc_session").string();
  std::filesystem::remove_all(dir);
  auto options = testing::test_options(/*sync_learner=*/true);
  options.state_dir = dir;
  std::string session;
  double charge = 2.0, price = 1.0;
  {
    testing::TestServer server(options);
    RawClient client(server.endpoint());
    const Value created = client.call(create_body());
    INFO(proto::to_json(created).dump());
    session = text(created, "session");
    auto step = [&](Map extra) {
      Map body = {{"op", "step"}, {"session", session}, {"actor", "plant"}, {"obs", Array{charge, price}}};
      for (auto& field : extra) body.push_back(std::move(field));
      return client.call(std::move(body));
    };
    Value reply = step({{"reset", true}});
    for (int t = 0; t < 80; ++t) {
      const double u = first_action(reply);
      const double reward = -price * u - 5.0 * std::max({0.0, 1.0 - (0.8 * charge + u), 0.8 * charge + u - 3.0});
      charge = 0.8 * charge + u;
      price = t % 3 == 0 ? 3.0 : 1.0;
      reply = step({{"reward", reward}});
      REQUIRE(at(reply, "ok") == Value(true));
    }
    const Value stats = at(client.call({{"op", "stats"}, {"session", session}}), "stats");
    CHECK(testing::integer(stats, "gradient_steps") == 80);  // a model update per transition
    CHECK(array(stats, "model_rmse").size() == 3);
    // Its error over the plan's 6 steps: a window before each update from the 6th on.
    const Value& horizon_error = at(stats, "model_horizon_error");
    CHECK(testing::integer(horizon_error, "steps") == 6);
    CHECK(testing::integer(horizon_error, "windows") == 75);
    CHECK(array(horizon_error, "rmse").size() == 3);
    // Its decisions are timed: every step acted (the reset's and 80 more).
    CHECK(testing::integer(at(stats, "act_ms"), "acts") == 81);
    CHECK(at(at(stats, "act_ms"), "p99").number() >= at(at(stats, "act_ms"), "median").number());

    // The forecast decides: cheap now and dear later, it buys all it may; flat, little. (Each
    // starts an episode at charge 1.2, so no made-up transition reaches the model.)
    charge = 1.2;
    price = 1.0;
    const double rising = first_action(step({{"reset", true}, {"explore", false},
                                             {"forecast", Array(5, Value(Array{4.0}))}}));
    const double flat = first_action(step({{"reset", true}, {"explore", false},
                                           {"forecast", Array(5, Value(Array{1.0}))}}));
    CHECK(flat < 0.3);
    CHECK(rising > flat + 0.5);
    // Told that the episode ends after this action, it buys nothing for later; three actions
    // before the end, the forecast needs only the two rows before it, and buying ahead pays.
    const double last = first_action(step({{"reset", true}, {"explore", false}, {"steps_left", 1},
                                           {"forecast", Array(5, Value(Array{4.0}))}}));
    const double third_last = first_action(step({{"reset", true}, {"explore", false}, {"steps_left", 3},
                                                 {"forecast", Array(2, Value(Array{4.0}))}}));
    CHECK(last < 0.3);
    CHECK(third_last > flat + 0.5);
    const Value one_row_short = step({{"reset", true}, {"steps_left", 3}, {"forecast", Array(1, Value(Array{4.0}))}});
    CHECK_THAT(message(one_row_short), Contains("3 of them before the episode's end") && Contains("needs 2"));
    for (const Value& bad : {Value(0), Value(-2), Value("soon"), Value(2.5)}) {
      const Value refused = step({{"reset", true}, {"steps_left", bad}});
      INFO(proto::to_json(refused).dump());
      CHECK(error_code(refused) == "bad_field");
      CHECK_THAT(message(refused), Contains("steps_left"));
    }
    // act takes it with one observation, and refuses it with a batch.
    const Value acted = client.call({{"op", "act"}, {"session", session}, {"obs", Array{1.2, 1.0}}, {"explore", false},
                                     {"steps_left", 1}, {"forecast", Array(5, Value(Array{4.0}))}});
    CHECK(first_action(acted) < 0.3);
    const Value batch = client.call({{"op", "act"}, {"session", session}, {"obs", Array{Array{1.2, 1.0}, Array{1.5, 1.0}}},
                                     {"steps_left", 1}});
    CHECK(error_code(batch) == "bad_field");
    CHECK_THAT(message(batch), Contains("steps_left goes with one observation"));

    // Malformed forecasts: the wrong row width, more rows than the horizon or fewer than the
    // plan needs, NaN, not rows. None of them is learned from: the count of updates stays.
    const Value wide = step({{"reward", 0.0}, {"forecast", Array(5, Value(Array{1.0, 2.0}))}});
    CHECK(error_code(wide) == "bad_field");
    CHECK_THAT(message(wide), Contains("forecast[0]"));
    const Value long_one = step({{"reward", 0.0}, {"forecast", Array(7, Value(Array{1.0}))}});
    CHECK_THAT(message(long_one), Contains("needs 5 (6 are taken)"));
    const Value short_one = step({{"reward", 0.0}, {"forecast", Array(4, Value(Array{1.0}))}});
    CHECK_THAT(message(short_one), Contains("has 4 rows") && Contains("repeat its last row"));
    const Value nan = step({{"reward", 0.0}, {"forecast", Array(5, Value(Array{std::nan("")}))}});
    CHECK(error_code(nan) == "bad_field");
    const Value flat_list = step({{"reward", 0.0}, {"forecast", 4.0}});
    CHECK_THAT(message(flat_list), Contains("array of rows"));

    // What does not apply to a planner.
    const Value offline = client.call({{"op", "train_offline"}, {"session", session}, {"gradient_steps", 10}});
    CHECK(error_code(offline) == "bad_field");
    CHECK_THAT(message(offline), Contains("no replay"));
    const Value exported = client.call({{"op", "export"}, {"session", session}});
    CHECK(error_code(exported) == "bad_field");
    CHECK_THAT(message(exported), Contains("cannot be exported"));

    // An evaluation round plans with a frozen copy, learns nothing, and keeps its policy.
    const std::int64_t updates = testing::integer(at(client.call({{"op", "stats"}, {"session", session}}), "stats"),
                                                  "gradient_steps");
    auto eval_step = [&](Map body) {
      body.insert(body.end(), {{"op", "step"}, {"session", session}, {"actor", "eval"}, {"obs", Array{1.5, 1.0}}});
      return client.call(std::move(body));
    };
    CHECK(first_action(eval_step({{"reset", true}, {"evaluation", 1}, {"forecast", Array(5, Value(Array{1.0}))}})) <= 1.0);
    CHECK(first_action(eval_step({{"reward", -0.2}, {"forecast", Array(5, Value(Array{1.0}))}})) >= 0.0);
    const Value ended = eval_step({{"reward", -0.2}, {"terminated", true}});
    CHECK(at(at(ended, "evaluation"), "kept") == Value(true));
    const Value after = at(client.call({{"op", "stats"}, {"session", session}}), "stats");
    CHECK(testing::integer(at(after, "evaluation"), "rounds") == 1);
    CHECK(testing::integer(after, "gradient_steps") == updates);  // evaluation steps are not learned

    // A forecast to a session that reads none.
    const std::string dqn = text(client.call({{"op", "create"}, {"algo", "dqn"}, {"obs_dim", 2},
                                              {"action", Map{{"n", 2}}}}),
                                 "session");
    const Value to_dqn = client.call({{"op", "step"}, {"session", dqn}, {"obs", Array{0.0, 0.0}}, {"reset", true},
                                      {"forecast", Array{Array{1.0}}}});
    CHECK(error_code(to_dqn) == "bad_field");
    CHECK_THAT(message(to_dqn), Contains("reads no forecast"));
    // The incumbent's action: weighed by a planning session, refused by another, checked as an action.
    const Value incumbent_to_dqn = client.call({{"op", "step"}, {"session", dqn}, {"obs", Array{0.0, 0.0}},
                                                {"reset", true}, {"incumbent_action", 1}});
    CHECK(error_code(incumbent_to_dqn) == "bad_field");
    CHECK_THAT(message(incumbent_to_dqn), Contains("does not plan"));
    const Value wide_incumbent = step({{"reset", true}, {"incumbent_action", Array{0.5, 0.5}}});
    CHECK(error_code(wide_incumbent) == "bad_field");
    CHECK_THAT(message(wide_incumbent), Contains("incumbent_action"));
    const Value outside = step({{"reset", true}, {"incumbent_action", Array{2.0}}});
    CHECK(error_code(outside) == "bad_field");
    CHECK(first_action(step({{"reset", true}, {"explore", false}, {"incumbent_action", Array{0.0}},
                             {"forecast", Array(5, Value(Array{1.0}))}})) < 0.3);
    // The search settings are live; what sizes the planner's buffers is not.
    const Value tuned = client.call({{"op", "configure"}, {"session", session},
                                     {"settings", Map{{"iterations", 3.0}, {"comfort_margin", 0.05}}}});
    INFO(proto::to_json(tuned).dump());
    REQUIRE(at(tuned, "ok") == Value(true));
    const Value sized = client.call({{"op", "configure"}, {"session", session}, {"settings", Map{{"samples", 64.0}}}});
    CHECK(error_code(sized) == "bad_field");
    CHECK_THAT(message(sized), Contains("sizes the planner's buffers"));
    const Value tuned_stats = at(client.call({{"op", "stats"}, {"session", session}}), "stats");
    CHECK(text(at(tuned_stats, "config"), "iterations") == "3");
    CHECK(first_action(step({{"reset", true}, {"explore", false}, {"forecast", Array(5, Value(Array{4.0}))}})) > 0.5);
    REQUIRE(at(client.call({{"op", "save"}, {"session", session}}), "ok") == Value(true));
  }
  // Restored from its checkpoint, the session plans as before.
  testing::TestServer restarted(options);
  RawClient client(restarted.endpoint());
  const Value stats = at(client.call({{"op", "stats"}, {"session", session}}), "stats");
  CHECK(testing::integer(stats, "gradient_steps") == 80);
  CHECK(text(at(stats, "config"), "iterations") == "3");  // the live change was kept
  const Value rising = client.call({{"op", "step"}, {"session", session}, {"actor", "plant"}, {"obs", Array{1.2, 1.0}},
                                    {"reset", true}, {"explore", false}, {"forecast", Array(5, Value(Array{4.0}))}});
  CHECK(first_action(rising) > 0.6);
  restarted.stop();
  std::filesystem::remove_all(dir);
}

TEST_CASE("an mpc session's actions keep its guard rails", "[mpc][guards]") {
  // Planned inline (sync) or by a learner thread (async), the guards hold.
  const bool sync = GENERATE(true, false);
  INFO("sync learner: " << sync);
  testing::TestServer server(sync);
  RawClient client(server.endpoint());
  Map body = create_body();
  body.emplace_back("guards", Map{{"action_high", Array{0.5}}});
  const std::string session = text(client.call(std::move(body)), "session");
  int guarded = 0;
  for (int t = 0; t < 30; ++t) {
    Map step = {{"op", "step"}, {"session", session}, {"actor", "plant"}, {"obs", Array{1.5, 1.0}}};
    if (t == 0) step.emplace_back("reset", true); else step.emplace_back("reward", -0.5);
    const Value reply = client.call(std::move(step));
    CHECK(first_action(reply) <= 0.5);
    if (const Value* flag = reply.find("guarded"); flag && *flag == Value(true)) ++guarded;
  }
  CHECK(guarded > 0);  // its random identification steps ask for more than 0.5 about half the time
}

TEST_CASE("an mpc session's steps are planned off the network thread, in order, while others are answered",
          "[mpc][robustness]") {
  testing::TestServer server(/*sync_learner=*/false);
  RawClient plant(server.endpoint(), zmq::socket_type::dealer, /*timeout_ms=*/60000), other(server.endpoint());
  // Plans long enough (about half a second here) to tell a network thread that waited for one.
  const std::string session = text(plant.call(create_body(200, 4096, 10)), "session");
  const Array forecast(199, Value(Array{1.0}));
  auto step_body = [&](std::int64_t id, bool reset) {
    Map step = {{"op", "step"}, {"id", id}, {"session", session}, {"actor", "plant"}, {"obs", Array{1.2, 1.0}},
                {"explore", false}, {"forecast", forecast}};
    if (reset) step.emplace_back("reset", true); else step.emplace_back("reward", -1.0);
    return step;
  };
  // Pipelined on one connection: two steps, then stats, which does not wait for their plans.
  plant.send(step_body(1, true));
  plant.send(step_body(2, false));
  plant.send({{"op", "stats"}, {"id", 3}, {"session", session}});
  const Value stats = plant.receive();
  INFO(proto::to_json(stats).dump().substr(0, 400));
  CHECK(testing::integer(stats, "id") == 3);
  // Another client is answered while the first plan is still being computed.
  CHECK(at(other.call({{"op", "hello"}}), "ok") == Value(true));
  CHECK_FALSE(plant.has_message());
  // The steps are answered in their order, each with its planned action.
  for (std::int64_t id : {1, 2}) {
    const Value reply = plant.receive();
    INFO(proto::to_json(reply).dump().substr(0, 400));
    CHECK(testing::integer(reply, "id") == id);
    CHECK(first_action(reply) >= 0.0);
  }
  const Value after = at(plant.call({{"op", "stats"}, {"session", session}}), "stats");
  CHECK(testing::integer(at(after, "act_ms"), "acts") == 2);
  CHECK(at(at(after, "act_ms"), "median").number() > 0.0);
}

TEST_CASE("closing an mpc session while a step's plan is computed answers its steps, and the server goes on",
          "[mpc][robustness]") {
  testing::TestServer server(/*sync_learner=*/false);
  // The new session's plan waits for the closed one's on the learner thread (seconds under TSan).
  RawClient plant(server.endpoint(), zmq::socket_type::dealer, /*timeout_ms=*/60000),
      other(server.endpoint(), zmq::socket_type::dealer, /*timeout_ms=*/60000);
  const std::string session = text(plant.call(create_body(200, 4096, 10)), "session");
  const Array forecast(199, Value(Array{1.0}));
  for (std::int64_t id : {1, 2}) {
    Map step = {{"op", "step"}, {"id", id}, {"session", session}, {"actor", "plant"}, {"obs", Array{1.2, 1.0}},
                {"explore", false}, {"forecast", forecast}};
    if (id == 1) step.emplace_back("reset", true); else step.emplace_back("reward", -1.0);
    plant.send(std::move(step));
  }
  // stats is answered at once, so the first step has reached the server and is being planned.
  plant.send({{"op", "stats"}, {"id", 3}, {"session", session}});
  REQUIRE(testing::integer(plant.receive(), "id") == 3);
  const Value ended = other.call({{"op", "end_stream"}, {"session", session}, {"actor", "plant"}});
  CHECK(error_code(ended) == "limit");  // its stream is being planned with
  CHECK(at(other.call({{"op", "close"}, {"session", session}}), "ok") == Value(true));
  for (std::int64_t id : {1, 2}) {
    const Value reply = plant.receive();
    INFO(proto::to_json(reply).dump().substr(0, 400));
    CHECK(testing::integer(reply, "id") == id);
    CHECK(error_code(reply) == "unknown_session");
  }
  // The plan finishes on a closed session's copy; the server serves a new one.
  const std::string next = text(other.call(create_body()), "session");
  const Value reply = other.call({{"op", "step"}, {"session", next}, {"actor", "plant"}, {"obs", Array{1.2, 1.0}},
                                  {"reset", true}, {"forecast", Array(5, Value(Array{1.0}))}});
  CHECK(first_action(reply) >= 0.0);
}

TEST_CASE("an mpc session's acts are planned off the network thread, in order with its steps", "[mpc][robustness]") {
  testing::TestServer server(/*sync_learner=*/false);
  RawClient plant(server.endpoint(), zmq::socket_type::dealer, /*timeout_ms=*/60000), other(server.endpoint());
  const std::string session = text(plant.call(create_body(200, 4096, 10)), "session");  // plans of about half a second
  const Array forecast(199, Value(Array{1.0}));
  // Pipelined on one connection: an act, a step, an act.
  plant.send({{"op", "act"}, {"id", 1}, {"session", session}, {"obs", Array{1.2, 1.0}}, {"explore", false},
              {"forecast", forecast}});
  plant.send({{"op", "step"}, {"id", 2}, {"session", session}, {"actor", "plant"}, {"obs", Array{1.2, 1.0}},
              {"reset", true}, {"explore", false}, {"forecast", forecast}});
  plant.send({{"op", "act"}, {"id", 3}, {"session", session}, {"obs", Array{0.4, 1.0}}, {"explore", false},
              {"forecast", forecast}});
  plant.send({{"op", "stats"}, {"id", 4}, {"session", session}});
  CHECK(testing::integer(plant.receive(), "id") == 4);  // stats does not wait for the plans
  // Another client is answered while the first plan is still being computed.
  CHECK(at(other.call({{"op", "hello"}}), "ok") == Value(true));
  CHECK_FALSE(plant.has_message());
  for (std::int64_t id : {1, 2, 3}) {
    const Value reply = plant.receive();
    INFO(proto::to_json(reply).dump().substr(0, 400));
    CHECK(testing::integer(reply, "id") == id);
    CHECK(first_action(reply) >= 0.0);
  }
  // A bad act is refused before it waits, and the session goes on.
  const Value bad = plant.call({{"op", "act"}, {"session", session}, {"obs", Array{1.2, 1.0}}, {"forecast", Array{1.0}}});
  CHECK(error_code(bad) == "bad_field");
  const Value after = at(plant.call({{"op", "stats"}, {"session", session}}), "stats");
  CHECK(testing::integer(at(after, "act_ms"), "acts") == 3);
}
