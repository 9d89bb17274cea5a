#include <catch2/catch.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>
#include <zlib.h>

#include "clients/env_client/server_controller.h"
#include "test_server.h"

using namespace tcrl;
using proto::Array;
using proto::Value;

namespace {

clients::RunOptions options(std::string env, std::string algo, std::int64_t steps) {
  clients::RunOptions o;
  o.env = std::move(env);
  o.algo = std::move(algo);
  o.seed = 3;
  o.steps = steps;
  o.eval_episodes = 0;
  clients::finish_run_options(o);
  return o;
}

std::vector<Value> greedy_actions(clients::LazyPirateClient& client, const std::string& session, int obs_dim) {
  std::vector<Value> actions;
  for (int i = 0; i < 8; ++i) {
    Array obs;
    for (int j = 0; j < obs_dim; ++j) obs.emplace_back(0.05 * (i - 4) + 0.01 * j);
    actions.push_back(*client.call({{"op", "act"}, {"session", session}, {"obs", obs}, {"explore", false}}).find("action"));
  }
  return actions;
}

// A checkpoint's parts: magic (8 bytes), format (u64), metadata (u64 size + JSON), state
// (u64 size + bytes), CRC-32 of all before it.
struct CheckpointParts {
  std::uint64_t format = 0;
  std::string metadata;
  std::string state;
};

std::string read_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

CheckpointParts split(const std::string& bytes) {
  CheckpointParts parts;
  std::size_t at = 8;
  auto u64 = [&] {
    std::uint64_t v = 0;
    std::memcpy(&v, bytes.data() + at, 8);
    at += 8;
    return v;
  };
  parts.format = u64();
  const std::uint64_t meta_size = u64();
  parts.metadata = bytes.substr(at, meta_size);
  at += meta_size;
  const std::uint64_t state_size = u64();
  parts.state = bytes.substr(at, state_size);
  return parts;
}

// Writes parts back as a checkpoint with a valid CRC.
void write_parts(const std::filesystem::path& file, const CheckpointParts& parts) {
  std::string bytes = "TCRLCKPT";
  auto u64 = [&](std::uint64_t v) { bytes.append(reinterpret_cast<const char*>(&v), 8); };
  u64(parts.format);
  u64(parts.metadata.size());
  bytes += parts.metadata;
  u64(parts.state.size());
  bytes += parts.state;
  const auto crc = static_cast<std::uint32_t>(
      crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
  bytes.append(reinterpret_cast<const char*>(&crc), 4);
  std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes;
}

std::filesystem::path saved_session(const std::filesystem::path& dir, const std::string& algo) {
  testing::TestServer server(true, dir.string());
  clients::LazyPirateClient client(server.endpoint(), 5000, 0);
  const std::string session = clients::create_session(client, options("cartpole", algo, 10), {{"lr", 2e-3}});
  client.call({{"op", "save"}, {"session", session}});
  return dir / (session + ".ckpt");
}

}  // namespace

TEST_CASE("a restore rebuilds the agent from every setting it had, not from today's defaults", "[checkpoint]") {
  const auto dir = testing::fresh_state_dir("effective");
  const auto file = saved_session(dir, "tc-dqn");
  CheckpointParts parts = split(read_file(file));
  CHECK(parts.format == service::kCheckpointFormat);
  auto meta = nlohmann::json::parse(parts.metadata);
  CHECK(meta["owner"] == "");  // made without CURVE
  CHECK(meta["config"] == nlohmann::json{{"lr", 2e-3}});  // what the client set
  CHECK(meta["effective_config"]["gamma"] == "0.995");     // and every default beside it
  CHECK(meta["effective_config"]["target_every"] == "30");
  meta["effective_config"]["gamma"] = "0.9";  // as if the session had been made under another default
  parts.metadata = meta.dump();
  write_parts(file, parts);
  const auto session = service::read_checkpoint(file, service::LearnMode::async);
  CHECK(agents::to_text(session->info().spec.settings.at("gamma")) == "\"0.9\"");
  CHECK(agents::to_text(session->info().spec.settings.at("lr")) == "\"0.002\"");
  std::filesystem::remove_all(dir);
}

// Format-3 checkpoints written by tcrl 0.2.0 (commit ba85b3b) of a DQN and a TC-hybrid
// session, with the greedy actions and counters they had then (tests/service/data/README.md).
TEST_CASE("format-3 checkpoints, from before agents dropped their own policy copy, are still read", "[checkpoint]") {
  const std::filesystem::path data = TCRL_TEST_DATA_DIR;
  const auto expected = nlohmann::json::parse(read_file(data / "format3-expected.json"));
  for (const std::string algo : {"dqn", "tc-hybrid"}) {
    INFO(algo);
    const auto& want = expected.at(algo);
    const auto session = service::read_checkpoint(data / ("format3-" + algo + ".ckpt"), service::LearnMode::async);
    CHECK(session->info().id == want.at("session").get<std::string>());
    CHECK(session->env_steps() == want.at("env_steps").get<std::int64_t>());
    CHECK(session->book().episode_summary().episodes == want.at("episodes").get<std::int64_t>());
    CHECK(session->published_stats().agent.gradient_steps == want.at("gradient_steps").get<std::int64_t>());
    // Returns only: when each episode ended, and on which actor, was not kept before format 5.
    session->book().read_history([](std::int64_t, const std::deque<service::EpisodeRecord>& history) {
      REQUIRE_FALSE(history.empty());
      CHECK(history.back().env_steps == -1);
      CHECK(history.back().time == 0.0);
    });
    CHECK(session->book().created_at() == 0.0);
    CHECK(session->book().last_active_at() == 0.0);
    std::vector<double> rows;
    for (const auto& probe : want.at("probes")) {
      for (double v : probe) rows.push_back(v);
    }
    const auto actions = session->act_batch(rows, want.at("probes").size(), false, false);
    REQUIRE(actions.size() == want.at("greedy").size());
    for (std::size_t i = 0; i < actions.size(); ++i) {
      const auto& greedy = want.at("greedy")[i];
      if (algo == "dqn") {
        CHECK(actions[i].discrete == greedy.get<int>());
      } else {
        CHECK(actions[i].discrete == greedy[0].get<int>());
        // Floats from another machine's SIMD may differ in the last bits.
        CHECK(actions[i].continuous.at(0) == Approx(greedy[1][0].get<double>()).margin(1e-5));
      }
    }
  }
}

TEST_CASE("a format-2 checkpoint, from before input scaling, is still read", "[checkpoint]") {
  const auto dir = testing::fresh_state_dir("format2");
  std::filesystem::create_directories(dir);
  CheckpointParts parts = split(read_file(std::filesystem::path(TCRL_TEST_DATA_DIR) / "format3-dqn.ckpt"));
  REQUIRE(parts.format == 3);
  // Format 3 appended the input scaling state: its size (u64), then the signal count, the
  // observation count and a mean and a sum of squares per signal (4).
  const std::size_t input_state = 8 + 8 + 8 + 4 * 2 * 8;
  parts.state.resize(parts.state.size() - input_state);
  parts.format = 2;
  const auto file = dir / "format2.ckpt";
  write_parts(file, parts);
  const auto session = service::read_checkpoint(file, service::LearnMode::async);
  CHECK(session->info().spec.algo == "dqn");
  CHECK(session->env_steps() == 60);
  CHECK(session->input_scaler().config().obs_scaling == agents::ObsScaling::none);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a checkpoint of an older format is refused, named, and left in place", "[checkpoint]") {
  const auto dir = testing::fresh_state_dir("format1");
  const auto file = saved_session(dir, "dqn");
  CheckpointParts parts = split(read_file(file));
  parts.format = 1;
  write_parts(file, parts);
  std::filesystem::remove(dir / (file.stem().string() + ".ckpt.prev"));  // nothing to fall back on
  CHECK_THROWS_WITH(service::read_checkpoint(file, service::LearnMode::async), Catch::Matchers::Contains("checkpoint format 1") &&
                                                        Catch::Matchers::Contains("tcrl 0.1"));
  testing::TestServer restarted(true, dir.string());
  CHECK(restarted.restored() == 0);
  CHECK(std::filesystem::exists(file));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a saved session comes back after a restart with its learning state", "[checkpoint][integration]") {
  const auto dir = testing::fresh_state_dir("restore");
  for (auto [env, algo, obs_dim] : {std::tuple{"cartpole", "tc-dqn", 4}, std::tuple{"pendulum", "tc-ddpg", 3}}) {
    INFO(algo);
    std::string session;
    Value stats_before;
    std::vector<Value> actions_before;
    {
      testing::TestServer server(true, dir.string());
      clients::LazyPirateClient client(server.endpoint(), 5000, 0);
      const auto o = options(env, algo, 1600);
      session = clients::create_session(client, o, {});
      clients::ServerController controller(client, session, "a");
      clients::run_episodes(o, controller, nullptr);
      const Value saved = client.call({{"op", "save"}, {"session", session}});
      CHECK(std::filesystem::exists(*saved.find("path")->get_if<std::string>()));
      stats_before = *client.call({{"op", "stats"}, {"session", session}}).find("stats");
      actions_before = greedy_actions(client, session, obs_dim);
    }
    testing::TestServer restarted(true, dir.string());
    CHECK(restarted.restored() >= 1);
    clients::LazyPirateClient client(restarted.endpoint(), 5000, 0);
    const Value stats_after = *client.call({{"op", "stats"}, {"session", session}}).find("stats");
    for (const char* key : {"env_steps", "gradient_steps", "episodes", "returns", "target_updates", "last_td_loss"}) {
      INFO(key);
      CHECK(*stats_after.find(key) == *stats_before.find(key));
    }
    // The losses averaged over the last gradient steps go on where they were, not from the
    // last step's loss alone.
    for (const char* key : {"td_loss", "tc_loss"}) {
      INFO(key);
      REQUIRE(stats_before.find("summary")->find(key)->number() > 0.0);
      CHECK(*stats_after.find("summary")->find(key) == *stats_before.find("summary")->find(key));
    }
    CHECK(greedy_actions(client, session, obs_dim) == actions_before);
    // and it goes on learning
    const auto o = options(env, algo, 400);
    clients::ServerController controller(client, session, "b");
    clients::run_episodes(o, controller, nullptr);
    const Value later = *client.call({{"op", "stats"}, {"session", session}}).find("stats");
    CHECK(*later.find("env_steps")->get_if<std::int64_t>() == *stats_before.find("env_steps")->get_if<std::int64_t>() + 400);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("a corrupt checkpoint is skipped and left in place", "[checkpoint]") {
  const auto dir = testing::fresh_state_dir("corrupt");
  std::string session;
  {
    testing::TestServer server(true, dir.string());
    clients::LazyPirateClient client(server.endpoint(), 5000, 0);
    session = clients::create_session(client, options("cartpole", "dqn", 10), {});
    client.call({{"op", "save"}, {"session", session}});
  }
  const auto file = dir / (session + ".ckpt");
  std::filesystem::remove(dir / (session + ".ckpt.prev"));  // nothing to fall back on (test_durability.cpp has that)
  {
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    f.put('\x7f');  // one flipped byte: the CRC no longer matches
  }
  std::ofstream(dir / "garbage.ckpt") << "not a checkpoint";
  testing::TestServer restarted(true, dir.string());
  CHECK(restarted.restored() == 0);
  CHECK(std::filesystem::exists(file));
  clients::LazyPirateClient client(restarted.endpoint(), 5000, 0);
  CHECK_THROWS_AS(client.call({{"op", "stats"}, {"session", session}}), clients::ServerError);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a restore is admitted by the memory limits as a create is, and a refused one stays on disk", "[checkpoint][memory]") {
  const auto dir = testing::fresh_state_dir("admit");
  std::string session;
  {
    testing::TestServer server(true, dir.string());
    clients::LazyPirateClient client(server.endpoint(), 5000, 0);
    agents::Settings settings;
    settings["replay_capacity"] = 200000.0;  // about 7 MiB of replay
    session = clients::create_session(client, options("cartpole", "dqn", 10), settings);
    client.call({{"op", "save"}, {"session", session}});
  }
  service::ServerOptions small = testing::test_options(true, dir.string());
  small.max_session_mb = 4;
  {
    testing::TestServer restarted(small);
    CHECK(restarted.restored() == 0);
    CHECK(std::filesystem::exists(dir / (session + ".ckpt")));
  }
  testing::TestServer roomy(true, dir.string());
  CHECK(roomy.restored() == 1);
  std::filesystem::remove_all(dir);
}

TEST_CASE("save without a state dir is unavailable; close keeps the last state aside, discard deletes it", "[checkpoint]") {
  {
    testing::TestServer server(true);
    clients::LazyPirateClient client(server.endpoint(), 5000, 0);
    const std::string s = clients::create_session(client, options("cartpole", "dqn", 10), {});
    try {
      client.call({{"op", "save"}, {"session", s}});
      FAIL("save succeeded without a state dir");
    } catch (const clients::ServerError& e) {
      CHECK(e.code() == "unavailable");
    }
  }
  const auto dir = testing::fresh_state_dir("close");
  testing::TestServer server(true, dir.string());
  clients::LazyPirateClient client(server.endpoint(), 5000, 0);
  const std::string s = clients::create_session(client, options("cartpole", "dqn", 10), {});
  client.call({{"op", "save"}, {"session", s}});
  CHECK(std::filesystem::exists(dir / (s + ".ckpt")));
  for (int t = 0; t < 5; ++t) {  // learned after the save: the kept file has it
    proto::Map step{{"op", "step"}, {"session", s}, {"obs", Array{0.0, 0.0, 0.0, 0.0}}};
    if (t == 0) step.emplace_back("reset", true); else step.emplace_back("reward", 1.0);
    client.call(step);
  }
  const Value closed = client.call({{"op", "close"}, {"session", s}});
  CHECK_FALSE(std::filesystem::exists(dir / (s + ".ckpt")));
  const auto kept = dir / "closed" / (s + ".ckpt");
  CHECK(*closed.find("kept") == Value(kept.string()));
  CHECK(service::read_checkpoint(kept, service::LearnMode::async)->env_steps() == 4);
  {
    // Not restored from there; moved back into the state dir, it is.
    testing::TestServer restarted(true, dir.string());
    CHECK(restarted.restored() == 0);
  }
  std::filesystem::rename(kept, dir / (s + ".ckpt"));
  testing::TestServer restarted(true, dir.string());
  CHECK(restarted.restored() == 1);
  clients::LazyPirateClient again(restarted.endpoint(), 5000, 0);
  const Value discarded = again.call({{"op", "close"}, {"session", s}, {"discard", true}});
  CHECK(discarded.find("kept") == nullptr);
  CHECK_FALSE(std::filesystem::exists(dir / (s + ".ckpt")));
  CHECK_FALSE(std::filesystem::exists(kept));
  std::filesystem::remove_all(dir);
}

TEST_CASE("guard rails and what they did come back after a restart", "[checkpoint][integration][guards]") {
  const auto dir = testing::fresh_state_dir("guards");
  std::string session;
  Value guards_before;
  {
    testing::TestServer server(true, dir.string());
    clients::LazyPirateClient client(server.endpoint(), 5000, 0);
    const proto::Map guards{{"action_low", Array{-0.5}}, {"max_change", Array{0.25}},
                            {"safe_ranges", Array{proto::Map{{"obs", 0}, {"low", -1.0}, {"high", 1.0}}}}};
    const Value created = client.call({{"op", "create"}, {"algo", "ddpg"}, {"obs_dim", 3},
                                       {"action", proto::Map{{"low", Array{-2.0}}, {"high", Array{2.0}}}},
                                       {"guards", guards}});
    session = *created.find("session")->get_if<std::string>();
    client.call({{"op", "step"}, {"session", session}, {"obs", Array{0.0, 0.0, 0.0}}, {"reset", true}});
    client.call({{"op", "step"}, {"session", session}, {"obs", Array{5.0, 0.0, 0.0}}, {"reward", 0.0}});  // a fallback
    client.call({{"op", "save"}, {"session", session}});
    guards_before = *client.call({{"op", "stats"}, {"session", session}}).find("stats")->find("guards");
    CHECK(*guards_before.find("fallbacks") == Value(std::int64_t{1}));
  }
  testing::TestServer restarted(true, dir.string());
  REQUIRE(restarted.restored() == 1);
  clients::LazyPirateClient client(restarted.endpoint(), 5000, 0);
  CHECK(*client.call({{"op", "stats"}, {"session", session}}).find("stats")->find("guards") == guards_before);
  std::filesystem::remove_all(dir);
}
