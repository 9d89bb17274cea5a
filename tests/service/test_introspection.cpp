// What stats and list say about a session: how it was made (algo, every setting, seed,
// action space), when it was made and last used, a summary, and as much of its episode
// history as asked for, each entry with its env step, time and actor; all of it kept
// across a restart.
#include <catch2/catch.hpp>

#include <chrono>

#include "raw_client.h"
#include "reply_fields.h"
#include "service/session.h"
#include "test_server.h"

using namespace tcrl;
using proto::Array;
using proto::Map;
using proto::Value;
using testing::array;
using testing::at;
using testing::integer;
using testing::RawClient;
using testing::text;

namespace {

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// episodes episodes of three steps each on actor, rewards 1, 2, 3 (return 6 + e).
void run_episodes(RawClient& client, const std::string& session, const std::string& actor, int episodes) {
  for (int e = 0; e < episodes; ++e) {
    REQUIRE(at(client.call({{"op", "step"}, {"session", session}, {"actor", actor}, {"obs", Array{0.0, 0.0}},
                            {"reset", true}}),
               "ok") == Value(true));
    for (int t = 1; t <= 3; ++t) {
      const double reward = t + (t == 3 ? e : 0);
      REQUIRE(at(client.call({{"op", "step"}, {"session", session}, {"actor", actor}, {"obs", Array{0.1 * t, 0.0}},
                              {"reward", reward}, {"terminated", t == 3}}),
                 "ok") == Value(true));
    }
  }
}

Value stats(RawClient& client, const std::string& session, Map extra = {}) {
  Map request = {{"op", "stats"}, {"session", session}};
  for (auto& field : extra) request.push_back(std::move(field));
  const Value reply = client.call(std::move(request));
  REQUIRE(at(reply, "ok") == Value(true));
  return at(reply, "stats");
}

}  // namespace

TEST_CASE("stats and list say how a session was made and when it was last used", "[integration][introspection]") {
  testing::TestServer server(/*sync_learner=*/true);
  RawClient client(server.endpoint());
  const double before = unix_now();
  const std::string session = text(client.call({{"op", "create"}, {"algo", "tc-dqn"}, {"obs_dim", 2},
                                                {"action", Map{{"n", 3}}}, {"seed", 7}, {"name", "ahu"},
                                                {"config", Map{{"lr", 0.002}}}}),
                                   "session");
  const Value made = stats(client, session);
  CHECK(text(made, "algo") == "tc-dqn");
  CHECK(integer(made, "seed") == 7);
  CHECK(integer(made, "obs_dim") == 2);
  CHECK(at(made, "action") == Value(Map{{"n", 3}}));
  CHECK(text(at(made, "config"), "lr") == "0.002");      // what the client set
  CHECK(text(at(made, "config"), "gamma") == "0.995");   // and every default beside it
  const double created = at(made, "created_at").number();
  CHECK((created >= before - 1 && created <= unix_now() + 1));
  CHECK(at(made, "last_active_at").number() == created);  // not used yet

  run_episodes(client, session, "north", 1);
  const Value used = stats(client, session);
  CHECK(at(used, "last_active_at").number() >= created);
  CHECK(at(used, "created_at").number() == created);

  const std::string box = text(client.call({{"op", "create"}, {"algo", "ddpg"}, {"obs_dim", 1},
                                            {"action", Map{{"low", Array{-1.0}}, {"high", Array{2.0}}}}}),
                               "session");
  const Value listed = client.call({{"op", "list"}});
  const Array& sessions = array(listed, "sessions");
  REQUIRE(sessions.size() == 2);
  for (const Value& entry : sessions) {
    const bool is_box = text(entry, "session") == box;
    CHECK(text(entry, "algo") == (is_box ? "ddpg" : "tc-dqn"));
    CHECK(at(entry, "action") == (is_box ? Value(Map{{"low", Array{-1.0}}, {"high", Array{2.0}}}) : Value(Map{{"n", 3}})));
    CHECK(at(at(entry, "config"), "gamma").get_if<std::string>() != nullptr);
    CHECK(at(entry, "created_at").number() > 0);
  }
}

TEST_CASE("stats gives as much of the episode history as asked for, and a summary", "[integration][introspection]") {
  testing::TestServer server(/*sync_learner=*/true);
  RawClient client(server.endpoint());
  const std::string session = text(client.call({{"op", "create"}, {"algo", "dqn"}, {"obs_dim", 2},
                                                {"action", Map{{"n", 2}}}}),
                                   "session");
  run_episodes(client, session, "north", 3);  // returns 6, 7, 8
  run_episodes(client, session, "south", 2);  // returns 6, 7

  const Value all = stats(client, session);
  CHECK(array(all, "returns") == Array{6.0, 7.0, 8.0, 6.0, 7.0});  // as before: every kept return
  CHECK(all.find("history") == nullptr);
  const Value& summary = at(all, "summary");
  CHECK(integer(summary, "episodes") == 5);
  CHECK(at(summary, "last_return").number() == 7.0);
  CHECK(at(summary, "mean_return_100").number() == Approx(6.8));

  const Value last_two = stats(client, session, {{"last_episodes", 2}});
  CHECK(array(last_two, "returns") == Array{6.0, 7.0});
  const Array& history = array(last_two, "history");
  REQUIRE(history.size() == 2);
  CHECK(integer(history[0], "episode") == 3);
  CHECK(text(history[0], "actor") == "south");
  CHECK(integer(history[0], "length") == 3);
  CHECK(integer(history[0], "env_steps") == 12);  // the 12th transition ended it
  CHECK(integer(history[1], "env_steps") == 15);
  CHECK(at(history[1], "time").number() >= at(history[0], "time").number());

  const Value since = stats(client, session, {{"since_episode", 1}});
  CHECK(array(since, "returns") == Array{7.0, 8.0, 6.0, 7.0});
  CHECK(integer(array(since, "history")[0], "episode") == 1);
  CHECK(array(stats(client, session, {{"since_episode", 99}}), "returns").empty());
  CHECK(array(stats(client, session, {{"last_episodes", 0}}), "history").empty());

  for (const Map& bad : {Map{{"last_episodes", -1}}, Map{{"since_episode", "x"}},
                         Map{{"last_episodes", 1}, {"since_episode", 1}}}) {
    Map request = {{"op", "stats"}, {"session", session}};
    for (const auto& field : bad) request.push_back(field);
    const Value reply = client.call(std::move(request));
    CHECK(text(at(reply, "error"), "code") == "bad_field");
  }
}

TEST_CASE("the history, creation and last-use times survive a restart", "[integration][introspection][checkpoint]") {
  const auto dir = testing::fresh_state_dir("introspection");
  std::string session;
  Value before;
  {
    testing::TestServer server(true, dir.string());
    RawClient client(server.endpoint());
    session = text(client.call({{"op", "create"}, {"algo", "dqn"}, {"obs_dim", 2}, {"action", Map{{"n", 2}}}}),
                   "session");
    run_episodes(client, session, "north", 2);
    before = stats(client, session, {{"last_episodes", 10}});
  }
  testing::TestServer server(true, dir.string());
  RawClient client(server.endpoint());
  const Value after = stats(client, session, {{"last_episodes", 10}});
  CHECK(at(after, "history") == at(before, "history"));
  CHECK(at(after, "created_at") == at(before, "created_at"));
  CHECK(at(after, "last_active_at") == at(before, "last_active_at"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("steps per second are measured over the last minute of samples", "[introspection]") {
  service::StepRates rates;
  CHECK(rates.env_steps_per_second() == 0.0);
  rates.sample(1000.0, 0, 0);
  rates.sample(1000.5, 50, 10);
  CHECK(rates.env_steps_per_second() == 0.0);  // less than a second apart
  rates.sample(1002.0, 200, 40);
  CHECK(rates.env_steps_per_second() == Approx(100.0));
  CHECK(rates.gradient_steps_per_second() == Approx(20.0));
  for (int s = 3; s <= 200; ++s) rates.sample(1000.0 + s, 100 * s, 0);
  CHECK(rates.env_steps_per_second() == Approx(100.0));  // the old samples have left the window
  rates.sample(1201.0, 100 * 200, 0);  // stopped
  CHECK(rates.env_steps_per_second() < 100.0);
}

TEST_CASE("create starts from a named preset, with the session's config on top", "[integration][introspection]") {
  testing::TestServer server(/*sync_learner=*/true);
  RawClient client(server.endpoint());
  const auto create = [&](Map fields) {
    Map request = {{"op", "create"}, {"obs_dim", 2}};
    for (auto& field : fields) request.push_back(std::move(field));
    return client.call(std::move(request));
  };
  const Value paper = create({{"algo", "tc-dqn"}, {"action", Map{{"n", 2}}}, {"preset", "paper"},
                              {"config", Map{{"lr", 0.002}}}});
  const Value paper_config = at(stats(client, text(paper, "session")), "config");
  CHECK(text(paper_config, "hidden") == "24,24");
  CHECK(text(paper_config, "target_update") == "episode");
  CHECK(text(paper_config, "lr") == "0.002");  // the config wins over the preset

  const Value building = create({{"algo", "tc-hybrid"}, {"action", Map{{"n", 2}, {"low", Array{0.0}}, {"high", Array{1.0}}}},
                                 {"preset", "building-15min"}});
  const Value building_config = at(stats(client, text(building, "session")), "config");
  CHECK(text(building_config, "dqn_gamma") == "0.95");
  CHECK(text(building_config, "dqn_lr") == "0.003");
  CHECK(text(building_config, "ddpg_gamma") == "0.99");
  CHECK(text(building_config, "ddpg_twin_critic") == "true");
  CHECK(text(building_config, "dqn_double_dqn") == "false");  // the preset leaves the rest at the defaults
  CHECK(text(building_config, "obs_scaling") == "running");

  const Value ours = create({{"algo", "ddpg"}, {"action", Map{{"low", Array{0.0}}, {"high", Array{1.0}}}}, {"preset", "tcrl"}});
  CHECK(text(at(stats(client, text(ours, "session")), "config"), "noise") == "gaussian");

  const Value unknown = create({{"algo", "dqn"}, {"action", Map{{"n", 2}}}, {"preset", "fast"}});
  CHECK(text(at(unknown, "error"), "code") == "bad_field");
  CHECK_THAT(text(at(unknown, "error"), "message"), Catch::Contains("tcrl, paper, building-15min"));
  const Value no_hybrid = create({{"algo", "hybrid"}, {"action", Map{{"n", 2}, {"low", Array{0.0}}, {"high", Array{1.0}}}},
                                  {"preset", "paper"}});
  CHECK(text(at(no_hybrid, "error"), "code") == "bad_field");
}
