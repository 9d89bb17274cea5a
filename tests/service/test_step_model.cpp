// The step op against a model of PROTOCOL.md: thousands of random steps over several
// actor streams (episode starts, ends by terminated or truncated, numbered retries, stale
// numbers, missing rewards, wrong sizes), each reply and the session's counters checked
// against what the spec says they must be. And a create/act/step/save/close lifecycle
// loop that must leave nothing behind.
#include <catch2/catch.hpp>

#include <filesystem>
#include <random>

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

// What the spec says one actor stream holds.
struct ModelStream {
  bool exists = false;
  bool in_episode = false;
  double episode_return = 0.0;
  std::int64_t episode_length = 0;
  std::optional<std::int64_t> last_seq;
  Map last_body;  // the last numbered step, to retry exactly
  Value last_reply;
};

std::string code_of(const Value& reply) {
  return at(reply, "ok") == Value(true) ? "ok" : text(at(reply, "error"), "code");
}

}  // namespace

TEST_CASE("5 500 random steps over three streams do exactly what PROTOCOL.md says", "[model]") {
  testing::TestServer server(/*sync_learner=*/true);
  RawClient client(server.endpoint());
  const std::string session = text(client.call({{"op", "create"}, {"algo", "tc-dqn"}, {"obs_dim", 2},
                                                {"action", Map{{"n", 3}}}, {"seed", 11},
                                                {"config", Map{{"hidden", Array{8.0}}, {"batch", 8.0},
                                                               {"learning_starts", 50.0}}}}),
                                   "session");
  std::mt19937_64 rng(20261214);
  const auto pick = [&](int n) { return static_cast<int>(rng() % static_cast<std::uint64_t>(n)); };
  std::map<std::string, ModelStream> model;
  std::int64_t env_steps = 0, episodes = 0, next_seq = 0;
  std::vector<double> returns;
  std::map<std::string, int> seen;

  for (int i = 0; i < 5500; ++i) {
    const std::string actor = std::string(1, static_cast<char>('a' + pick(3)));
    ModelStream& m = model[actor];
    const int kind = pick(10);
    Map body = {{"op", "step"}, {"id", i}, {"session", session}, {"actor", actor}};
    Array obs = {std::uniform_real_distribution<double>(-1, 1)(rng), std::uniform_real_distribution<double>(-1, 1)(rng)};
    const double reward = static_cast<double>(pick(21) - 10) / 4;
    std::string expect = "ok";
    bool repeat = false;
    if (kind == 0 && m.last_seq) {  // a retry of the stream's last numbered step, exactly
      repeat = true;
      body = m.last_body;
    } else if (kind == 1 && m.last_seq) {  // a stale number with another observation
      body.emplace_back("seq", *m.last_seq);
      body.emplace_back("obs", obs);
      body.emplace_back("reward", reward);
      expect = "bad_field";
    } else if (kind == 2) {  // the wrong size: refused, and creates no stream
      body.emplace_back("obs", Array{0.5});
      body.emplace_back("reward", reward);
      expect = "bad_field";
    } else if (kind == 3 && m.in_episode) {  // no reward inside an episode
      body.emplace_back("obs", obs);
      expect = "bad_field";
    } else {
      const bool reset = pick(20) == 0;
      const std::int64_t seq = ++next_seq;
      body.emplace_back("seq", seq);
      body.emplace_back("obs", obs);
      if (reset) body.emplace_back("reset", true);
      if (m.in_episode || pick(2) == 0) body.emplace_back("reward", reward);
      const int end = pick(12);
      if (end == 0) body.emplace_back("terminated", true);
      if (end == 1) body.emplace_back("truncated", true);
    }
    const Value reply = client.call(body);
    const std::string code = code_of(reply);
    ++seen[repeat ? "repeat" : code + std::to_string(kind)];
    INFO("step " << i << " kind " << kind << " actor " << actor << ": " << (code == "ok" ? "" : text(at(reply, "error"), "message")));
    REQUIRE(code == expect);
    if (code != "ok") continue;  // the model, like the session, is unchanged
    if (repeat) {
      Map again = std::get<Map>(m.last_reply.data);
      again.emplace_back("repeated", true);
      Map got = std::get<Map>(reply.data);
      std::erase_if(got, [](const auto& kv) { return kv.first == "id"; });
      std::erase_if(again, [](const auto& kv) { return kv.first == "id"; });
      CHECK(Value(got) == Value(again));
      continue;
    }
    m.exists = true;
    const Value* reset = body.end() != std::find_if(body.begin(), body.end(), [](auto& kv) { return kv.first == "reset"; })
                             ? &at(Value(body), "reset") : nullptr;
    const bool starts = reset != nullptr || !m.in_episode;
    const bool ends = Value(body).find("terminated") || Value(body).find("truncated");
    if (starts) {
      m.in_episode = true;
      m.episode_return = 0.0;
      m.episode_length = 0;
      CHECK(at(reply, "action").get_if<std::int64_t>() != nullptr);
    } else {
      ++env_steps;
      m.episode_return += reward;
      ++m.episode_length;
      if (ends) {
        CHECK(at(reply, "episode_return").number() == Approx(m.episode_return));
        CHECK(integer(reply, "episode_length") == m.episode_length);
        CHECK(at(reply, "action").is_null());
        returns.push_back(m.episode_return);
        ++episodes;
        m.in_episode = false;
      } else {
        CHECK(at(reply, "action").get_if<std::int64_t>() != nullptr);
      }
    }
    m.last_seq = integer(Value(body), "seq");
    m.last_body = body;
    m.last_reply = reply;

    if (i % 250 == 0 || i == 5499) {
      const Value stats = at(client.call({{"op", "stats"}, {"session", session}}), "stats");
      REQUIRE(integer(stats, "env_steps") == env_steps);
      REQUIRE(integer(stats, "episodes") == episodes);
      const auto& got = testing::array(stats, "returns");
      REQUIRE(got.size() == returns.size());
      for (std::size_t k = 0; k < got.size(); ++k) CHECK(got[k].number() == Approx(returns[k]));
      std::int64_t streams = 0;
      for (const auto& [name, s] : model) streams += s.exists ? 1 : 0;
      CHECK(integer(stats, "actors") == streams);
    }
  }
  // The random walk reached every kind of step, episode ends included.
  CHECK(episodes > 50);
  CHECK(env_steps > 2000);
  CHECK(seen["repeat"] > 100);
  for (const char* kind : {"bad_field1", "bad_field2", "bad_field3"}) {
    INFO(kind);
    CHECK(seen[kind] > 50);
  }
}

TEST_CASE("200 create, train, save and close rounds leave no session or stream behind, and only the kept checkpoints", "[model][lifecycle]") {
  const auto dir = std::filesystem::temp_directory_path() / ("tcrl-lifecycle-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  {
    testing::TestServer server(testing::test_options(/*sync_learner=*/false, dir.string()));
    RawClient client(server.endpoint());
    std::set<std::string> ids;
    for (int round = 0; round < 200; ++round) {
      const bool box = round % 2 == 1;
      Map action = box ? Map{{"low", Array{-1.0}}, {"high", Array{1.0}}} : Map{{"n", 2}};
      Map config = box ? Map{{"actor_hidden", Array{8.0}}, {"critic_hidden", Array{8.0}}, {"batch", 4.0},
                             {"learning_starts", 4.0}, {"replay_capacity", 64.0}}
                       : Map{{"hidden", Array{8.0}}, {"batch", 4.0}, {"learning_starts", 4.0},
                             {"replay_capacity", 64.0}};
      const Value created = client.call({{"op", "create"}, {"algo", box ? "tc-ddpg" : "tc-dqn"}, {"obs_dim", 2},
                                         {"action", action}, {"config", config}});
      INFO("round " << round);
      const std::string id = text(created, "session");
      REQUIRE(ids.insert(id).second);  // ids are never reused
      for (int t = 0; t < 12; ++t) {
        Map step = {{"op", "step"}, {"session", id}, {"obs", Array{0.1 * t, -0.1}}};
        if (t == 0) step.emplace_back("reset", true); else step.emplace_back("reward", 1.0);
        REQUIRE(at(client.call(step), "ok") == Value(true));
      }
      REQUIRE(at(client.call({{"op", "act"}, {"session", id}, {"obs", Array{0.0, 0.0}}}), "ok") == Value(true));
      if (round % 4 == 0) {
        const Value saved = client.call({{"op", "save"}, {"session", id}});
        REQUIRE(std::filesystem::exists(text(saved, "path")));  // on disk when answered
      }
      // Every other round discards; the others keep the closed session's last state aside.
      const bool discard = round % 3 == 0;
      const Value closed = client.call({{"op", "close"}, {"session", id}, {"discard", discard}});
      REQUIRE(at(closed, "ok") == Value(true));
      CHECK_FALSE(std::filesystem::exists(dir / (id + ".ckpt")));  // no live checkpoint when answered
      CHECK(std::filesystem::exists(dir / "closed" / (id + ".ckpt")) == !discard);
      if (!discard) CHECK(text(closed, "kept") == (dir / "closed" / (id + ".ckpt")).string());
      CHECK(testing::array(client.call({{"op", "list"}}), "sessions").empty());
      CHECK(text(at(client.call({{"op", "stats"}, {"session", id}}), "error"), "code") == "unknown_session");
    }
  }
  // Nothing was left for the shutdown checkpoint to write, and only the kept ones are aside.
  std::size_t kept = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) CHECK(entry.path().filename() == "closed");
  for (const auto& entry : std::filesystem::directory_iterator(dir / "closed")) {
    CHECK(entry.path().extension() == ".ckpt");  // no temporaries
    ++kept;
  }
  CHECK(kept == 133);  // the rounds not divisible by 3
  std::filesystem::remove_all(dir);
}
