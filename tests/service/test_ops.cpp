// Every op's successful reply through a live server, field by field as proto/PROTOCOL.md
// gives it, over a DEALER and over a REQ socket.
#include <catch2/catch.hpp>

#include <algorithm>

#include <chrono>
#include <set>
#include <thread>

#include <zmq_addon.hpp>

#include "proto/codec.h"
#include "proto/fields.h"
#include "raw_client.h"
#include "reply_fields.h"
#include "test_server.h"

using namespace tcrl;
using proto::Array;
using proto::Map;
using proto::Value;
using testing::array;
using testing::at;
using testing::integer;
using testing::text;

using testing::RawClient;

TEST_CASE("every op answers with the fields PROTOCOL.md gives", "[integration][ops]") {
  testing::TestServer server(/*sync_learner=*/true);
  const auto socket_type = GENERATE(zmq::socket_type::dealer, zmq::socket_type::req);
  RawClient client(server.endpoint(), socket_type);

  const Value hello = client.call({{"op", "hello"}, {"id", "h-1"}});
  CHECK(at(hello, "ok") == Value(true));
  CHECK(at(hello, "id") == Value("h-1"));
  CHECK(integer(hello, "v") == 1);
  CHECK(text(hello, "server") == "tcrl");
  CHECK(integer(hello, "protocol") == 1);
  CHECK(array(hello, "algos") == Array{"tc-dqn", "dqn", "tc-ddpg", "ddpg", "tc-hybrid", "hybrid", "mpc"});
  CHECK(array(hello, "ops") == Array{"hello", "create", "act", "step", "observe", "stats", "save", "list", "close", "end_stream", "export",
                                          "configure", "train_offline"});
  CHECK(text(hello, "learner") == "sync");
  CHECK(integer(hello, "learner_threads") == 0);
  const Value& limits = at(hello, "limits");
  CHECK(integer(limits, "max_actors_per_session") == 4);  // TestServer's settings
  CHECK(integer(limits, "max_message_bytes") == 64 * 1024);
  CHECK(integer(limits, "max_total_mb") == 200);
  CHECK(integer(limits, "max_reply_bytes") == 4 << 20);
  CHECK(integer(limits, "max_unread_replies") == 64);
  CHECK(integer(limits, "max_learner_lag") == 64);
  CHECK(at(limits, "max_abs_value").number() == proto::kMaxMagnitude);

  const Value created = client.call({{"op", "create"}, {"id", 2}, {"algo", "tc-dqn"}, {"obs_dim", 4},
                                     {"action", Map{{"n", 3}}}, {"seed", 1}, {"name", "setpoints"},
                                     {"config", Map{{"learning_starts", 20.0}, {"batch", 8.0}}}});
  CHECK(integer(created, "id") == 2);
  const std::string dqn = text(created, "session");
  CHECK(dqn.size() == 16);
  const std::string box = text(client.call({{"op", "create"}, {"algo", "ddpg"}, {"obs_dim", 2},
                                            {"action", Map{{"low", Array{-1.0, 0.0}}, {"high", Array{1.0, 5.0}}}},
                                            {"config", Map{{"learning_starts", 10.0}, {"batch", 8.0}}}}),
                               "session");

  SECTION("act: one observation, a batch of arrays, a batch in one bin") {
    const Array obs = {0.1, 0.2, 0.3, 0.4};
    const std::int64_t one = integer(client.call({{"op", "act"}, {"session", dqn}, {"obs", obs}}), "action");
    CHECK((one >= 0 && one < 3));
    const Array batch = array(client.call({{"op", "act"}, {"session", dqn}, {"obs", Array{obs, obs, obs}},
                                           {"explore", false}}),
                              "action");
    REQUIRE(batch.size() == 3);
    CHECK(batch[0] == batch[1]);  // greedy: the same observation, the same action
    CHECK(batch[1] == batch[2]);
    const Array from_bin = array(client.call({{"op", "act"}, {"session", box}, {"explore", false},
                                              {"obs", proto::float32_bin({0, 1, 2, 3, 4, 5})}}),
                                 "action");
    REQUIRE(from_bin.size() == 3);
    for (const Value& a : from_bin) {
      const Array& xy = *a.get_if<Array>();
      REQUIRE(xy.size() == 2);
      CHECK(std::abs(xy[0].number()) <= 1.0);
      CHECK((xy[1].number() >= 0.0 && xy[1].number() <= 5.0));
    }
  }

  SECTION("step: an episode start, a step, an episode end with its return and length") {
    const Array obs = {0.0, 0.0, 0.0, 0.0};
    CHECK(at(client.call({{"op", "step"}, {"session", dqn}, {"actor", "a1"}, {"obs", obs}, {"reset", true}}),
             "action").get_if<std::int64_t>() != nullptr);
    client.call({{"op", "step"}, {"session", dqn}, {"actor", "a1"}, {"obs", obs}, {"reward", 1.5}});
    const Value ended = client.call({{"op", "step"}, {"session", dqn}, {"actor", "a1"}, {"obs", obs},
                                     {"reward", 2.0}, {"terminated", true}});
    CHECK(at(ended, "action").is_null());
    CHECK(at(ended, "episode_return").number() == 3.5);
    CHECK(integer(ended, "episode_length") == 2);
    const Value stats = at(client.call({{"op", "stats"}, {"session", dqn}}), "stats");
    CHECK(integer(stats, "env_steps") == 2);
    CHECK(integer(stats, "episodes") == 1);
    CHECK(array(stats, "returns") == Array{3.5});
    CHECK(integer(stats, "actors") == 1);
  }

  SECTION("observe: explicit transitions, learned as if stepped") {
    Array transitions;
    for (int i = 0; i < 30; ++i) {
      transitions.push_back(Map{{"obs", Array{0.1 * i, 0.0}}, {"action", Array{0.5, 2.5}}, {"reward", -1.0},
                                {"next_obs", Array{0.1 * i + 0.1, 0.0}}, {"terminated", false}, {"truncated", i == 29}});
    }
    CHECK(integer(client.call({{"op", "observe"}, {"session", box}, {"transitions", transitions}}), "observed") == 30);
    const Value stats = at(client.call({{"op", "stats"}, {"session", box}}), "stats");
    CHECK(integer(stats, "env_steps") == 30);
    CHECK(text(stats, "algo") == "ddpg");
    CHECK(at(stats, "noise_scale").is_number());
    // One σ per box dimension, in action units: the second dimension's range is 2.5 times the first's.
    const auto* scales = at(stats, "noise_scales").get_if<Array>();
    REQUIRE(scales != nullptr);
    REQUIRE(scales->size() == 2);
    CHECK((*scales)[0].number() == Approx(at(stats, "noise_scale").number()));
    CHECK((*scales)[1].number() == Approx(2.5 * (*scales)[0].number()));
    CHECK(integer(stats, "pending_transitions") == 0);
    // Sync learner: one gradient step per transition from the 10th on, each followed by
    // DDPG's Polyak target update; plain DDPG never gates one.
    CHECK(integer(stats, "gradient_steps") == 21);
    CHECK(integer(stats, "target_updates") == 21);
    CHECK(integer(stats, "skipped_target_updates") == 0);
    CHECK(integer(stats, "nonfinite_steps") == 0);
    CHECK(at(stats, "last_td_loss").number() > 0.0);
  }

  SECTION("stats of a DQN session, list, close") {
    const Value stats = at(client.call({{"op", "stats"}, {"session", dqn}}), "stats");
    CHECK(text(stats, "algo") == "tc-dqn");
    CHECK(text(stats, "name") == "setpoints");
    CHECK(at(stats, "epsilon").is_number());
    CHECK(at(stats, "last_td_loss").is_number());
    CHECK(at(stats, "last_tc_loss").is_number());
    CHECK(at(stats, "nets_finite") == Value(true));

    const Array sessions = array(client.call({{"op", "list"}}), "sessions");
    REQUIRE(sessions.size() == 2);
    std::set<std::string> ids;
    for (const Value& s : sessions) {
      ids.insert(text(s, "session"));
      CHECK(at(s, "algo").get_if<std::string>() != nullptr);
      CHECK(integer(s, "obs_dim") > 0);
      CHECK(integer(s, "env_steps") == 0);
    }
    CHECK(ids == std::set<std::string>{dqn, box});

    CHECK(text(client.call({{"op", "close"}, {"session", dqn}}), "session") == dqn);
    CHECK(array(client.call({{"op", "list"}}), "sessions").size() == 1);
    const Value gone = client.call({{"op", "stats"}, {"session", dqn}, {"id", 9}});
    CHECK(at(gone, "ok") == Value(false));
    CHECK(integer(gone, "id") == 9);
    CHECK(text(at(gone, "error"), "code") == "unknown_session");
  }

  SECTION("configure: the changes, each from and to, and the learning switch") {
    const Value reply = client.call({{"op", "configure"}, {"id", 21}, {"session", box},
                                     {"settings", Map{{"learning", false}, {"critic_lr", 0.0005}}}});
    CHECK(integer(reply, "id") == 21);
    CHECK(text(reply, "session") == box);
    CHECK(integer(reply, "env_steps") == 0);
    CHECK(at(reply, "time").is_number());
    CHECK(at(reply, "learning") == Value(false));
    CHECK(array(reply, "changes") == Array{Map{{"name", "learning"}, {"from", "true"}, {"to", "false"}},
                                           Map{{"name", "critic_lr"}, {"from", "0.001"}, {"to", "5e-04"}}});
    const Value stats = at(client.call({{"op", "stats"}, {"session", box}}), "stats");
    CHECK(at(stats, "learning") == Value(false));
    const Array& configured = array(stats, "configured");
    REQUIRE(configured.size() == 1);
    CHECK(array(configured[0], "changes") == array(reply, "changes"));
    CHECK(integer(configured[0], "env_steps") == 0);
  }
}

TEST_CASE("act with OU noise gives each batch row a process that persists across requests", "[integration][ops]") {
  testing::TestServer server(/*sync_learner=*/true);
  RawClient client(server.endpoint(), zmq::socket_type::dealer);
  // OU without drift: each act moves a row's noise by sigma sqrt(dt) = 0.1 (Gaussian noise: 1).
  const std::string box =
      text(client.call({{"op", "create"}, {"algo", "ddpg"}, {"obs_dim", 1},
                        {"action", Map{{"low", Array{-10.0}}, {"high", Array{10.0}}}},
                        {"config", Map{{"learning_starts", 0.0}, {"noise", "ou"}, {"ou_theta", 0.0}}}}),
           "session");
  const int rows = 200;
  const Array batch(rows, Array{0.0});
  auto actions = [&](bool explore, bool reset) {
    const Array a = array(client.call({{"op", "act"}, {"session", box}, {"obs", batch}, {"explore", explore},
                                       {"reset", reset}}),
                          "action");
    std::vector<double> out;
    for (const Value& v : a) out.push_back(v.get_if<Array>()->at(0).number());
    return out;
  };
  const std::vector<double> greedy = actions(false, false);
  auto rms_from = [&](const std::vector<double>& a, const std::vector<double>& b) {
    double s = 0;
    for (int i = 0; i < rows; ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
    return std::sqrt(s / rows);
  };
  std::vector<double> previous = actions(true, false);
  CHECK(rms_from(previous, greedy) == Approx(0.1).epsilon(0.2));  // rows start at rest
  for (int call = 0; call < 15; ++call) {
    const std::vector<double> next = actions(true, false);
    CHECK(rms_from(next, previous) == Approx(0.1).epsilon(0.2));
    previous = next;
  }
  CHECK(rms_from(previous, greedy) == Approx(0.4).epsilon(0.2));  // 16 steps of 0.1 wander 0.4
  CHECK(rms_from(actions(true, true), greedy) == Approx(0.1).epsilon(0.2));  // reset: at rest again
}

TEST_CASE("actor streams end on request and expire when idle, so new ones find room", "[integration][ops]") {
  service::ServerOptions options = testing::test_options(/*sync_learner=*/true);
  options.actor_idle_seconds = 0.05;  // max_actors_per_session is 4
  testing::TestServer server(options);
  RawClient client(server.endpoint(), zmq::socket_type::dealer);
  const std::string s = text(client.call({{"op", "create"}, {"algo", "dqn"}, {"obs_dim", 1}, {"action", Map{{"n", 2}}}}),
                             "session");
  auto step = [&](const std::string& actor) {
    return client.call({{"op", "step"}, {"session", s}, {"actor", actor}, {"obs", Array{0.0}}, {"reset", true}});
  };
  auto actors = [&] { return integer(at(client.call({{"op", "stats"}, {"session", s}}), "stats"), "actors"); };
  for (const char* a : {"a", "b", "c", "d"}) REQUIRE(at(step(a), "ok") == Value(true));
  const Value full = step("e");
  CHECK(text(at(full, "error"), "code") == "limit");
  CHECK_THAT(text(at(full, "error"), "message"), Catch::Matchers::Contains("end_stream"));

  const Value ended = client.call({{"op", "end_stream"}, {"session", s}, {"actor", "a"}});
  CHECK(at(ended, "ended") == Value(true));
  CHECK(text(ended, "actor") == "a");
  CHECK(at(client.call({{"op", "end_stream"}, {"session", s}, {"actor", "a"}}), "ended") == Value(false));
  CHECK(actors() == 3);
  CHECK(at(step("e"), "ok") == Value(true));  // the ended stream's room

  // Past the idle time, the streams that sent nothing since are dropped when a new one is
  // made (which streams stay is test_actor_streams.cpp's, on explicit times).
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  REQUIRE(at(step("f"), "ok") == Value(true));  // making f drops b, c, d and e
  CHECK(actors() == 1);
}

TEST_CASE("a hybrid session speaks {discrete, continuous} actions in step, act and observe", "[integration][ops][hybrid]") {
  testing::TestServer server(/*sync_learner=*/true);
  RawClient client(server.endpoint(), zmq::socket_type::dealer);
  const Value created = client.call({{"op", "create"}, {"algo", "tc-hybrid"}, {"obs_dim", 2},
                                     {"action", Map{{"n", 5}, {"low", Array{-1.0, 0.0}}, {"high", Array{1.0, 2.0}}}},
                                     {"config", Map{{"dqn_learning_starts", 5.0}, {"ddpg_learning_starts", 5.0},
                                                    {"dqn_batch", 4.0}, {"ddpg_batch", 4.0}}}});
  const std::string s = text(created, "session");
  auto check_action = [](const Value& a) {
    REQUIRE(a.get_if<Map>() != nullptr);
    const std::int64_t k = integer(a, "discrete");
    CHECK((k >= 0 && k < 5));
    const Array& c = array(a, "continuous");
    REQUIRE(c.size() == 2);
    CHECK(std::abs(c[0].number()) <= 1.0);
    CHECK((c[1].number() >= 0.0 && c[1].number() <= 2.0));
  };
  for (int t = 0; t < 12; ++t) {
    Map step{{"op", "step"}, {"session", s}, {"obs", Array{0.1 * t, -0.2}}};
    if (t == 0) step.emplace_back("reset", true); else step.emplace_back("reward", -1.0);
    check_action(at(client.call(std::move(step)), "action"));
  }
  const Array batch = array(client.call({{"op", "act"}, {"session", s}, {"obs", Array{Array{0.0, 0.0}, Array{1.0, 1.0}}},
                                         {"explore", false}}),
                            "action");
  REQUIRE(batch.size() == 2);
  for (const Value& a : batch) check_action(a);

  const Map good{{"discrete", 3}, {"continuous", Array{0.5, 1.5}}};
  auto observe = [&](Value action) {
    return client.call({{"op", "observe"}, {"session", s},
                        {"transitions", Array{Map{{"obs", Array{0.0, 0.0}}, {"action", std::move(action)}, {"reward", 1.0},
                                                  {"next_obs", Array{0.1, 0.0}}}}}});
  };
  CHECK(integer(observe(Value(good)), "observed") == 1);
  const Value stats = at(client.call({{"op", "stats"}, {"session", s}}), "stats");
  CHECK(integer(stats, "env_steps") == 12);
  CHECK(integer(stats, "gradient_steps") > 0);
  for (const Value& bad : {Value(3), Value(Array{0.5, 1.5}), Value(Map{{"discrete", 5}, {"continuous", Array{0.5, 1.5}}}),
                           Value(Map{{"discrete", 1}, {"continuous", Array{0.5, 2.5}}}), Value(Map{{"continuous", Array{0.5, 1.5}}})}) {
    const Value refused = observe(bad);
    CHECK(text(at(refused, "error"), "code") == "bad_field");
  }
  const Value reply = client.call({{"op", "export"}, {"session", s}});
  const Value& exported = at(reply, "policy");
  CHECK(text(exported, "output") == "hybrid");
  CHECK(at(exported, "condition_on_discrete") == Value(true));
  CHECK(integer(array(exported, "box_layers").front(), "n_in") == 2 + 5);  // obs, then the choice one-hot
}

TEST_CASE("a step's applied action is learned, counted with its agreement, and a bad one refused",
          "[integration][ops][shadow]") {
  testing::TestServer server(/*sync_learner=*/true);
  RawClient client(server.endpoint(), zmq::socket_type::dealer);
  const std::string s = text(client.call({{"op", "create"}, {"algo", "tc-dqn"}, {"obs_dim", 2},
                                          {"action", Map{{"n", 3}}}}),
                             "session");
  auto step = [&](Map fields) {
    Map request{{"op", "step"}, {"session", s}, {"actor", "plant"}, {"obs", Array{0.1, -0.2}}};
    for (auto& field : fields) request.push_back(std::move(field));
    return client.call(std::move(request));
  };
  auto code = [](const Value& reply) { return text(at(reply, "error"), "code"); };
  CHECK(code(step({{"reset", true}, {"applied_action", 1}})) == "bad_field");  // nothing applied before a first step
  std::int64_t proposed = integer(step({{"reset", true}}), "action");
  int agreeing = 0;
  for (int t = 0; t < 6; ++t) {
    const std::int64_t applied = t % 2 == 0 ? proposed : (proposed + 1) % 3;  // agree on every other step
    agreeing += applied == proposed;
    const Value reply = step({{"reward", 1.0}, {"applied_action", applied}});
    proposed = integer(reply, "action");  // the reply still carries the session's own proposal
  }
  for (const Value& bad : {Value(3), Value(-1), Value("one"), Value(Array{1.0})}) {
    const Value refused = step({{"reward", 1.0}, {"applied_action", bad}});
    CHECK(code(refused) == "bad_field");
    CHECK_THAT(text(at(refused, "error"), "message"), Catch::Matchers::Contains("applied_action"));
  }
  step({{"reward", 1.0}});  // the stream goes on after the refusals; no applied action: not counted
  const Value stats = at(client.call({{"op", "stats"}, {"session", s}}), "stats");
  CHECK(integer(stats, "env_steps") == 7);
  CHECK(integer(at(stats, "applied_actions"), "steps") == 6);
  CHECK(integer(at(stats, "applied_actions"), "agreed") == agreeing);

  const std::string box = text(client.call({{"op", "create"}, {"algo", "ddpg"}, {"obs_dim", 1},
                                            {"action", Map{{"low", Array{-2.0}}, {"high", Array{2.0}}}}}),
                               "session");
  client.call({{"op", "step"}, {"session", box}, {"obs", Array{0.0}}, {"reset", true}});
  for (const Value& bad : {Value(Array{std::nan("")}), Value(Array{2.5}), Value(Array{0.0, 0.0})}) {
    CHECK(code(client.call({{"op", "step"}, {"session", box}, {"obs", Array{0.0}}, {"reward", 0.0},
                            {"applied_action", bad}})) == "bad_field");
  }
}

TEST_CASE("guard rails clip, hold and fall back through step, and configure replaces them",
          "[integration][ops][guards]") {
  testing::TestServer server(/*sync_learner=*/true);
  RawClient client(server.endpoint(), zmq::socket_type::dealer);
  auto code = [](const Value& reply) { return text(at(reply, "error"), "code"); };
  const Map action{{"n", 3}, {"low", Array{-1.0}}, {"high", Array{1.0}}};
  CHECK(code(client.call({{"op", "create"}, {"algo", "tc-hybrid"}, {"obs_dim", 2}, {"action", action},
                          {"guards", Map{{"action_low", Array{-2.0}}}}})) == "bad_field");
  const std::string s = text(client.call({{"op", "create"}, {"algo", "tc-hybrid"}, {"obs_dim", 2}, {"action", action},
                                          {"guards", Map{{"action_low", Array{-0.1}}, {"action_high", Array{0.1}},
                                                         {"safe_ranges", Array{Map{{"obs", 0}, {"low", 0.0}, {"high", 30.0}}}},
                                                         {"fallback_hold_steps", 1}}}}),
                             "session");
  auto step = [&](double temperature, Map fields) {
    Map request{{"op", "step"}, {"session", s}, {"actor", "plant"}, {"obs", Array{temperature, 0.5}}};
    for (auto& field : fields) request.push_back(std::move(field));
    return client.call(std::move(request));
  };
  const Value first = step(22.0, {{"reset", true}});
  CHECK(std::abs(array(at(first, "action"), "continuous")[0].number()) <= 0.1 + 1e-6);  // inside the tighter limits
  int guarded = first.find("guarded") != nullptr;
  for (int t = 0; t < 8; ++t) guarded += step(22.0, {{"reward", 0.0}}).find("guarded") != nullptr;
  CHECK(guarded > 0);  // an exploring agent proposes outside ±0.1 now and then

  const Value hot = step(31.0, {{"reward", 0.0}});
  CHECK(at(hot, "fallback") == Value(true));
  const Value missing = step(25.0, {{"reward", 0.0}});
  CHECK(code(missing) == "bad_field");
  CHECK_THAT(text(at(missing, "error"), "message"), Catch::Matchers::Contains("fallback"));
  const Map incumbent{{"discrete", 2}, {"continuous", Array{-1.0}}};  // the plant's own controller, outside the guards
  const Value hold = step(25.0, {{"reward", 0.0}, {"applied_action", incumbent}});
  CHECK(at(hold, "fallback") == Value(true));  // back in range, and held one more step
  const Value back = step(25.0, {{"reward", 0.0}, {"applied_action", incumbent}});
  CHECK(back.find("fallback") == nullptr);
  guarded += back.find("guarded") != nullptr;

  const Value stats = at(client.call({{"op", "stats"}, {"session", s}}), "stats");
  const Value& guards = at(stats, "guards");
  CHECK(integer(guards, "fallback_steps") == 2);
  CHECK(integer(guards, "fallbacks") == 1);
  CHECK(integer(guards, "clipped") == guarded);
  CHECK(array(at(guards, "config"), "action_low").size() == 1);
  CHECK(integer(at(stats, "applied_actions"), "steps") == 2);

  const Value configured = client.call({{"op", "configure"}, {"session", s}, {"guards", Map{{"max_change", Array{0.5}}}}});
  REQUIRE(configured.find("error") == nullptr);
  const Value after = at(client.call({{"op", "stats"}, {"session", s}}), "stats");
  CHECK(at(at(after, "guards"), "config").find("action_low") == nullptr);  // replaced whole
  CHECK(text(array(array(after, "configured").back(), "changes")[0], "name") == "guards");
  CHECK(code(client.call({{"op", "configure"}, {"session", s}, {"guards", Map{{"max_change", Array{0.0}}}}})) == "bad_field");
  CHECK(code(client.call({{"op", "configure"}, {"session", s}, {"guards", Map{}}, {"settings", Map{}}})) == "bad_field");
}

TEST_CASE("act answers inside a guarded session's bounds, says fallback out of its safe ranges, and unguarded skips both",
          "[integration][ops][guards]") {
  testing::TestServer server(/*sync_learner=*/true);
  RawClient client(server.endpoint(), zmq::socket_type::dealer);
  const Map action{{"n", 3}, {"low", Array{-1.0}}, {"high", Array{1.0}}};
  const std::string s = text(client.call({{"op", "create"}, {"algo", "tc-hybrid"}, {"obs_dim", 2}, {"action", action},
                                          {"guards", Map{{"action_low", Array{-0.1}}, {"action_high", Array{0.1}},
                                                         {"discrete_high", 1},
                                                         {"safe_ranges", Array{Map{{"obs", 0}, {"low", 0.0}, {"high", 30.0}}}}}}}),
                             "session");
  // Exploring, the policy proposes all over the box; 200 rows in range, then one out of it.
  Array rows;
  for (int i = 0; i < 200; ++i) rows.emplace_back(Array{20.0, 0.01 * i});
  rows.emplace_back(Array{35.0, 0.5});
  const Value guarded = client.call({{"op", "act"}, {"session", s}, {"obs", rows}});
  const Array& actions = array(guarded, "action");
  REQUIRE(actions.size() == 201);
  for (const Value& a : actions) {
    CHECK(std::abs(array(a, "continuous")[0].number()) <= 0.1 + 1e-6);
    CHECK(integer(a, "discrete") <= 1);
  }
  const Array& fallback = array(guarded, "fallback");
  REQUIRE(fallback.size() == 201);
  CHECK(fallback.back() == Value(true));
  CHECK(std::count(fallback.begin(), fallback.end(), Value(true)) == 1);
  CHECK(array(guarded, "guarded").size() == 201);
  // One observation out of range: the flag is a bool.
  const Value hot = client.call({{"op", "act"}, {"session", s}, {"obs", Array{35.0, 0.5}}});
  CHECK(at(hot, "fallback") == Value(true));
  // unguarded: the policy's own proposals, which leave the bounds now and then.
  const Value raw = client.call({{"op", "act"}, {"session", s}, {"obs", rows}, {"unguarded", true}});
  CHECK(raw.find("fallback") == nullptr);
  int outside = 0;
  for (const Value& a : array(raw, "action")) outside += std::abs(array(a, "continuous")[0].number()) > 0.1 + 1e-6;
  CHECK(outside > 0);
  // act is not a step: the guard counts stay with the steps.
  CHECK(integer(at(at(client.call({{"op", "stats"}, {"session", s}}), "stats"), "guards"), "clipped") == 0);
}

TEST_CASE("a create sent again with its token answers the session its first made", "[integration][ops]") {
  testing::TestServer server(/*sync_learner=*/true);
  RawClient client(server.endpoint());
  const Map create{{"op", "create"}, {"algo", "dqn"}, {"obs_dim", 2}, {"action", Map{{"n", 2}}}, {"token", "a1b2c3"}};
  const Value first = client.call(create);
  const Value again = client.call(create);
  CHECK(text(again, "session") == text(first, "session"));
  CHECK(at(again, "repeated") == Value(true));
  CHECK(first.find("repeated") == nullptr);
  CHECK(array(client.call({{"op", "list"}}), "sessions").size() == 1);
  Map other = create;
  other.back().second = "d4e5f6";
  CHECK(text(client.call(other), "session") != text(first, "session"));  // another token: another session
  // A closed session's token makes a new one.
  REQUIRE(at(client.call({{"op", "close"}, {"session", text(first, "session")}, {"discard", true}}), "ok") == Value(true));
  CHECK(text(client.call(create), "session") != text(first, "session"));
  CHECK(testing::error_code(client.call({{"op", "create"}, {"algo", "dqn"}, {"obs_dim", 2}, {"action", Map{{"n", 2}}},
                                         {"token", std::string(65, 'x')}})) == "bad_field");
}
