#include <catch2/catch.hpp>

#include <functional>
#include <future>
#include <limits>
#include <set>

#include <zmq_addon.hpp>

#include "proto/codec.h"
#include "clients/env_client/server_controller.h"
#include "reply_fields.h"
#include "test_server.h"
#include "clients/train/train_loop.h"

using namespace tcrl;
using proto::Map;
using proto::Value;
using testing::at;
using testing::integer;
using testing::text;

namespace {

clients::RunOptions options_for(std::string env, std::string algo, std::uint64_t seed, std::int64_t steps) {
  clients::RunOptions o;
  o.env = std::move(env);
  o.algo = std::move(algo);
  o.seed = seed;
  o.steps = steps;
  o.eval_episodes = 2;
  clients::finish_run_options(o);
  return o;
}

// One env client run through the server; joins `session` when given.
nlohmann::json run_client(const std::string& endpoint, const clients::RunOptions& o, std::string session = "",
                          const std::string& actor = "a1") {
  clients::LazyPirateClient client(endpoint, 5000, 2);
  if (session.empty()) session = clients::create_session(client, o, {});
  clients::ServerController controller(client, session, actor);
  return clients::run_episodes(o, controller, nullptr);
}

Value stats_of(clients::LazyPirateClient& client, const std::string& session) {
  return *client.call({{"op", "stats"}, {"session", session}}).find("stats");
}

}  // namespace

TEST_CASE("TC-DQN solves cart-pole through the server, exactly as in process", "[integration][learning]") {
  testing::TestServer server(/*sync_learner=*/true);
  const auto o = options_for("cartpole", "tc-dqn", 3, 50000);
  const auto through_server = run_client(server.endpoint(), o);
  CHECK(through_server["solved"] == true);
  const auto in_process = clients::train(o, {}, nullptr);
  CHECK(through_server["returns"] == in_process["returns"]);
  CHECK(through_server["eval_returns"] == in_process["eval_returns"]);
}

TEST_CASE("TC-DDPG reaches -250 on pendulum through the server", "[integration][learning]") {
  testing::TestServer server(true);
  const auto s = run_client(server.endpoint(), options_for("pendulum", "tc-ddpg", 1, 15000));
  CHECK(s["final_mean_return"].get<double>() >= -250.0);
}

TEST_CASE("a sync-mode run repeated gives identical returns", "[integration]") {
  const auto o = options_for("pendulum", "ddpg", 4, 2500);
  nlohmann::json first, second;
  {
    testing::TestServer server(true);
    first = run_client(server.endpoint(), o);
  }
  {
    testing::TestServer server(true);
    second = run_client(server.endpoint(), o);
  }
  REQUIRE(first["returns"].size() >= 10);
  CHECK(first["returns"] == second["returns"]);
}

TEST_CASE("two sessions of different algorithms learn at once", "[integration]") {
  testing::TestServer server(false);
  auto cart = std::async(std::launch::async, [&] { return run_client(server.endpoint(), options_for("cartpole", "dqn", 1, 3000)); });
  auto pend = std::async(std::launch::async, [&] { return run_client(server.endpoint(), options_for("pendulum", "tc-ddpg", 2, 3000)); });
  const auto c = cart.get();
  const auto p = pend.get();
  CHECK(c["session"] != p["session"]);
  CHECK(c["session_env_steps"] == 3000);
  CHECK(p["session_env_steps"] == 3000);
  CHECK(c["updates"].get<std::int64_t>() > 0);
  CHECK(p["updates"].get<std::int64_t>() > 0);
  CHECK(c["episodes"].get<int>() > 10);  // cart-pole episodes are short at first
  CHECK(p["episodes"] == 15);            // 3000 / 200
}

TEST_CASE("two actor streams feed one session", "[integration]") {
  testing::TestServer server(false);
  clients::LazyPirateClient client(server.endpoint(), 5000, 2);
  const auto o = options_for("cartpole", "tc-dqn", 5, 2000);
  const std::string session = clients::create_session(client, o, {});
  auto a = std::async(std::launch::async, [&] { return run_client(server.endpoint(), o, session, "left"); });
  auto b = std::async(std::launch::async, [&] { return run_client(server.endpoint(), o, session, "right"); });
  const auto ra = a.get();
  const auto rb = b.get();
  const Value stats = stats_of(client, session);
  CHECK(integer(stats, "env_steps") == 4000);
  CHECK(integer(stats, "actors") == 2);
  CHECK(integer(stats, "episodes") == ra["episodes"].get<std::int64_t>() + rb["episodes"].get<std::int64_t>());
}

namespace {

// Sends raw frames on a DEALER and returns the error code of the reply ("" for ok).
std::string code_of(zmq::socket_t& dealer, const std::vector<std::string>& frames) {
  std::vector<zmq::const_buffer> out;
  for (const auto& f : frames) out.push_back(zmq::buffer(f));
  zmq::send_multipart(dealer, out);
  std::vector<zmq::message_t> reply;
  REQUIRE(zmq::recv_multipart(dealer, std::back_inserter(reply)));
  const Value body = proto::decode(reply.back().to_string_view(), 1 << 20);
  if (*body.find("ok") == Value(true)) return "";
  return *body.find("error")->find("code")->get_if<std::string>();
}

std::string code_of(zmq::socket_t& dealer, const Value& body) { return code_of(dealer, {"", proto::encode(body)}); }

Value reply_of(zmq::socket_t& dealer, const Value& body) {
  const std::string bytes = proto::encode(body);
  std::array<zmq::const_buffer, 2> out = {zmq::const_buffer(), zmq::buffer(bytes)};
  zmq::send_multipart(dealer, out);
  std::vector<zmq::message_t> reply;
  REQUIRE(zmq::recv_multipart(dealer, std::back_inserter(reply)));
  return proto::decode(reply.back().to_string_view(), 1 << 20);
}

}  // namespace

TEST_CASE("bad requests get their error codes while another client trains undisturbed", "[integration]") {
  testing::TestServer server(false);
  const auto o = options_for("cartpole", "tc-dqn", 6, 4000);
  auto trainer = std::async(std::launch::async, [&] { return run_client(server.endpoint(), o); });

  zmq::context_t context;
  zmq::socket_t dealer(context, zmq::socket_type::dealer);
  dealer.set(zmq::sockopt::rcvtimeo, 5000);
  dealer.set(zmq::sockopt::linger, 0);
  dealer.connect(server.endpoint());
  Map create = {{"v", 1}, {"op", "create"}, {"algo", "ddpg"}, {"obs_dim", 3}};
  create.emplace_back("action", Map{{"low", proto::Array{Value(-2.0)}}, {"high", proto::Array{Value(2.0)}}});
  const Value created = reply_of(dealer, Value(std::move(create)));
  REQUIRE(created.find("session") != nullptr);
  const std::string s = *created.find("session")->get_if<std::string>();
  auto req = [&](Map fields) {
    Map body = {{"v", 1}};
    for (auto& f : fields) body.push_back(std::move(f));
    return Value(std::move(body));
  };

  CHECK(code_of(dealer, {"", std::string("\xc1\x00", 2)}) == "bad_message");            // not msgpack
  CHECK(code_of(dealer, {"", proto::encode(Value(proto::Array{1, 2}))}) == "bad_message");  // not a map
  CHECK(code_of(dealer, {"", "", "x"}) == "bad_message");                                 // stray frame
  CHECK(code_of(dealer, {"", std::string(100 * 1024, 'x')}) == "limit");  // over the 64 KiB limit
  CHECK(code_of(dealer, Value(Map{{"v", 9}, {"op", "hello"}})) == "bad_version");
  CHECK(code_of(dealer, Value(Map{{"v", 1}, {"op", "hello"}, {"op", "list"}})) == "bad_message");  // repeated key
  CHECK(code_of(dealer, Value(Map{{"v", 1}})) == "bad_field");                             // no op
  CHECK(code_of(dealer, req({{"op", "fly"}})) == "unknown_op");
  CHECK(code_of(dealer, req({{"op", "stats"}, {"session", "nope"}})) == "unknown_session");
  CHECK(code_of(dealer, req({{"op", "act"}, {"session", s}, {"obs", proto::Array{1.0, 2.0}}})) == "bad_field");
  CHECK(code_of(dealer, req({{"op", "act"}, {"session", s}, {"obs", proto::Array{1.0, NAN, 2.0}}})) == "bad_field");
  CHECK(code_of(dealer, req({{"op", "act"}, {"session", s}, {"obs", "text"}})) == "bad_field");
  CHECK(code_of(dealer, req({{"op", "act"}, {"session", 7}, {"obs", proto::Array{1.0, 2.0, 3.0}}})) == "bad_field");
  CHECK(code_of(dealer, req({{"op", "create"}, {"algo", "ppo"}, {"obs_dim", 3}, {"action", Map{{"n", 2}}}})) == "bad_field");
  CHECK(code_of(dealer, req({{"op", "create"}, {"algo", "dqn"}, {"obs_dim", 3}, {"action", Map{{"n", 2}}},
                             {"config", Map{{"lr", -1.0}}}})) == "bad_field");
  // a session too large for --max-session-mb is refused before anything is allocated
  CHECK(code_of(dealer, req({{"op", "create"}, {"algo", "dqn"}, {"obs_dim", 65536}, {"action", Map{{"n", 2}}},
                             {"config", Map{{"replay_capacity", 10000000.0}}}})) == "limit");
  CHECK(code_of(dealer, req({{"op", "create"}, {"algo", "tc-ddpg"}, {"obs_dim", 3}, {"action", Map{{"low", proto::Array{-1.0}}, {"high", proto::Array{1.0}}}},
                             {"config", Map{{"critic_hidden", proto::Array(8, Value(4096.0))}}}})) == "limit");
  // each of these fits the per-session limit, together they pass the 200 MiB total
  CHECK(code_of(dealer, req({{"op", "create"}, {"algo", "dqn"}, {"obs_dim", 1000}, {"action", Map{{"n", 2}}},
                             {"config", Map{{"replay_capacity", 15000.0}}}})) == "");
  CHECK(code_of(dealer, req({{"op", "create"}, {"algo", "dqn"}, {"obs_dim", 1000}, {"action", Map{{"n", 2}}},
                             {"config", Map{{"replay_capacity", 15000.0}}}})) == "limit");
  CHECK(code_of(dealer, req({{"op", "step"}, {"session", s}, {"actor", "x"}, {"obs", proto::Array{0.0, 0.0, 0.0}}})) == "");
  CHECK(code_of(dealer, req({{"op", "step"}, {"session", s}, {"actor", "x"}, {"obs", proto::Array{0.0, 0.0, 0.0}},
                             {"reward", "high"}})) == "bad_field");
  // finite float32, but past the magnitude the float32 learning core can train on
  CHECK(code_of(dealer, req({{"op", "step"}, {"session", s}, {"actor", "x"}, {"obs", proto::Array{0.0, 0.0, 0.0}},
                             {"reward", std::numeric_limits<std::int64_t>::max()}})) == "bad_field");
  CHECK(code_of(dealer, req({{"op", "step"}, {"session", s}, {"actor", "x"}, {"obs", proto::float32_bin({0.0f, 3e30f, 0.0f})},
                             {"reward", 1.0}})) == "bad_field");
  CHECK(code_of(dealer, req({{"op", "observe"}, {"session", s},
                             {"transitions", proto::Array{Map{{"obs", proto::Array{0.0, 0.0, 0.0}}, {"action", proto::Array{5.0}},
                                                              {"reward", 1.0}, {"next_obs", proto::Array{0.0, 0.0, 0.0}}}}}})) == "bad_field");
  for (int i = 0; i < 3; ++i) {
    code_of(dealer, req({{"op", "step"}, {"session", s}, {"actor", "extra" + std::to_string(i)}, {"obs", proto::Array{0.0, 0.0, 0.0}}}));
  }
  CHECK(code_of(dealer, req({{"op", "step"}, {"session", s}, {"actor", "one-too-many"}, {"obs", proto::Array{0.0, 0.0, 0.0}}})) == "limit");

  // The bad requests changed nothing: the ddpg session saw no transition.
  const Value stats_reply = reply_of(dealer, req({{"op", "stats"}, {"session", s}}));
  CHECK(integer(*stats_reply.find("stats"), "env_steps") == 0);

  const auto trained = trainer.get();
  CHECK(trained["session_env_steps"] == 4000);
  CHECK(trained["retries"] == 0);
  CHECK(trained["updates"].get<std::int64_t>() > 0);
}

TEST_CASE("a step repeated with its seq is answered again, not applied twice", "[integration]") {
  testing::TestServer server(true);
  zmq::context_t context;
  zmq::socket_t dealer(context, zmq::socket_type::dealer);
  dealer.set(zmq::sockopt::rcvtimeo, 5000);
  dealer.connect(server.endpoint());
  const Value created = reply_of(dealer, Value(Map{{"v", 1}, {"op", "create"}, {"algo", "dqn"}, {"obs_dim", 2},
                                                   {"action", Map{{"n", 3}}}, {"seed", 1}}));
  const std::string s = *created.find("session")->get_if<std::string>();
  auto step = [&](std::int64_t seq, double x, Map extra) {
    Map body = {{"v", 1}, {"op", "step"}, {"session", s}, {"actor", "a"}, {"obs", proto::Array{x, 0.0}}, {"seq", seq}};
    for (auto& f : extra) body.push_back(std::move(f));
    return reply_of(dealer, Value(std::move(body)));
  };
  auto env_steps = [&] { return integer(*reply_of(dealer, Value(Map{{"v", 1}, {"op", "stats"}, {"session", s}})).find("stats"), "env_steps"); };

  const Value first = step(1, 0.0, {{"reset", true}});
  const Value second = step(2, 0.5, {{"reward", 1.0}});
  REQUIRE(env_steps() == 1);
  const Value again = step(2, 0.5, {{"reward", 1.0}});
  CHECK(*again.find("repeated") == Value(true));
  CHECK(*again.find("action") == *second.find("action"));
  CHECK(second.find("repeated") == nullptr);
  CHECK(env_steps() == 1);

  // An older seq is refused and changes nothing; a different obs under the same seq too.
  CHECK(*step(1, 0.7, {{"reward", 1.0}}).find("ok") == Value(false));
  CHECK(*step(2, 0.7, {{"reward", 1.0}}).find("ok") == Value(false));
  CHECK(env_steps() == 1);

  // The episode's end, repeated, reports the same return once.
  const Value end = step(3, 0.9, {{"reward", 2.0}, {"terminated", true}});
  CHECK(*end.find("episode_return") == Value(3.0));
  const Value end_again = step(3, 0.9, {{"reward", 2.0}, {"terminated", true}});
  CHECK(*end_again.find("episode_return") == Value(3.0));
  CHECK(end_again.find("action")->is_null());
  CHECK(env_steps() == 2);
  const Value stats = *reply_of(dealer, Value(Map{{"v", 1}, {"op", "stats"}, {"session", s}})).find("stats");
  CHECK(integer(stats, "episodes") == 1);

  // A restarted client numbers again from 1, starting with reset.
  CHECK(*step(1, 0.0, {{"reset", true}}).find("ok") == Value(true));
  CHECK(*step(2, 0.1, {{"reward", 1.0}}).find("ok") == Value(true));
  CHECK(env_steps() == 3);
  (void)first;
}

namespace {

// Forwards between clients and the server, dropping the server's reply to chosen step
// requests once each (the request was applied, the client never hears back).
class LossyProxy {
 public:
  LossyProxy(const std::string& server, std::function<bool(const Value&)> drop_reply_to)
      : drop_reply_to_(std::move(drop_reply_to)) {
    front_.set(zmq::sockopt::linger, 0);
    back_.set(zmq::sockopt::linger, 0);
    front_.bind("tcp://127.0.0.1:*");
    endpoint_ = front_.get(zmq::sockopt::last_endpoint);
    back_.connect(server);
    thread_ = std::thread([this] { run(); });
  }
  ~LossyProxy() {
    stop_ = true;
    thread_.join();
  }
  const std::string& endpoint() const { return endpoint_; }
  int dropped() const { return dropped_; }

 private:
  void run() {
    std::string client;  // one request is in flight at a time
    bool drop = false;
    while (!stop_) {
      zmq::pollitem_t items[] = {{front_.handle(), 0, ZMQ_POLLIN, 0}, {back_.handle(), 0, ZMQ_POLLIN, 0}};
      zmq::poll(items, 2, std::chrono::milliseconds(20));
      std::vector<zmq::message_t> frames;
      if ((items[0].revents & ZMQ_POLLIN) != 0 && zmq::recv_multipart(front_, std::back_inserter(frames))) {
        client = frames.front().to_string();
        const Value body = proto::decode(frames.back().to_string_view(), 1 << 20);
        drop = drop_reply_to_(body);
        std::array<zmq::const_buffer, 2> out = {zmq::const_buffer(), zmq::buffer(frames.back().to_string_view())};
        zmq::send_multipart(back_, out);
      }
      frames.clear();
      if ((items[1].revents & ZMQ_POLLIN) != 0 && zmq::recv_multipart(back_, std::back_inserter(frames))) {
        if (drop) {
          drop = false;
          ++dropped_;
          continue;
        }
        std::array<zmq::const_buffer, 3> out = {zmq::buffer(client), zmq::const_buffer(),
                                                zmq::buffer(frames.back().to_string_view())};
        zmq::send_multipart(front_, out);
      }
    }
  }

  std::function<bool(const Value&)> drop_reply_to_;
  zmq::context_t context_{1};
  zmq::socket_t front_{context_, zmq::socket_type::router};
  zmq::socket_t back_{context_, zmq::socket_type::dealer};
  std::string endpoint_;
  std::atomic<bool> stop_{false};
  std::atomic<int> dropped_{0};
  std::thread thread_;
};

}  // namespace

TEST_CASE("a client whose replies are lost retries without a step applied twice", "[integration]") {
  testing::TestServer server(true);
  std::set<std::int64_t> dropped_seqs;
  // Drop the reply to step 50, to the first episode end, and to one reset.
  bool end_dropped = false, reset_dropped = false;
  LossyProxy proxy(server.endpoint(), [&](const Value& body) {
    const Value* op = body.find("op");
    const Value* seq = body.find("seq");
    if (op == nullptr || !(*op == Value("step")) || seq == nullptr) return false;
    const std::int64_t n = *seq->get_if<std::int64_t>();
    if (dropped_seqs.count(n) != 0) return false;  // the retry goes through
    const Value* terminated = body.find("terminated");
    const Value* reset = body.find("reset");
    bool drop = n == 50;
    if (!end_dropped && terminated && *terminated == Value(true)) drop = end_dropped = true;
    if (!reset_dropped && n > 50 && reset && *reset == Value(true)) drop = reset_dropped = true;
    if (drop) dropped_seqs.insert(n);
    return drop;
  });
  const auto o = options_for("cartpole", "dqn", 2, 600);
  // Each dropped reply costs one timeout; 1 s leaves room for a slow machine (sanitizers, a
  // build alongside), so that only the drops cause retries.
  clients::LazyPirateClient client(proxy.endpoint(), 1000, 3);
  const std::string session = clients::create_session(client, o, {});
  clients::ServerController controller(client, session, "a1");
  const auto run = clients::run_episodes(o, controller, nullptr);

  CHECK(proxy.dropped() == 3);
  CHECK(run["retries"] == 3);
  CHECK(run["session_env_steps"] == 600);
  const Value stats = stats_of(client, session);
  std::vector<double> server_returns;
  for (const Value& r : *stats.find("returns")->get_if<proto::Array>()) server_returns.push_back(r.number());
  CHECK(server_returns == run["returns"].get<std::vector<double>>());
}

TEST_CASE("tc-hybrid runs the cooling plant through the server, exactly as in process", "[integration][cooling]") {
  testing::TestServer server(/*sync_learner=*/true);
  const auto o = options_for("cooling", "tc-hybrid", 2, 1500);
  const auto settings = clients::load_settings(o);  // the cooling preset: scaled raw signals
  clients::LazyPirateClient client(server.endpoint(), 5000, 2);
  const std::string session = clients::create_session(client, o, settings);
  clients::ServerController controller(client, session, "plant");
  const auto through_server = clients::run_episodes(o, controller, nullptr);
  const auto in_process = clients::train(o, settings, nullptr);
  CHECK(through_server["returns"] == in_process["returns"]);
  CHECK(through_server["eval_returns"] == in_process["eval_returns"]);
  REQUIRE(through_server.contains("eval_totals"));
  CHECK(through_server["eval_totals"]["energy_kwh"].get<double>() > 0.0);
  const Value stats = stats_of(client, session);
  CHECK(text(at(stats, "inputs"), "obs_scaling") == "range");
}
