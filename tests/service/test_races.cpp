// Racing clients on shared sessions: act, step, observe, stats, save, configure and close from eight
// threads at once against a pool of two learner threads and the checkpoint writer. Every reply must be
// well formed with an expected code, and the server must serve on. CI also runs this under
// ThreadSanitizer (scripts/sanitize.sh), where any data race in tcrl's code fails it.
#include <catch2/catch.hpp>

#include <array>
#include <atomic>
#include <filesystem>
#include <random>
#include <set>
#include <thread>

#include "raw_client.h"
#include "reply_fields.h"
#include "test_server.h"

using namespace tcrl;
using proto::Array;
using proto::Map;
using proto::Value;
using testing::at;
using testing::RawClient;
using testing::call_quietly;
using testing::code_of;
using testing::text;


TEST_CASE("eight clients racing act, step, observe, stats, save, configure and close on shared sessions", "[races]") {
  const auto dir = std::filesystem::temp_directory_path() / ("tcrl-races-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  auto options = testing::test_options(/*sync_learner=*/false, dir.string());
  options.max_actors_per_session = 64;
  options.max_learner_lag = 4;
  options.learner_threads = 2;  // the sessions also train in parallel
  testing::TestServer server(options);
  RawClient admin(server.endpoint());
  const auto create = [&](bool box) {
    Map action = box ? Map{{"low", Array{-1.0}}, {"high", Array{1.0}}} : Map{{"n", 2}};
    Map config = box ? Map{{"actor_hidden", Array{16.0}}, {"critic_hidden", Array{16.0}}, {"batch", 8.0},
                           {"learning_starts", 16.0}, {"replay_capacity", 512.0}, {"noise", "ou"}}
                     : Map{{"hidden", Array{16.0}}, {"batch", 8.0}, {"learning_starts", 16.0},
                           {"replay_capacity", 512.0}};
    return text(admin.call({{"op", "create"}, {"algo", box ? "tc-ddpg" : "tc-dqn"}, {"obs_dim", 3},
                            {"action", action}, {"config", config}}),
                "session");
  };
  const std::vector<std::string> sessions = {create(false), create(true), create(false)};

  const std::set<std::string> allowed = {"ok", "unknown_session", "limit", "bad_field"};
  std::atomic<int> replies{0}, unexpected{0}, closes{0};
  std::vector<std::thread> clients;
  for (int c = 0; c < 8; ++c) {
    clients.emplace_back([&, c] {
      zmq::context_t context(1);
      zmq::socket_t client(context, zmq::socket_type::dealer);
      client.set(zmq::sockopt::rcvtimeo, 20000);
      client.set(zmq::sockopt::linger, 0);
      client.connect(server.endpoint());
      std::mt19937_64 rng(static_cast<std::uint64_t>(c) + 1);
      const std::string actor = "actor" + std::to_string(c);
      for (int i = 0; i < 500; ++i) {
        const std::string& session = sessions[rng() % sessions.size()];
        const bool box = session == sessions[1];
        const Array obs = {0.01 * static_cast<double>(i % 13), -0.2, 0.3};
        const Value action = box ? Value(Array{0.25}) : Value(std::int64_t{1});
        Map body;
        if (c == 0 && i == 75) {  // halfway through, one session goes while the others race on it
          body = {{"op", "close"}, {"session", sessions[2]}};
          ++closes;
        } else switch (rng() % 12) {
          case 0: body = {{"op", "stats"}, {"session", session}}; break;
          case 1: body = {{"op", "save"}, {"session", session}}; break;
          case 2: body = {{"op", "act"}, {"session", session}, {"obs", Array{Value(obs), Value(obs)}}}; break;
          case 3:
            body = {{"op", "observe"}, {"session", session},
                    {"transitions", Array{Map{{"obs", obs}, {"action", action}, {"reward", 0.5}, {"next_obs", obs}},
                                          Map{{"obs", obs}, {"action", action}, {"reward", -0.5}, {"next_obs", obs},
                                              {"terminated", true}}}}};
            break;
          case 4: body = {{"op", "list"}}; break;
          case 5:  // live settings change under the learner and the checkpoint writer
            body = {{"op", "configure"}, {"session", session},
                    {"settings", Map{{"learning", rng() % 4 != 0}, {box ? "noise_sigma" : "eps_end", 0.01 * (rng() % 5)}}}};
            break;
          default:
            body = {{"op", "step"}, {"session", session}, {"actor", actor}, {"obs", obs}, {"reward", 1.0},
                    {"truncated", i % 40 == 39}};
        }
        const std::string code = code_of(call_quietly(client, std::move(body)));
        ++replies;
        if (allowed.count(code) == 0) ++unexpected;
      }
    });
  }
  for (auto& t : clients) t.join();
  CHECK(replies == 8 * 500);
  CHECK(unexpected == 0);
  CHECK(closes > 0);
  // The server still creates, trains and answers.
  const std::string fresh = create(false);
  for (int t = 0; t < 40; ++t) {
    Map step = {{"op", "step"}, {"session", fresh}, {"obs", Array{0.1, 0.2, 0.3}}};
    if (t == 0) step.emplace_back("reset", true); else step.emplace_back("reward", 1.0);
    REQUIRE(at(admin.call(step), "ok") == Value(true));
  }
  CHECK(testing::integer(at(admin.call({{"op", "stats"}, {"session", fresh}}), "stats"), "env_steps") == 39);
  std::filesystem::remove_all(dir);
}

TEST_CASE("observes larger than the learner's queue go on through periodic checkpoints while another client polls",
          "[races]") {
  // A reply sent between a learner's room wake-up and the network thread's poll once
  // swallowed the wake-up; with requests arriving all the time the periodic check never came,
  // and an observe that waited for room waited for ever.
  const auto dir = testing::fresh_state_dir("races-observe-wakeups");
  auto options = testing::test_options(/*sync_learner=*/false, dir.string());
  options.max_learner_lag = 64;
  options.max_batch = 500;
  options.checkpoint_every_seconds = 0.02;
  testing::TestServer server(options);
  RawClient feeder(server.endpoint(), zmq::socket_type::dealer, 20000);
  const std::string session = text(feeder.call({{"op", "create"}, {"algo", "dqn"}, {"obs_dim", 2}, {"action", Map{{"n", 3}}},
                                                {"config", Map{{"learning_starts", 1e6}}}}),
                                   "session");
  std::atomic<bool> done{false};
  std::thread poller([&] {
    zmq::context_t context(1);
    zmq::socket_t socket(context, zmq::socket_type::dealer);
    socket.set(zmq::sockopt::rcvtimeo, 20000);
    socket.set(zmq::sockopt::linger, 0);
    socket.connect(server.endpoint());
    while (!done) testing::call_quietly(socket, {{"op", "stats"}, {"session", session}, {"last_episodes", 0}});
  });
  Array transitions;
  for (int i = 0; i < 500; ++i) {
    transitions.emplace_back(Map{{"obs", Array{0.001 * i, 0.0}}, {"action", i % 3}, {"reward", 0.1}, {"next_obs", Array{0.0, 0.0}}});
  }
  int observed = 0;
  for (int batch = 0; batch < 60; ++batch) {
    const Value reply = feeder.call({{"op", "observe"}, {"session", session}, {"transitions", transitions}});  // fails after 20 s
    observed += static_cast<int>(testing::integer(reply, "observed"));
  }
  done = true;
  poller.join();
  CHECK(observed == 60 * 500);
  server.stop();  // its checkpoints every 20 ms would write into the directory being removed
  std::filesystem::remove_all(dir);
}
