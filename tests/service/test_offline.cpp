// train_offline through a live server: the gradient steps it asks for run on the replay
// buffer with no env steps (sync between requests, async by the learner threads, while the
// server serves), and a request it cannot honour is refused.
#include <catch2/catch.hpp>

#include <chrono>
#include <filesystem>
#include <optional>

#include "proto/codec.h"
#include "raw_client.h"
#include "reply_fields.h"
#include "test_server.h"

using namespace tcrl;
using proto::Array;
using proto::Map;
using proto::Value;
using testing::array;
using testing::error_code;
using testing::error_message;
using testing::at;
using testing::integer;
using testing::RawClient;
using testing::text;

namespace {

std::string create_dqn(RawClient& client) {
  return text(client.call({{"op", "create"}, {"algo", "dqn"}, {"obs_dim", 2}, {"action", Map{{"n", 3}}},
                           {"config", Map{{"learning_starts", 150}, {"batch", 16}}}}),
              "session");
}

// n transitions of a made-up history, sent with observe.
void import_history(RawClient& client, const std::string& session, int n) {
  Array transitions;
  for (int i = 0; i < n; ++i) {
    const double x = i / static_cast<double>(n);
    transitions.emplace_back(Map{{"obs", Array{x, -x}}, {"action", i % 3}, {"reward", x},
                                 {"next_obs", Array{x + 0.01, -x}}, {"terminated", false}, {"truncated", false}});
  }
  REQUIRE(integer(client.call({{"op", "observe"}, {"session", session}, {"transitions", std::move(transitions)}}),
                  "observed") == n);
}

Value stats_of(RawClient& client, const std::string& session) {
  return at(client.call({{"op", "stats"}, {"session", session}}), "stats");
}

}  // namespace

TEST_CASE("a sync session runs its offline gradient steps between requests, its own steps waiting for them",
          "[integration][offline]") {
  testing::TestServer server(/*sync_learner=*/true);
  RawClient client(server.endpoint(), zmq::socket_type::dealer);
  const std::string s = create_dqn(client);
  CHECK(error_code(client.call({{"op", "train_offline"}, {"session", s}, {"gradient_steps", 10}})) == "bad_field");  // nothing held
  import_history(client, s, 100);
  const Value warming = client.call({{"op", "train_offline"}, {"session", s}, {"gradient_steps", 10}});
  CHECK(error_code(warming) == "bad_field");  // its transitions wait for the input warm-up
  CHECK_THAT(error_message(warming), Catch::Matchers::Contains("warm-up"));
  import_history(client, s, 100);
  const std::int64_t online = integer(stats_of(client, s), "gradient_steps");  // what the update ratio owed
  const Value reply = client.call({{"op", "train_offline"}, {"session", s}, {"gradient_steps", 300}});
  REQUIRE(reply.find("error") == nullptr);
  CHECK(integer(reply, "gradient_steps_owed") == 300);  // owed, not run: the reply does not wait
  CHECK(text(array(reply, "changes")[0], "name") == "train_offline");
  // A step of the session waits for them, so it learns as it would have after them.
  const Value stepped = client.call({{"op", "step"}, {"session", s}, {"obs", Array{0.0, 0.0}}, {"reset", true}});
  REQUIRE(stepped.find("action") != nullptr);
  client.call({{"op", "step"}, {"session", s}, {"obs", Array{0.1, 0.0}}, {"reward", 1.0}});
  const Value stats = stats_of(client, s);
  CHECK(integer(stats, "gradient_steps_owed") == 0);
  CHECK(integer(stats, "env_steps") == 201);
  CHECK(integer(stats, "gradient_steps") == online + 300 + 1);  // and the step's own
  CHECK(text(array(array(stats, "configured").back(), "changes")[0], "name") == "train_offline");

  for (const Value& bad : {Value(0), Value(-5), Value(100'000'001), Value("many"), Value(2.5)}) {
    const Value refused = client.call({{"op", "train_offline"}, {"session", s}, {"gradient_steps", bad}});
    CHECK(error_code(refused) == "bad_field");
    CHECK_THAT(error_message(refused), Catch::Matchers::Contains("gradient_steps"));
  }
  REQUIRE(client.call({{"op", "configure"}, {"session", s}, {"settings", Map{{"learning", false}}}}).find("error") ==
          nullptr);
  const Value off = client.call({{"op", "train_offline"}, {"session", s}, {"gradient_steps", 10}});
  CHECK(error_code(off) == "bad_field");
  CHECK_THAT(error_message(off), Catch::Matchers::Contains("learning is off"));
  CHECK(integer(stats_of(client, s), "gradient_steps") == online + 301);
}

TEST_CASE("a sync server with 10^8 offline steps owed serves every other request, saves, and stops at once",
          "[integration][offline][durability]") {
  const auto state = testing::fresh_state_dir("offline-sync-debt");
  std::optional<testing::TestServer> server(std::in_place, /*sync_learner=*/true, state.string());
  RawClient client(server->endpoint(), zmq::socket_type::dealer);
  const std::string s = create_dqn(client);
  import_history(client, s, 200);
  const std::string other = create_dqn(client);
  const Value reply = client.call({{"op", "train_offline"}, {"session", s}, {"gradient_steps", 100'000'000}});
  REQUIRE(reply.find("error") == nullptr);
  // The debt has no room for more.
  const Value more = client.call({{"op", "train_offline"}, {"session", s}, {"gradient_steps", 10'000'000}});
  CHECK(error_code(more) == "bad_field");
  CHECK_THAT(error_message(more), Catch::Matchers::Contains("at most 100000000 may be owed"));
  // Everything else is answered meanwhile: another session's steps, stats, a save.
  CHECK(client.call({{"op", "step"}, {"session", other}, {"obs", Array{0.0, 0.0}}, {"reset", true}}).find("action") !=
        nullptr);
  CHECK(integer(stats_of(client, s), "gradient_steps_owed") > 0);
  const Value saved = client.call({{"op", "save"}, {"session", s}});
  CHECK(saved.find("error") == nullptr);
  // Stopping (what SIGTERM does) ends the slices: the debt stays owed, kept in the checkpoint.
  server->stop();
  server.reset();
  testing::TestServer restarted(/*sync_learner=*/true, state.string());
  RawClient again(restarted.endpoint(), zmq::socket_type::dealer);
  const std::int64_t owed = integer(stats_of(again, s), "gradient_steps_owed");
  CHECK(owed > 99'000'000);
  // Learning off then on forgives the debt, and the session's steps are served again.
  REQUIRE(again.call({{"op", "configure"}, {"session", s}, {"settings", Map{{"learning", false}}}}).find("error") == nullptr);
  REQUIRE(again.call({{"op", "configure"}, {"session", s}, {"settings", Map{{"learning", true}}}}).find("error") == nullptr);
  CHECK(integer(stats_of(again, s), "gradient_steps_owed") == 0);
  CHECK(again.call({{"op", "step"}, {"session", s}, {"obs", Array{0.0, 0.0}}, {"reset", true}}).find("action") != nullptr);
  std::filesystem::remove_all(state);
}

TEST_CASE("an async session's learner runs the offline steps while the server serves", "[integration][offline]") {
  testing::TestServer server(/*sync_learner=*/false);
  RawClient client(server.endpoint(), zmq::socket_type::dealer);
  const std::string s = create_dqn(client);
  import_history(client, s, 200);
  // The observed transitions reach the replay buffer through the learner's queue, which
  // also runs what the update ratio owes them: one step for each from the 150th (a batch of
  // 16 and learning_starts 150).
  const std::int64_t online = 200 - 149;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  Value reply;
  while (std::chrono::steady_clock::now() < deadline) {
    const Value before = stats_of(client, s);
    if (integer(before, "pending_transitions") > 0 || integer(before, "gradient_steps") < online) continue;
    reply = client.call({{"op", "train_offline"}, {"session", s}, {"gradient_steps", 2000}});
    break;
  }
  REQUIRE(reply.find("error") == nullptr);
  // It answers at once; a step meanwhile is served.
  CHECK(client.call({{"op", "step"}, {"session", s}, {"obs", Array{0.0, 0.0}}, {"reset", true}}).find("action") !=
        nullptr);
  Value stats;
  do {
    stats = stats_of(client, s);
  } while (integer(stats, "gradient_steps_owed") > 0 && std::chrono::steady_clock::now() < deadline);
  CHECK(integer(stats, "gradient_steps_owed") == 0);
  CHECK(integer(stats, "gradient_steps") == online + 2000);
  CHECK(integer(stats, "env_steps") == 200);
}
