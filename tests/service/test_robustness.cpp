// What a client cannot do to the server: hold up other sessions' requests behind a slow
// learner, overrun a session's learner queue, send strings that break other clients,
// or take memory past the limits through actor and act streams.
#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iterator>
#include <thread>

#include "agents/agent_factory.h"
#include "raw_client.h"
#include "reply_fields.h"
#include "test_server.h"
#include "proto/utf8.h"
#include "proto/value_json.h"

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

const Array kObs = {0.1, -0.2, 0.03, 0.4};

Map step_body(const std::string& session, std::int64_t id, bool reset) {
  Map body = {{"op", "step"}, {"id", id}, {"session", session}, {"actor", "a"}, {"obs", kObs}};
  if (reset) body.emplace_back("reset", true); else body.emplace_back("reward", 1.0);
  return body;
}

// The reply as text, for failure messages.
std::string shown(const Value& reply) { return proto::to_json(reply).dump().substr(0, 400); }

std::string session_of(const Value& created) {
  INFO(shown(created));
  return text(created, "session");
}

std::string error_code(const Value& reply) { return text(at(reply, "error"), "code"); }
std::string error_message(const Value& reply) { return text(at(reply, "error"), "message"); }

// Creates a session whose learner takes long per transition (512-512 nets, 64 gradient
// steps each) and sends it a reset and then `steps` steps at once, so most of them wait.
void send_steps_to_a_slow_learner(RawClient& client, std::int64_t steps) {
  const std::string session = session_of(client.call({{"op", "create"}, {"algo", "tc-dqn"}, {"obs_dim", 4},
                                                      {"action", Map{{"n", 2}}}, {"seed", 1},
                                                      {"config", Map{{"hidden", Array{512.0, 512.0}}, {"batch", 2.0},
                                                                     {"updates_per_step", 64.0},
                                                                     {"learning_starts", 2.0}}}}));
  client.send(step_body(session, 0, true));
  for (std::int64_t id = 1; id <= steps; ++id) client.send(step_body(session, id, false));
}

}  // namespace

TEST_CASE("a step beyond a slow learner's queue waits for room in order, and nothing else waits", "[robustness][heavy]") {
  auto options = testing::test_options(/*sync_learner=*/false);
  options.max_learner_lag = 1;
  options.max_actors_per_session = 16;  // also the bound on requests waiting per session
  testing::TestServer server(options);
  RawClient feeder(server.endpoint()), other(server.endpoint());
  // About 0.5 s of gradient steps per transition once learning starts.
  const std::string heavy = session_of(feeder.call({{"op", "create"}, {"algo", "tc-dqn"}, {"obs_dim", 4},
                                               {"action", Map{{"n", 2}}}, {"seed", 1},
                                               {"config", Map{{"hidden", Array{512.0, 512.0}}, {"batch", 512.0},
                                                              {"updates_per_step", 16.0},
                                                              {"learning_starts", 512.0}}}}));
  // An observe larger than the queue is taken in as the learner makes room, then answered whole.
  Array transitions;
  for (int i = 0; i < 512; ++i) {
    transitions.emplace_back(Map{{"obs", kObs}, {"action", i % 2}, {"reward", 1.0}, {"next_obs", kObs}});
  }
  const Value observed = feeder.call({{"op", "observe"}, {"session", heavy}, {"transitions", transitions}});
  REQUIRE(integer(observed, "observed") == 512);
  // The input warm-up held all 512 and released them at its end, past the lag: they owe no
  // gradient steps but the last one's, so the learner takes them at once. Wait for that (a
  // condition, with a deadline), so what follows sees the queue in its steady state.
  const auto warmed_up_by = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  for (;;) {
    const Value stats = feeder.call({{"op", "stats"}, {"session", heavy}});
    if (integer(at(stats, "stats"), "pending_transitions") <= 1) break;
    REQUIRE(std::chrono::steady_clock::now() < warmed_up_by);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }

  // Pipelined on one DEALER: a reset, six learning steps, then stats. Each learning step
  // waits for the learner to take the transition before it (0.5 s each), stats does not.
  feeder.send(step_body(heavy, 1, true));
  for (std::int64_t id = 2; id <= 7; ++id) feeder.send(step_body(heavy, id, false));
  feeder.send({{"op", "stats"}, {"id", 100}, {"session", heavy}});
  std::vector<std::int64_t> steps;
  for (;;) {
    const Value reply = feeder.receive();
    INFO(shown(reply));
    REQUIRE(at(reply, "ok") == Value(true));
    if (integer(reply, "id") == 100) {
      CHECK(integer(at(reply, "stats"), "pending_transitions") <= 1);  // the queue holds at most the lag
      break;
    }
    steps.push_back(integer(reply, "id"));
  }
  CHECK(steps.size() < 7);  // stats was answered while steps still waited
  // Another client is answered at once while steps wait.
  CHECK(at(other.call({{"op", "hello"}}), "ok") == Value(true));
  // Closing the session answers the waiting steps: the session is gone.
  CHECK(at(other.call({{"op", "close"}, {"session", heavy}}), "ok") == Value(true));
  std::string last_code;
  while (steps.size() < 7) {
    const Value reply = feeder.receive();
    steps.push_back(integer(reply, "id"));
    last_code = at(reply, "ok") == Value(true) ? "ok" : error_code(reply);
  }
  CHECK(last_code == "unknown_session");
  CHECK(steps == std::vector<std::int64_t>{1, 2, 3, 4, 5, 6, 7});  // each session's order holds
}

TEST_CASE("a waiting step is answered when the learner takes a transition, and learning goes on", "[robustness]") {
  auto options = testing::test_options(/*sync_learner=*/false);
  options.max_learner_lag = 1;
  options.max_actors_per_session = 64;  // also the bound on requests waiting per session
  testing::TestServer server(options);
  RawClient client(server.endpoint());
  const std::string session = session_of(client.call({{"op", "create"}, {"algo", "dqn"}, {"obs_dim", 4},
                                                {"action", Map{{"n", 2}}}, {"seed", 1},
                                                {"config", Map{{"learning_starts", 8.0}, {"batch", 8.0},
                                                               {"updates_per_step", 4.0}}}}));
  // 40 learning steps sent at once (within --max-unread-replies): each waits its turn,
  // none is lost or answered twice.
  client.send(step_body(session, 0, true));
  for (std::int64_t id = 1; id <= 40; ++id) client.send(step_body(session, id, false));
  for (std::int64_t id = 0; id <= 40; ++id) {
    INFO("waiting for the reply to step " << id);
    const Value reply = client.receive();
    INFO(shown(reply));
    REQUIRE(at(reply, "ok") == Value(true));
    CHECK(integer(reply, "id") == id);
  }
  const Value stats = at(client.call({{"op", "stats"}, {"session", session}}), "stats");
  CHECK(integer(stats, "env_steps") == 40);
}

TEST_CASE("more waiting requests than a session allows get limit with a retry hint", "[robustness]") {
  auto options = testing::test_options(/*sync_learner=*/false);
  options.max_learner_lag = 1;  // and max_actors_per_session 4: four may wait
  testing::TestServer server(options);
  RawClient client(server.endpoint());
  send_steps_to_a_slow_learner(client, 12);
  bool limited = false;
  for (int k = 0; k <= 12 && !limited; ++k) {
    const Value reply = client.receive();
    if (at(reply, "ok") == Value(true)) continue;
    INFO(shown(reply));
    CHECK(error_code(reply) == "limit");
    CHECK(integer(at(reply, "error"), "retry_after_ms") > 0);
    limited = true;
  }
  CHECK(limited);
}

TEST_CASE("steps still waiting when the server stops are answered unavailable with a retry hint", "[robustness]") {
  auto options = testing::test_options(/*sync_learner=*/false);
  options.max_learner_lag = 1;
  options.max_actors_per_session = 64;
  testing::TestServer server(options);
  RawClient client(server.endpoint());
  send_steps_to_a_slow_learner(client, 12);
  // A hello behind the steps on the same connection: once it is answered, the server has
  // read every step (a request still in the socket when the server stops gets no answer;
  // the client's retry covers it). The hello waits for no learner, so most steps still do.
  constexpr std::int64_t kHelloId = 1000;
  client.send({{"op", "hello"}, {"id", kHelloId}});
  std::vector<Value> step_replies;
  for (;;) {
    Value reply = client.receive();
    if (integer(reply, "id") == kHelloId) break;
    step_replies.push_back(std::move(reply));
  }
  REQUIRE(step_replies.size() < 13);  // the learner is busy; the later steps wait
  server.stop();
  while (step_replies.size() < 13) step_replies.push_back(client.receive());
  int unavailable = 0;
  for (const Value& reply : step_replies) {
    if (at(reply, "ok") == Value(true)) continue;
    INFO(shown(reply));
    CHECK(error_code(reply) == "unavailable");
    CHECK_THAT(error_message(reply), Catch::Matchers::Contains("nothing of this request was applied"));
    CHECK(integer(at(reply, "error"), "retry_after_ms") > 0);
    ++unavailable;
  }
  CHECK(unavailable > 0);
}

TEST_CASE("strings that are not UTF-8 are refused, and messages never split a character", "[robustness][utf8]") {
  testing::TestServer server(/*sync_learner=*/true);
  RawClient client(server.endpoint());
  const Value bad_name = client.call({{"op", "create"}, {"algo", "dqn"}, {"obs_dim", 2}, {"action", Map{{"n", 2}}},
                                      {"name", std::string("\xff\xfe\xfd\xfc")}});
  CHECK(error_code(bad_name) == "bad_field");
  CHECK_THAT(error_message(bad_name), Catch::Matchers::Contains("name is not valid UTF-8"));
  CHECK(testing::array(client.call({{"op", "list"}}), "sessions").empty());  // nothing was created

  std::string long_op, long_id;
  for (int i = 0; i < 60; ++i) long_op += "\xc3\xa9";   // é
  for (int i = 0; i < 60; ++i) long_id += "\xe2\x82\xac";  // €
  const Value unknown_op = client.call({{"op", long_op}});
  CHECK(error_code(unknown_op) == "unknown_op");
  const Value unknown_session = client.call({{"op", "stats"}, {"session", long_id}});
  CHECK(error_code(unknown_session) == "unknown_session");
  for (const Value* reply : {&unknown_op, &unknown_session}) {
    const std::string message = error_message(*reply);
    CHECK_FALSE(proto::invalid_utf8_at(message).has_value());
    CHECK_THAT(message, Catch::Matchers::Contains("..."));
  }
  // A map key that is not UTF-8 is refused too.
  const Value bad_key = client.call({{"op", "hello"}, {std::string("\xc0\x80"), 1}});
  CHECK(error_code(bad_key) == "bad_field");
}

TEST_CASE("a non-empty delimiter frame is named as the fault", "[robustness]") {
  testing::TestServer server(/*sync_learner=*/true);
  RawClient client(server.endpoint());
  const std::string hello = proto::encode(Value(Map{{"v", 1}, {"op", "hello"}}));
  client.send_frames({"x", hello});
  const Value reply = client.receive();
  CHECK(error_code(reply) == "bad_message");
  CHECK_THAT(error_message(reply), Catch::Matchers::Contains("first frame of 1 bytes where the empty delimiter belongs"));
  client.send_frames({"", hello, "extra"});
  CHECK_THAT(error_message(client.receive()), Catch::Matchers::Contains("got 3 frames"));
  CHECK(at(client.call({{"op", "hello"}}), "ok") == Value(true));
}

TEST_CASE("actor streams and act rows count against the memory limits", "[robustness][memory]") {
  // obs_dim 65536: each actor stream keeps two observations, 512 KiB.
  const agents::AgentSpec spec{"dqn", 65536, agents::ActionSpace::discrete(2),
                               {{"hidden", std::vector<double>{4.0}}, {"replay_capacity", 1.0}, {"batch", 1.0}}, 1};
  const double base_mb = static_cast<double>(agents::estimated_memory_bytes(spec)) / (1 << 20);
  auto options = testing::test_options(/*sync_learner=*/true);
  options.max_actors_per_session = 256;
  options.max_message_bytes = 1 << 20;
  options.max_session_mb = static_cast<std::size_t>(base_mb) + 4;  // room for about 6 streams
  options.max_total_mb = 4096;
  testing::TestServer server(options);
  RawClient client(server.endpoint());
  const std::string session = session_of(client.call({{"op", "create"}, {"algo", "dqn"}, {"obs_dim", 65536},
                                                {"action", Map{{"n", 2}}},
                                                {"config", Map{{"hidden", Array{4.0}}, {"replay_capacity", 1.0},
                                                               {"batch", 1.0}}}}));
  const Value obs = proto::float32_bin(std::vector<float>(65536, 0.5f));
  int admitted = 0;
  Value refused;
  for (int a = 0; a < 64; ++a) {
    const Value reply = client.call({{"op", "step"}, {"session", session}, {"actor", "actor" + std::to_string(a)},
                                     {"obs", obs}, {"reset", true}});
    if (at(reply, "ok") != Value(true)) {
      refused = reply;
      break;
    }
    ++admitted;
  }
  CHECK(admitted >= 3);
  CHECK(admitted <= 9);
  REQUIRE_FALSE(refused.is_null());
  CHECK(error_code(refused) == "limit");
  CHECK_THAT(error_message(refused), Catch::Matchers::Contains("a new actor stream") &&
                                         Catch::Matchers::Contains("--max-session-mb"));
}

TEST_CASE("act rows of a wide action box count against the memory limits", "[robustness][memory]") {
  auto options = testing::test_options(/*sync_learner=*/true);
  options.max_message_bytes = 1 << 20;
  options.max_reply_bytes = 256 << 20;
  options.max_session_mb = 24;
  testing::TestServer server(options);
  RawClient client(server.endpoint());
  Array low(4096, Value(-1.0)), high(4096, Value(1.0));
  const std::string session = session_of(client.call({{"op", "create"}, {"algo", "ddpg"}, {"obs_dim", 1},
                                                {"action", Map{{"low", low}, {"high", high}}},
                                                {"config", Map{{"actor_hidden", Array{4.0}}, {"critic_hidden", Array{4.0}},
                                                               {"replay_capacity", 16.0}, {"batch", 4.0}, {"learning_starts", 16.0}}}}));
  // 4096 rows x 4096 dimensions of OU state would be 64 MiB.
  const Value reply = client.call({{"op", "act"}, {"session", session},
                                   {"obs", proto::float32_bin(std::vector<float>(4096, 0.1f))}});
  CHECK(error_code(reply) == "limit");
  CHECK_THAT(error_message(reply), Catch::Matchers::Contains("exploration streams for 4096 act rows"));
  const Value small = client.call({{"op", "act"}, {"session", session}, {"obs", Array{Value(Array{0.1}), Value(Array{0.2})}}});
  CHECK(at(small, "ok") == Value(true));
}

TEST_CASE("the version vectors get the replies PROTOCOL.md gives", "[robustness][vectors]") {
  testing::TestServer server(/*sync_learner=*/true);
  RawClient client(server.endpoint());
  const auto vector = [](const std::string& name) {
    std::ifstream in(std::string(TCRL_VECTOR_DIR) + "/" + name + ".msgpack", std::ios::binary);
    return std::string{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  };
  client.send_frames({"", vector("hello_version_float")});
  CHECK(client.receive() == proto::decode(vector("bad_version_reply"), 1 << 20));  // byte for byte as decoded
  client.send_frames({"", vector("hello_version_string")});
  const Value reply = client.receive();
  CHECK(integer(reply, "id") == 15);
  CHECK(error_code(reply) == "bad_version");
}

TEST_CASE("the hello vector has the fields, ops and algorithms a server's hello has", "[robustness][vectors]") {
  testing::TestServer server(/*sync_learner=*/true);
  RawClient client(server.endpoint());
  std::ifstream in(std::string(TCRL_VECTOR_DIR) + "/hello_reply.msgpack", std::ios::binary);
  const Value vector = proto::decode(std::string{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()},
                                     1 << 20);
  const Value live = client.call({{"op", "hello"}, {"id", 1}});
  const auto keys = [](const Value& v) {
    std::vector<std::string> names;
    for (const auto& [name, field] : *v.get_if<Map>()) names.push_back(name);
    std::sort(names.begin(), names.end());
    return names;
  };
  CHECK(keys(vector) == keys(live));
  CHECK(keys(at(vector, "limits")) == keys(at(live, "limits")));
  CHECK(at(vector, "ops") == at(live, "ops"));
  CHECK(at(vector, "algos") == at(live, "algos"));
}

// [heavy]: its 64 gradient steps per transition on 65 536 inputs outlast the reply timeout
// under ThreadSanitizer, so the sanitizer runs leave it out.
TEST_CASE("requests waiting for a session's learner count against the memory limits", "[robustness][memory][heavy]") {
  const agents::Settings settings = {{"hidden", std::vector<double>{4.0}}, {"replay_capacity", 64.0}, {"batch", 32.0},
                                     {"learning_starts", 32.0}, {"updates_per_step", 64.0}};
  const agents::AgentSpec spec{"dqn", 65536, agents::ActionSpace::discrete(2), settings, 1};
  const double base_mb = static_cast<double>(agents::estimated_memory_bytes(spec)) / (1 << 20);
  auto options = testing::test_options(/*sync_learner=*/false);
  options.max_learner_lag = 1;
  options.max_actors_per_session = 64;
  options.max_message_bytes = 1 << 20;
  options.max_total_mb = 4096;
  options.max_session_mb = static_cast<std::size_t>(base_mb) + 2;  // the stream, and about 4 waiting steps
  testing::TestServer server(options);
  RawClient client(server.endpoint());
  const std::string session = session_of(client.call(
      {{"op", "create"}, {"algo", "dqn"}, {"obs_dim", 65536}, {"action", Map{{"n", 2}}},
       {"config", Map{{"hidden", Array{4.0}}, {"replay_capacity", 64.0}, {"batch", 32.0},
                      {"learning_starts", 32.0}, {"updates_per_step", 64.0}}}}));
  const Value obs = proto::float32_bin(std::vector<float>(65536, 0.25f));
  const auto step = [&](std::int64_t id, bool reset) {
    Map body = {{"op", "step"}, {"id", id}, {"session", session}, {"actor", "a"}, {"obs", obs}};
    if (reset) body.emplace_back("reset", true); else body.emplace_back("reward", 1.0);
    return body;
  };
  // A reset and 32 transitions: learning_starts, so learning starts with the next.
  for (std::int64_t id = 0; id <= 32; ++id) REQUIRE(at(client.call(step(id, id == 0)), "ok") == Value(true));
  // Learning has started (64 gradient steps per transition); 20 steps of 256 KiB sent at once.
  for (std::int64_t id = 100; id < 120; ++id) client.send(step(id, false));
  int limited = 0;
  for (int k = 0; k < 20; ++k) {
    const Value reply = client.receive();
    if (at(reply, "ok") == Value(true)) continue;
    INFO(shown(reply));
    CHECK(error_code(reply) == "limit");
    CHECK_THAT(error_message(reply), Catch::Matchers::Contains("waiting for this session's learner") &&
                                         Catch::Matchers::Contains("--max-session-mb"));
    ++limited;
  }
  CHECK(limited > 0);
  CHECK(limited < 20);
}

TEST_CASE("a large request is decoded off the network thread, and its connection's replies keep their order",
          "[robustness]") {
  auto options = testing::test_options(/*sync_learner=*/true);
  options.max_message_bytes = 4 << 20;
  testing::TestServer server(options);
  RawClient client(server.endpoint());
  const std::string session = session_of(client.call({{"op", "create"}, {"algo", "dqn"}, {"obs_dim", 64},
                                                      {"action", Map{{"n", 4}}}}));
  Array rows;  // about 700 KB of msgpack numbers: decoded by the decoder's thread
  for (int r = 0; r < 1365; ++r) {
    Array row;
    for (int c = 0; c < 64; ++c) row.emplace_back(0.001 * ((r * 64 + c) % 997));
    rows.emplace_back(std::move(row));
  }
  Array row_obs(64, Value(0.1));
  for (int round = 0; round < 3; ++round) {  // pipelined: large, small, large with a bad field, small
    client.send({{"op", "act"}, {"id", 1}, {"session", session}, {"obs", rows}});
    client.send({{"op", "act"}, {"id", 2}, {"session", session}, {"obs", row_obs}});
    client.send({{"op", "act"}, {"id", 3}, {"session", session}, {"obs", rows}, {"explore", "sometimes"}});
    client.send({{"op", "hello"}, {"id", 4}});
    std::vector<std::int64_t> ids;
    for (int k = 0; k < 4; ++k) {
      const Value reply = client.receive();
      ids.push_back(integer(reply, "id"));
      if (ids.back() == 1) CHECK(array(reply, "action").size() == 1365);
      if (ids.back() == 3) CHECK(error_code(reply) == "bad_field");
      else CHECK(at(reply, "ok") == Value(true));
    }
    CHECK(ids == std::vector<std::int64_t>{1, 2, 3, 4});
  }
}
