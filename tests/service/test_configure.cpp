// The configure op through a live server: a session's live settings change while it
// trains (learning frozen and resumed without a burst, a new learning rate and exploration
// schedule), the change shows in stats and survives a restart, and every bad request is
// refused with the reason, changing nothing.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <limits>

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
using testing::RawClient;
using testing::text;

namespace {

std::string create(RawClient& client) {
  return text(client.call({{"op", "create"}, {"algo", "tc-dqn"}, {"obs_dim", 2}, {"action", Map{{"n", 2}}},
                           {"seed", 3}, {"config", Map{{"learning_starts", 20.0}, {"batch", 8.0}}}}),
              "session");
}

// n steps on one stream, an episode end every 10.
void train(RawClient& client, const std::string& session, int n) {
  for (int t = 0; t < n; ++t) {
    Map step = {{"op", "step"}, {"session", session}, {"obs", Array{0.01 * (t % 10), 0.5}}};
    if (t % 10 == 0) {
      step.emplace_back("reset", true);
    } else {
      step.emplace_back("reward", 1.0);
      step.emplace_back("terminated", t % 10 == 9);
    }
    REQUIRE(at(client.call(std::move(step)), "ok") == Value(true));
  }
}

Value stats(RawClient& client, const std::string& session) {
  return at(client.call({{"op", "stats"}, {"session", session}, {"last_episodes", 0}}), "stats");
}

Value configure(RawClient& client, const std::string& session, Map settings) {
  return client.call({{"op", "configure"}, {"session", session}, {"settings", std::move(settings)}});
}

using testing::error_code;
using testing::error_message;

// The change's entry for name: {from, to}.
std::pair<std::string, std::string> change_of(const Value& reply, const std::string& name) {
  for (const Value& c : array(reply, "changes")) {
    if (text(c, "name") == name) return {text(c, "from"), text(c, "to")};
  }
  FAIL("no change of " << name);
  return {};
}

}  // namespace

TEST_CASE("configure freezes, steers and resumes a live session", "[integration][configure]") {
  testing::TestServer server(/*sync_learner=*/true);
  RawClient client(server.endpoint());
  const std::string session = create(client);
  train(client, session, 40);
  const Value before = stats(client, session);
  const std::int64_t trained = integer(before, "gradient_steps");
  CHECK(trained == 17);  // 36 transitions in 40 steps: one gradient step each from the 20th on
  CHECK(at(before, "learning") == Value(true));
  CHECK(array(before, "configured").empty());

  const Value frozen = configure(client, session, {{"learning", false}, {"lr", 0.0005}, {"eps_end", 0.0}});
  REQUIRE(at(frozen, "ok") == Value(true));
  CHECK(text(frozen, "session") == session);
  CHECK(integer(frozen, "env_steps") == integer(before, "env_steps"));
  CHECK(at(frozen, "time").is_number());
  CHECK(at(frozen, "learning") == Value(false));
  CHECK(frozen.find("saved") == nullptr);  // no state dir
  CHECK(change_of(frozen, "learning") == std::pair<std::string, std::string>{"true", "false"});
  CHECK(change_of(frozen, "lr") == std::pair<std::string, std::string>{"0.0015", "5e-04"});
  CHECK(change_of(frozen, "eps_end") == std::pair<std::string, std::string>{"0.05", "0"});
  // eps_start, not given, is where epsilon was: the schedule goes on from there.
  const double epsilon = at(before, "epsilon").number();
  CHECK(std::stod(change_of(frozen, "eps_start").second) == Approx(epsilon).epsilon(1e-5));

  train(client, session, 30);
  const Value off = stats(client, session);
  CHECK(integer(off, "gradient_steps") == trained);  // no learning while frozen
  CHECK(integer(off, "env_steps") == integer(before, "env_steps") + 27);
  CHECK(at(off, "learning") == Value(false));
  CHECK(text(at(off, "config"), "lr") == "5e-04");
  CHECK(text(at(off, "config"), "eps_end") == "0");
  CHECK(at(off, "epsilon").number() < epsilon);  // decaying from the new start, over the new schedule
  const Array& configured = array(off, "configured");
  REQUIRE(configured.size() == 1);
  CHECK(integer(configured[0], "env_steps") == integer(before, "env_steps"));
  CHECK(array(configured[0], "changes").size() == 4);

  REQUIRE(at(configure(client, session, {{"learning", true}}), "ok") == Value(true));
  train(client, session, 10);
  const Value on = stats(client, session);
  // Nothing owed for the 27 transitions seen while frozen: one gradient step per new transition.
  CHECK(integer(on, "gradient_steps") == trained + (integer(on, "env_steps") - integer(off, "env_steps")));
  CHECK(array(on, "configured").size() == 2);
}

TEST_CASE("configure refuses what cannot change live, bad values and bad requests, changing nothing",
          "[integration][configure]") {
  testing::TestServer server(/*sync_learner=*/true);
  RawClient client(server.endpoint());
  const std::string session = create(client);
  train(client, session, 25);
  const Value before = stats(client, session);

  struct Case {
    Map settings;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{{"hidden", Array{8.0}}}, "hidden cannot change on a live session"},
      {{{"replay_capacity", 100.0}}, "replay buffer"},
      {{{"obs_scaling", "running"}}, "scaled with it"},
      {{{"gamma", 0.9}}, "learning rule"},
      {{{"lr", 0.0001}, {"batch", 16.0}}, "batch cannot change"},  // one refused name refuses all
      {{{"warp", 9.0}}, "unknown setting 'warp' for tc-dqn"},
      {{{"lr", -1.0}}, "lr = -1 is out of range"},
      {{{"lr", std::numeric_limits<double>::quiet_NaN()}}, "lr"},
      {{{"eps_decay_steps", 1.5}}, "eps_decay_steps"},
      {{{"learning", "no"}}, "learning must be true or false"},
      {{{"eps_schedule", "sideways"}}, "eps_schedule"},
      {{}, "settings is empty"},
  };
  for (const Case& c : cases) {
    INFO(c.message);
    const Value reply = configure(client, session, c.settings);
    CHECK(error_code(reply) == "bad_field");
    CHECK_THAT(error_message(reply), Catch::Contains(c.message));
  }
  const Value not_a_map = client.call({{"op", "configure"}, {"session", session}, {"settings", Array{1.0}}});
  CHECK(error_code(not_a_map) == "bad_field");
  CHECK_THAT(error_message(not_a_map), Catch::Contains("settings must be a map"));
  const Value missing = client.call({{"op", "configure"}, {"session", session}});
  CHECK(error_code(missing) == "bad_field");
  CHECK_THAT(error_message(missing), Catch::Contains("configure needs settings"));
  CHECK(error_code(configure(client, "0123456789abcdef", {{"learning", false}})) == "unknown_session");

  const Value after = stats(client, session);
  CHECK(at(after, "config") == at(before, "config"));
  CHECK(at(after, "learning") == Value(true));
  CHECK(array(after, "configured").empty());
  train(client, session, 5);  // and it learns on
  CHECK(integer(stats(client, session), "gradient_steps") > integer(before, "gradient_steps"));
}

TEST_CASE("a configured session is on disk before the reply and comes back so", "[integration][configure]") {
  const auto dir = testing::fresh_state_dir("configure");
  std::string session;
  std::int64_t gradient_steps = 0;
  {
    testing::TestServer server(/*sync_learner=*/false, dir.string());
    RawClient client(server.endpoint());
    session = create(client);
    train(client, session, 40);
    const Value reply = configure(client, session, {{"learning", false}, {"eps_end", 0.01}, {"updates_per_step", 0.5}});
    REQUIRE(at(reply, "ok") == Value(true));
    CHECK(std::filesystem::path(text(reply, "saved")) == dir / (session + ".ckpt"));
    CHECK(std::filesystem::exists(dir / (session + ".ckpt")));
    gradient_steps = integer(stats(client, session), "gradient_steps");
  }
  testing::TestServer server(/*sync_learner=*/true, dir.string());
  REQUIRE(server.restored() == 1);
  RawClient client(server.endpoint());
  const Value restored = stats(client, session);
  CHECK(at(restored, "learning") == Value(false));
  CHECK(text(at(restored, "config"), "eps_end") == "0.01");
  CHECK(text(at(restored, "config"), "updates_per_step") == "0.5");
  CHECK(integer(restored, "gradient_steps") == gradient_steps);
  REQUIRE(array(restored, "configured").size() == 1);
  CHECK(array(array(restored, "configured")[0], "changes").size() == 4);  // learning, eps_start, eps_end, updates_per_step
  train(client, session, 10);
  CHECK(integer(stats(client, session), "gradient_steps") == gradient_steps);  // still frozen
  REQUIRE(at(configure(client, session, {{"learning", true}}), "ok") == Value(true));
  train(client, session, 10);
  // Half a gradient step per new transition (9 in 10 steps), none for the frozen ones.
  CHECK(integer(stats(client, session), "gradient_steps") == gradient_steps + 4);
  std::filesystem::remove_all(dir);
}
