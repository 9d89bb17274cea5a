// The async learner as a pool of threads: sessions train in parallel, each keeps its own
// update-to-data ratio exactly, and a frozen or paused session holds no thread up.
#include <catch2/catch.hpp>

#include <chrono>
#include <thread>

#include "raw_client.h"
#include "reply_fields.h"
#include "test_server.h"

using namespace tcrl;
using proto::Array;
using proto::Map;
using proto::Value;
using testing::at;
using testing::integer;
using testing::RawClient;
using testing::text;

namespace {

std::string create(RawClient& client, const std::string& algo, double updates_per_step) {
  const bool box = algo == "tc-ddpg";
  const Map action = box ? Map{{"low", Array{-1.0}}, {"high", Array{1.0}}} : Map{{"n", 2}};
  return text(client.call({{"op", "create"}, {"algo", algo}, {"obs_dim", 2}, {"action", action},
                           {"config", Map{{"learning_starts", 8.0}, {"batch", 8.0}, {"updates_per_step", updates_per_step}}}}),
              "session");
}

// n transitions in batches of 10, each answered once the session's queue takes it, on a
// socket of its own (so from any thread: no Catch here). Returns how many were observed.
int observe(const std::string& endpoint, const std::string& session, bool box, int n) {
  zmq::context_t context(1);
  zmq::socket_t socket(context, zmq::socket_type::dealer);
  socket.set(zmq::sockopt::rcvtimeo, 60000);
  socket.set(zmq::sockopt::linger, 0);
  socket.connect(endpoint);
  int observed = 0;
  for (int start = 0; start < n; start += 10) {
    Array transitions;
    for (int i = start; i < start + 10; ++i) {
      const Value action = box ? Value(Array{0.25}) : Value(std::int64_t{i % 2});
      transitions.push_back(Map{{"obs", Array{0.01 * i, 0.5}}, {"action", action}, {"reward", 1.0},
                                {"next_obs", Array{0.01 * i + 0.01, 0.5}}, {"terminated", i % 25 == 24}});
    }
    const auto reply = testing::call_quietly(socket, {{"op", "observe"}, {"session", session}, {"transitions", transitions}});
    if (testing::code_of(reply) != "ok") return observed;
    observed += static_cast<int>(*reply->find("observed")->get_if<std::int64_t>());
  }
  return observed;
}

// The session's stats once its learner has taken every transition and run every step it owes.
Value settled(RawClient& client, const std::string& session, std::int64_t gradient_steps) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  for (;;) {
    Value stats = at(client.call({{"op", "stats"}, {"session", session}, {"last_episodes", 0}}), "stats");
    if (integer(stats, "pending_transitions") == 0 && integer(stats, "gradient_steps") >= gradient_steps) return stats;
    REQUIRE(std::chrono::steady_clock::now() < deadline);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

}  // namespace

TEST_CASE("a pool of learner threads trains sessions in parallel, each at its own ratio", "[integration][pool]") {
  auto options = testing::test_options(/*sync_learner=*/false);
  options.learner_threads = 3;
  options.max_learner_lag = 16;
  testing::TestServer server(options);
  RawClient client(server.endpoint());
  CHECK(integer(client.call({{"op", "hello"}}), "learner_threads") == 3);

  struct Case {
    std::string algo;
    double ratio;
    std::string session;
  };
  std::vector<Case> cases = {{"tc-dqn", 2.0, ""}, {"tc-ddpg", 0.5, ""}, {"dqn", 1.0, ""}, {"tc-ddpg", 3.0, ""}};
  for (Case& c : cases) c.session = create(client, c.algo, c.ratio);
  std::vector<int> observed(cases.size());
  std::vector<std::thread> feeders;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    feeders.emplace_back([&, i] { observed[i] = observe(server.endpoint(), cases[i].session, cases[i].algo == "tc-ddpg", 200); });
  }
  for (std::thread& t : feeders) t.join();
  CHECK(observed == std::vector<int>(cases.size(), 200));
  for (const Case& c : cases) {
    INFO(c.algo << " at " << c.ratio);
    // 200 transitions, owing from the 8th on: exactly floor(193 * ratio), whichever thread ran them.
    const auto expected = static_cast<std::int64_t>(193 * c.ratio);
    const Value stats = settled(client, c.session, expected);
    CHECK(integer(stats, "env_steps") == 200);
    CHECK(integer(stats, "gradient_steps") == expected);
  }
}

TEST_CASE("a frozen session leaves the pool to the others", "[integration][pool][configure]") {
  auto options = testing::test_options(/*sync_learner=*/false);
  options.learner_threads = 2;
  testing::TestServer server(options);
  RawClient client(server.endpoint());
  const std::string frozen = create(client, "tc-dqn", 1.0), busy = create(client, "tc-dqn", 1.0);
  REQUIRE(at(client.call({{"op", "configure"}, {"session", frozen}, {"settings", Map{{"learning", false}}}}), "ok") ==
          Value(true));
  CHECK(observe(server.endpoint(), frozen, false, 100) == 100);
  CHECK(observe(server.endpoint(), busy, false, 100) == 100);
  CHECK(integer(settled(client, busy, 93), "gradient_steps") == 93);
  const Value still = settled(client, frozen, 0);
  CHECK(integer(still, "env_steps") == 100);
  CHECK(integer(still, "gradient_steps") == 0);
}

TEST_CASE("a session whose gradient steps are long learns in a lane of its own, and holds no other session up",
          "[integration][pool][offline]") {
  auto options = testing::test_options(/*sync_learner=*/false);
  options.learner_threads = 1;  // one thread for the short steps, one (the default) for the long
  testing::TestServer server(options);
  RawClient client(server.endpoint());
  CHECK(integer(client.call({{"op", "hello"}}), "long_step_threads") == 1);
  // 512-wide nets and batches: a gradient step of about 2 GFLOP, tens of ms.
  const std::string heavy = text(client.call({{"op", "create"}, {"algo", "tc-dqn"}, {"obs_dim", 2}, {"action", Map{{"n", 2}}},
                                              {"config", Map{{"hidden", Array{512.0, 512.0}}, {"batch", 512.0},
                                                             {"learning_starts", 512.0}}}}),
                                 "session");
  CHECK(observe(server.endpoint(), heavy, false, 600) == 600);
  settled(client, heavy, 89);  // what the update ratio owes the 600 transitions
  REQUIRE(at(client.call({{"op", "train_offline"}, {"session", heavy}, {"gradient_steps", 1'000'000}}), "ok") ==
          Value(true));
  // A small session is fed and trained in full while the heavy one still owes hours of steps.
  const std::string light = create(client, "tc-dqn", 1.0);
  CHECK(observe(server.endpoint(), light, false, 200) == 200);
  const Value stats = settled(client, light, 193);
  CHECK(integer(stats, "gradient_steps") == 193);
  CHECK(text(stats, "learner_lane") == "short-step");
  const Value heavy_stats = at(client.call({{"op", "stats"}, {"session", heavy}, {"last_episodes", 0}}), "stats");
  CHECK(integer(heavy_stats, "gradient_steps_owed") > 900'000);
  CHECK(text(heavy_stats, "learner_lane") == "long-step");
  CHECK(at(heavy_stats, "gradient_step_ms").get_if<double>() != nullptr);
}
