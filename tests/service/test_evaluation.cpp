// Evaluation episodes and the kept best policy through a live server: a round acts greedily
// with the policy frozen at its start and learns nothing; the best round's policy is kept,
// exported, rolled back to, and survives a restart; bad requests are refused.
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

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

// A DDPG session that learns from its 10th step on, so its greedy action moves at once.
std::string create_ddpg(RawClient& client) {
  return text(client.call({{"op", "create"}, {"algo", "ddpg"}, {"obs_dim", 1},
                           {"action", Map{{"low", Array{-1.0}}, {"high", Array{1.0}}}},
                           {"config", Map{{"learning_starts", 10}, {"batch", 8}}}}),
              "session");
}

struct Stepper {
  RawClient& client;
  std::string session;
  Value step(const std::string& actor, double obs, Map fields) {
    Map request{{"op", "step"}, {"session", session}, {"actor", actor}, {"obs", Array{obs}}};
    for (auto& field : fields) request.push_back(std::move(field));
    return client.call(std::move(request));
  }
  // Training steps on their own stream, rewarding actions near +1.
  void train(int steps) {
    Value reply = step("trainer", 0.3, {{"reset", true}});
    for (int t = 0; t < steps; ++t) {
      const double a = array(reply, "action")[0].number();
      reply = step("trainer", 0.3, {{"reward", a}});
    }
  }
  double greedy(double obs) {
    const Value reply = client.call({{"op", "act"}, {"session", session}, {"obs", Array{obs}}, {"explore", false}});
    return array(reply, "action")[0].number();
  }
  Value stats() { return at(client.call({{"op", "stats"}, {"session", session}}), "stats"); }
  // One evaluation episode of `length` steps on stream "eval" with reward r each, in a round of n.
  Value evaluation_episode(int n, int length, double r, double* first_action = nullptr) {
    Value reply = step("eval", 0.5, {{"reset", true}, {"evaluation", n}});
    if (first_action) *first_action = array(reply, "action")[0].number();
    for (int t = 1; t < length; ++t) reply = step("eval", 0.5, {{"reward", r}});
    return step("eval", 0.5, {{"reward", r}, {"terminated", true}});
  }
};

}  // namespace

TEST_CASE("an evaluation round acts greedily with its frozen policy, learns nothing and keeps the best",
          "[integration][evaluation]") {
  testing::TestServer server(/*sync_learner=*/true);
  RawClient client(server.endpoint(), zmq::socket_type::dealer);
  Stepper s{client, create_ddpg(client)};
  s.train(30);
  const std::int64_t learned = integer(s.stats(), "env_steps");
  const std::int64_t episodes = integer(s.stats(), "episodes");

  // A round of two: the policy is frozen when it begins, though training goes on between.
  const Value begin = s.step("eval", 0.5, {{"reset", true}, {"evaluation", 2}});
  const double frozen_action = array(begin, "action")[0].number();
  CHECK(frozen_action == Approx(s.greedy(0.5)));
  s.train(40);  // another stream learns meanwhile
  const double moved = s.greedy(0.5);
  REQUIRE(std::abs(moved - frozen_action) > 1e-6);
  const Value mid = s.step("eval", 0.5, {{"reward", 1.0}});
  CHECK(array(mid, "action")[0].number() == frozen_action);  // greedy with the frozen policy
  const Value first_end = s.step("eval", 0.5, {{"reward", 1.0}, {"terminated", true}});
  CHECK(integer(at(first_end, "evaluation"), "episode") == 1);
  CHECK(at(first_end, "evaluation").find("mean_return") == nullptr);
  const Value second_end = s.evaluation_episode(2, 3, 1.0);
  CHECK(integer(at(second_end, "evaluation"), "episode") == 2);
  CHECK(at(at(second_end, "evaluation"), "mean_return").number() == Approx((2.0 + 3.0) / 2));
  CHECK(at(at(second_end, "evaluation"), "kept") == Value(true));

  Value stats = s.stats();
  CHECK(integer(stats, "env_steps") == learned + 40);  // the trainer's steps only
  CHECK(integer(stats, "episodes") == episodes);
  const Value& evaluation = at(stats, "evaluation");
  CHECK(integer(evaluation, "rounds") == 1);
  CHECK(integer(evaluation, "episodes") == 2);
  CHECK(integer(evaluation, "env_steps") == 5);
  CHECK(integer(at(evaluation, "best"), "env_steps") == learned);  // the policy's age at the round's start
  CHECK(text(evaluation, "acting") == "learned");

  // A worse round is not kept; a training episode abandons an open round.
  CHECK(at(at(s.evaluation_episode(1, 2, -1.0), "evaluation"), "kept") == Value(false));
  s.evaluation_episode(3, 2, 5.0);
  s.train(1);
  s.step("eval", 0.5, {{"reset", true}});  // a training episode on the eval stream
  stats = s.stats();
  CHECK(integer(at(stats, "evaluation"), "abandoned_rounds") == 1);
  CHECK(at(at(at(stats, "evaluation"), "best"), "mean_return").number() == Approx(2.5));
  CHECK(at(at(at(stats, "evaluation"), "last"), "mean_return").number() == Approx(-2.0));
}

TEST_CASE("the kept best policy is exported, rolled back to, and kept across a restart", "[integration][evaluation]") {
  const auto dir = testing::fresh_state_dir("evaluation-kept");
  std::string session;
  double kept_action = 0.0;
  {
    testing::TestServer server(/*sync_learner=*/true, dir.string());
    RawClient client(server.endpoint(), zmq::socket_type::dealer);
    Stepper s{client, create_ddpg(client)};
    session = s.session;
    CHECK(error_code(client.call({{"op", "export"}, {"session", session}, {"policy", "best"}})) == "bad_field");
    CHECK(error_code(client.call({{"op", "configure"}, {"session", session}, {"rollback", "acting"}})) == "bad_field");
    s.train(30);
    s.evaluation_episode(1, 4, 1.0, &kept_action);
    s.train(40);
    REQUIRE(std::abs(s.greedy(0.5) - kept_action) > 1e-6);

    const Value best = at(client.call({{"op", "export"}, {"session", session}, {"policy", "best"}}), "policy");
    CHECK(at(at(best, "evaluation"), "mean_return").number() == Approx(4.0));
    CHECK(integer(best, "env_steps") == 30);
    const Value acting = at(client.call({{"op", "export"}, {"session", session}}), "policy");
    CHECK(acting.find("evaluation") == nullptr);
    CHECK(integer(acting, "env_steps") == 70);

    // acting: the kept best acts, while learning goes on from the current nets
    REQUIRE(client.call({{"op", "configure"}, {"session", session}, {"rollback", "acting"}}).find("error") == nullptr);
    CHECK(s.greedy(0.5) == Approx(kept_action));
    s.train(5);
    CHECK(s.greedy(0.5) == Approx(kept_action));
    CHECK(text(at(s.stats(), "evaluation"), "acting") == "best");
    REQUIRE(at(client.call({{"op", "save"}, {"session", session}}), "ok") == Value(true));
  }
  testing::TestServer restarted(/*sync_learner=*/true, dir.string());
  RawClient client(restarted.endpoint(), zmq::socket_type::dealer);
  Stepper s{client, session};
  const Value evaluation = at(s.stats(), "evaluation");
  CHECK(text(evaluation, "acting") == "best");
  CHECK(integer(evaluation, "rounds") == 1);
  CHECK(at(at(evaluation, "best"), "mean_return").number() == Approx(4.0));
  CHECK(s.greedy(0.5) == Approx(kept_action));
  // off: acting follows learning again
  REQUIRE(client.call({{"op", "configure"}, {"session", session}, {"rollback", "off"}}).find("error") == nullptr);
  CHECK(std::abs(s.greedy(0.5) - kept_action) > 1e-6);
  // learning: the learner's actor takes the kept weights, and acting follows it
  const Value rolled = client.call({{"op", "configure"}, {"session", session}, {"rollback", "learning"}});
  REQUIRE(rolled.find("error") == nullptr);
  CHECK(text(array(rolled, "changes")[0], "name") == "rollback");
  CHECK(s.greedy(0.5) == Approx(kept_action));
  CHECK(text(at(s.stats(), "evaluation"), "acting") == "learned");
  std::filesystem::remove_all(dir);
}

TEST_CASE("a new kept best reaches the periodic checkpoint, with no env step since the last one",
          "[integration][evaluation][durability]") {
  const auto dir = testing::fresh_state_dir("evaluation-periodic");
  const auto copy = testing::fresh_state_dir("evaluation-periodic-copy");
  auto options = testing::test_options(/*sync_learner=*/true, dir.string());
  options.checkpoint_every_seconds = 0.05;
  std::string session;
  {
    testing::TestServer server(options);
    RawClient client(server.endpoint(), zmq::socket_type::dealer);
    Stepper s{client, create_ddpg(client)};
    session = s.session;
    s.train(30);
    // Once the periodic pass has the trained session on disk, a round keeps a best, which
    // changes neither its env nor its gradient steps.
    const auto written = [&] {
      const Value stats = s.stats();
      const Value* checkpoint = stats.find("checkpoint");
      const Value* at_time = checkpoint != nullptr ? checkpoint->find("written_at") : nullptr;
      return at_time != nullptr && !at_time->is_null() ? at_time->number() : 0.0;
    };
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    const auto wait_a_little = [&] {
      REQUIRE(std::chrono::steady_clock::now() < deadline);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    };
    while (written() == 0.0) wait_a_little();
    const double before = written();
    REQUIRE(at(at(s.evaluation_episode(1, 4, 1.0), "evaluation"), "kept") == Value(true));
    // A pass that took its snapshot before the round ended may finish after it; the session
    // is saved only once a checkpoint holds everything it has.
    const auto unsaved = [&] { return at(at(s.stats(), "checkpoint"), "unsaved") == Value(true); };
    while (written() == before || unsaved()) wait_a_little();
    // What a kill -9 leaves: the state dir as the periodic pass wrote it.
    std::filesystem::copy(dir, copy, std::filesystem::copy_options::recursive);
  }
  options.state_dir = copy.string();
  testing::TestServer restarted(options);
  RawClient client(restarted.endpoint(), zmq::socket_type::dealer);
  const Value evaluation = at(Stepper{client, session}.stats(), "evaluation");
  CHECK(integer(evaluation, "rounds") == 1);
  CHECK(at(at(evaluation, "best"), "mean_return").number() == Approx(4.0));
  restarted.stop();  // no periodic checkpoint may write into the directory being removed
  std::filesystem::remove_all(dir);
  std::filesystem::remove_all(copy);
}

TEST_CASE("bad evaluation and rollback requests are refused, and the stream goes on", "[integration][evaluation]") {
  testing::TestServer server(/*sync_learner=*/true);
  RawClient client(server.endpoint(), zmq::socket_type::dealer);
  Stepper s{client, create_ddpg(client)};
  for (const Value& bad : {Value(0), Value(-1), Value(1001), Value("yes"), Value(1.5)}) {
    const Value refused = s.step("eval", 0.5, {{"reset", true}, {"evaluation", bad}});
    CHECK(error_code(refused) == "bad_field");
    CHECK_THAT(error_message(refused), Catch::Matchers::Contains("evaluation"));
  }
  CHECK(error_code(client.call({{"op", "configure"}, {"session", s.session}, {"rollback", "sideways"}})) == "bad_field");
  CHECK(error_code(client.call({{"op", "configure"}, {"session", s.session}, {"rollback", 1}})) == "bad_field");
  CHECK(error_code(client.call({{"op", "configure"}, {"session", s.session}, {"rollback", "off"}, {"settings", Map{}}})) ==
        "bad_field");
  CHECK(error_code(client.call({{"op", "export"}, {"session", s.session}, {"policy", "newest"}})) == "bad_field");
  CHECK(s.step("eval", 0.5, {{"reset", true}, {"evaluation", true}}).find("error") == nullptr);
  const Value end = s.step("eval", 0.5, {{"reward", 2.0}, {"truncated", true}});
  CHECK(at(at(end, "evaluation"), "kept") == Value(true));
}
