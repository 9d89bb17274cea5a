// Checkpoints under failure: a write that fails part way, a corrupt newest checkpoint, a
// close that cannot keep the state, interrupted writes' temporaries, and the periodic
// checkpoints. (kill -9 of the real server: check_durability.py.)
#include <catch2/catch.hpp>

#include <sys/resource.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <thread>

#include "raw_client.h"
#include "reply_fields.h"
#include "test_server.h"

using namespace tcrl;
using namespace tcrl::testing;
using proto::Array;
using proto::Map;
using proto::Value;

namespace {

// A DQN session that only stores transitions; hidden "64,64" makes a checkpoint of about
// 110 KB, "8" one of a few KB.
std::string new_session(RawClient& client, const std::string& hidden = "8") {
  return text(client.call({{"op", "create"}, {"algo", "dqn"}, {"obs_dim", 4}, {"action", Map{{"n", 2}}}, {"seed", 2},
                           {"config", Map{{"hidden", hidden}, {"replay_capacity", 50000.0}, {"learning_starts", 1e6}}}}),
              "session");
}

// n transitions, after an episode start.
void run_steps(RawClient& client, const std::string& session, int n) {
  client.call({{"op", "step"}, {"session", session}, {"obs", Array{0.1, 0.2, 0.3, 0.4}}, {"reset", true}});
  for (int t = 0; t < n; ++t) {
    REQUIRE(at(client.call({{"op", "step"}, {"session", session}, {"obs", Array{0.1 * t, 0.2, 0.3, 0.4}},
                            {"reward", 1.0}}),
               "ok") == Value(true));
  }
}

std::int64_t env_steps_in(const std::filesystem::path& file) { return service::read_checkpoint(file, service::LearnMode::async)->env_steps(); }

bool has_temporary(const std::filesystem::path& dir) {
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() == ".tmp") return true;
  }
  return false;
}

// Files larger than limit cannot be written meanwhile (EFBIG), as on a full disk.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t limit) {
    std::signal(SIGXFSZ, SIG_IGN);  // the write fails instead of the process dying
    ::getrlimit(RLIMIT_FSIZE, &saved_);
    rlimit small = saved_;
    small.rlim_cur = limit;
    ::setrlimit(RLIMIT_FSIZE, &small);
  }
  ~FileSizeLimit() { ::setrlimit(RLIMIT_FSIZE, &saved_); }

 private:
  rlimit saved_{};
};

}  // namespace

TEST_CASE("a save that fails part way answers unavailable and keeps the last two checkpoints", "[durability]") {
  const auto dir = fresh_state_dir("durability-failed-save");
  TestServer server(true, dir.string());
  RawClient client(server.endpoint());
  const std::string big = new_session(client, "64,64");
  const std::string small = new_session(client);
  run_steps(client, big, 300);
  REQUIRE(at(client.call({{"op", "save"}, {"session", big}}), "ok") == Value(true));
  run_steps(client, big, 300);
  REQUIRE(at(client.call({{"op", "save"}, {"session", big}}), "ok") == Value(true));  // now 600 and 300 are kept
  run_steps(client, big, 300);
  {
    FileSizeLimit limit(16 * 1024);  // the big session's checkpoint takes about 110 KB
    const Value failed = client.call({{"op", "save"}, {"session", big}});
    CHECK(text(at(failed, "error"), "code") == "unavailable");
    CHECK_THAT(text(at(failed, "error"), "message"), Catch::Matchers::Contains("File too large") &&
                                                         Catch::Matchers::Contains("previous checkpoints are intact"));
    CHECK_FALSE(has_temporary(dir));
    CHECK(env_steps_in(dir / (big + ".ckpt")) == 600);
    CHECK(env_steps_in(dir / (big + ".ckpt.prev")) == 300);
    // stats says so, and another session that fits is saved meanwhile.
    const Value checkpoint = at(at(client.call({{"op", "stats"}, {"session", big}}), "stats"), "checkpoint");
    CHECK_THAT(text(checkpoint, "error"), Catch::Matchers::Contains("File too large"));
    CHECK(integer(checkpoint, "env_steps") == 600);
    CHECK(at(client.call({{"op", "save"}, {"session", small}}), "ok") == Value(true));
  }
  // Once there is room again the same save works, and the error is gone from stats.
  REQUIRE(at(client.call({{"op", "save"}, {"session", big}}), "ok") == Value(true));
  CHECK(env_steps_in(dir / (big + ".ckpt")) == 900);
  CHECK(env_steps_in(dir / (big + ".ckpt.prev")) == 600);
  CHECK(at(at(client.call({{"op", "stats"}, {"session", big}}), "stats"), "checkpoint").find("error") == nullptr);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a corrupt newest checkpoint is set aside and the previous one restores", "[durability]") {
  const auto dir = fresh_state_dir("durability-fallback");
  std::string session;
  {
    TestServer server(true, dir.string());
    RawClient client(server.endpoint());
    session = new_session(client);
    run_steps(client, session, 20);
    client.call({{"op", "save"}, {"session", session}});
    run_steps(client, session, 20);
    client.call({{"op", "save"}, {"session", session}});
    run_steps(client, session, 20);
  }  // saved at shutdown: newest 60, previous 40
  {
    std::fstream f(dir / (session + ".ckpt"), std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    f.put('\x55');
  }
  TestServer restarted(true, dir.string());
  CHECK(restarted.restored() == 1);
  RawClient client(restarted.endpoint());
  CHECK(integer(at(client.call({{"op", "stats"}, {"session", session}}), "stats"), "env_steps") == 40);
  int aside = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    aside += entry.path().filename().string().rfind(session + ".ckpt.unreadable-", 0) == 0;
  }
  CHECK(aside == 1);  // never deleted
  std::filesystem::remove_all(dir);
}

TEST_CASE("a close that cannot keep the session's state changes nothing", "[durability]") {
  const auto dir = fresh_state_dir("durability-close");
  TestServer server(true, dir.string());
  RawClient client(server.endpoint());
  const std::string session = new_session(client);
  run_steps(client, session, 10);
  REQUIRE(at(client.call({{"op", "save"}, {"session", session}}), "ok") == Value(true));
  std::ofstream(dir / "closed") << "a file where the closed sessions' directory goes";
  const Value failed = client.call({{"op", "close"}, {"session", session}});
  CHECK(text(at(failed, "error"), "code") == "unavailable");
  CHECK_THAT(text(at(failed, "error"), "message"), Catch::Matchers::Contains("the session stays open"));
  CHECK(integer(at(client.call({{"op", "stats"}, {"session", session}}), "stats"), "env_steps") == 10);
  CHECK(std::filesystem::exists(dir / (session + ".ckpt")));
  run_steps(client, session, 5);  // and it is served as before
  std::filesystem::remove(dir / "closed");
  REQUIRE(at(client.call({{"op", "close"}, {"session", session}}), "ok") == Value(true));
  CHECK(env_steps_in(dir / "closed" / (session + ".ckpt")) == 15);
  CHECK_FALSE(std::filesystem::exists(dir / (session + ".ckpt")));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a temporary left by an interrupted write is removed at start, the checkpoint kept", "[durability]") {
  const auto dir = fresh_state_dir("durability-temporary");
  std::string session;
  {
    TestServer server(true, dir.string());
    RawClient client(server.endpoint());
    session = new_session(client);
    run_steps(client, session, 3);
  }
  std::ofstream(dir / (session + ".ckpt.tmp")) << "half a checkpoint";
  TestServer restarted(true, dir.string());
  CHECK(restarted.restored() == 1);
  CHECK_FALSE(std::filesystem::exists(dir / (session + ".ckpt.tmp")));
  std::filesystem::remove_all(dir);
}

TEST_CASE("periodic checkpoints write the sessions that learned and leave the others", "[durability]") {
  const auto dir = fresh_state_dir("durability-periodic");
  service::ServerOptions options = test_options(/*sync_learner=*/true, dir.string());
  options.checkpoint_every_seconds = 0.05;
  TestServer server(options);
  RawClient client(server.endpoint());
  const std::string busy = new_session(client);
  const std::string idle = new_session(client);
  auto checkpointed_steps = [&](const std::string& s) {
    const Value checkpoint = at(at(client.call({{"op", "stats"}, {"session", s}}), "stats"), "checkpoint");
    return checkpoint.find("env_steps") ? integer(checkpoint, "env_steps") : std::int64_t{-1};
  };
  auto wait_for = [&](const std::string& s, std::int64_t steps) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (checkpointed_steps(s) != steps && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return checkpointed_steps(s);
  };
  CHECK(wait_for(idle, 0) == 0);  // each session once, from the start
  CHECK(wait_for(busy, 0) == 0);
  const auto idle_written = std::filesystem::last_write_time(dir / (idle + ".ckpt"));
  run_steps(client, busy, 25);
  CHECK(wait_for(busy, 25) == 25);
  CHECK(env_steps_in(dir / (busy + ".ckpt")) == 25);
  run_steps(client, busy, 25);
  CHECK(wait_for(busy, 50) == 50);
  CHECK(std::filesystem::last_write_time(dir / (idle + ".ckpt")) == idle_written);  // unchanged: not rewritten
  CHECK_FALSE(std::filesystem::exists(dir / (idle + ".ckpt.prev")));
  server.stop();  // no periodic checkpoint may write into the directory being removed
  std::filesystem::remove_all(dir);
}

TEST_CASE("a session still being restored is listed and answered unavailable with a retry hint", "[durability]") {
  service::ServerOptions options;
  options.sync_learner = true;
  service::SessionRegistry registry(options);
  service::Mailbox mailbox;
  service::RequestHandler handler(options, registry, nullptr, nullptr, mailbox);
  auto call = [&](Map body) {
    body.insert(body.begin(), {"v", 1});
    const auto reply = handler.handle("peer", proto::encode(Value(std::move(body))));
    REQUIRE(reply.has_value());
    return proto::decode(*reply, 1 << 20);
  };
  const std::string id = "0123456789abcdef";
  registry.expect_restore({{id, ""}});
  const Value waiting = call({{"op", "stats"}, {"session", id}});
  CHECK(text(at(waiting, "error"), "code") == "unavailable");
  CHECK(integer(at(waiting, "error"), "retry_after_ms") > 0);
  const Value listed = call({{"op", "list"}});
  REQUIRE(at(listed, "sessions").get_if<Array>()->size() == 1);
  CHECK(at(at(listed, "sessions").get_if<Array>()->front(), "restoring") == Value(true));
  CHECK(text(call({{"op", "hello"}}), "server") == "tcrl");  // the rest is served meanwhile

  registry.restore_done(id);  // its checkpoint could not be used: now it is simply not there
  CHECK(text(at(call({{"op", "stats"}, {"session", id}}), "error"), "code") == "unknown_session");
  CHECK(at(call({{"op", "list"}}), "sessions").get_if<Array>()->empty());
}

TEST_CASE("after a restart from an older checkpoint, the stream's own client hears what was lost though another stepped it first",
          "[durability]") {
  const auto dir = fresh_state_dir("durability-restart-report");
  const auto older = fresh_state_dir("durability-restart-report-older");
  std::string session;
  {
    TestServer server(/*sync_learner=*/true, dir.string());
    RawClient plant(server.endpoint());
    session = new_session(plant);
    auto step = [&](std::int64_t seq, Map fields) {
      Map body{{"op", "step"}, {"session", session}, {"actor", "plant"}, {"obs", Array{0.1, 0.2, 0.3, 0.4}}, {"seq", seq}};
      for (auto& f : fields) body.push_back(std::move(f));
      REQUIRE(at(plant.call(std::move(body)), "ok") == Value(true));
    };
    step(0, {{"reset", true}});
    for (std::int64_t seq = 1; seq <= 100; ++seq) step(seq, {{"reward", 1.0}});
    REQUIRE(at(plant.call({{"op", "save"}, {"session", session}}), "ok") == Value(true));
    std::filesystem::copy(dir, older, std::filesystem::copy_options::recursive);  // what a kill -9 leaves
    for (std::int64_t seq = 101; seq <= 150; ++seq) step(seq, {{"reward", 1.0}});
  }
  TestServer restarted(/*sync_learner=*/true, older.string());
  const auto first_step = [&](RawClient& client) {
    return client.call({{"op", "step"}, {"session", session}, {"actor", "plant"}, {"obs", Array{0.1, 0.2, 0.3, 0.4}},
                        {"reset", true}});
  };
  RawClient other(restarted.endpoint()), plant(restarted.endpoint());
  CHECK(integer(first_step(other), "stream_env_steps") == 100);  // another connection got there first
  const Value told = first_step(plant);                           // the plant, reconnected, takes its stream back
  CHECK(integer(told, "stream_env_steps") == 100);
  CHECK(told.find("actor_warning") != nullptr);
  // Each connection is told once.
  CHECK(first_step(plant).find("stream_env_steps") == nullptr);
  std::filesystem::remove_all(dir);
  std::filesystem::remove_all(older);
}

TEST_CASE("stats say whether the session holds what its last checkpoint does not", "[durability]") {
  const auto dir = fresh_state_dir("durability-unsaved");
  service::ServerOptions options = test_options(/*sync_learner=*/true, dir.string());
  options.checkpoint_every_seconds = 0;  // only the writes a request waits for
  TestServer server(options);
  RawClient client(server.endpoint());
  const std::string session = new_session(client);
  const auto checkpoint = [&] { return at(at(client.call({{"op", "stats"}, {"session", session}}), "stats"), "checkpoint"); };
  run_steps(client, session, 3);
  CHECK(at(checkpoint(), "unsaved") == Value(true));
  // A configure replies once a checkpoint holds the change, and with it the steps.
  REQUIRE(client.call({{"op", "configure"}, {"session", session}, {"settings", Map{{"eps_end", 0.2}}}}).find("error") ==
          nullptr);
  const Value saved = checkpoint();
  CHECK(integer(saved, "env_steps") == 3);
  CHECK(at(saved, "unsaved") == Value(false));
  std::filesystem::remove_all(dir);
}
