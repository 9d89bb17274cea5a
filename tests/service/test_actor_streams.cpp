// Actor streams on their own, with a stand-in for the session: forming transitions and
// episode returns, retries answered once, out-of-order steps refused, and idle expiry on
// explicit times.
#include <catch2/catch.hpp>

#include "proto/error.h"
#include "service/actor_streams.h"

using namespace tcrl;
using service::ActorStreams;
using service::Clock;
using service::StepRequest;

namespace {

// A stand-in for the session: carries out what the streams say a step did, as
// Session::step does, recording it; acts 0, 1, 2, ... in turn.
struct RecordingSession {
  service::StepOutcome step(ActorStreams& streams, StepRequest request, Clock::time_point now) {
    const service::StreamStep advanced = streams.advance(request, now);
    REQUIRE(advanced.actor_state != nullptr);
    if (advanced.starts_episode) {
      CHECK_FALSE(advanced.transition);
      ++episodes_begun;
    } else {
      REQUIRE(advanced.transition);
      transitions.push_back(*advanced.transition);
      if (advanced.episode_end) ends.push_back(*advanced.episode_end);
    }
    std::optional<agents::Action> action;
    if (advanced.needs_action()) {
      action = agents::Action{};
      action->discrete = actions++;
    }
    return streams.finish(std::move(request), advanced, std::move(action));
  }

  int episodes_begun = 0;
  int actions = 0;
  std::vector<agents::RawTransition> transitions;
  std::vector<service::EpisodeEnd> ends;
};

StepRequest step(const std::string& actor, double obs, std::optional<double> reward = std::nullopt) {
  StepRequest s;
  s.actor = actor;
  s.obs = {obs};
  s.reward = reward;
  return s;
}

}  // namespace

TEST_CASE("a stream forms one transition per step and ends its episode with the summed return", "[streams]") {
  RecordingSession session;
  ActorStreams streams;
  const Clock::time_point t0 = Clock::now();

  const ActorStreams::Plan first = streams.plan(step("a", 0.0), t0);
  CHECK(first.new_stream);
  CHECK(first.starts_episode);
  CHECK(session.step(streams, step("a", 0.0), t0).action->discrete == 0);
  CHECK(session.episodes_begun == 1);
  CHECK(session.transitions.empty());  // starting an episode learns nothing

  CHECK_FALSE(streams.plan(step("a", 0.1, 1.5), t0).starts_episode);
  CHECK(session.step(streams, step("a", 0.1, 1.5), t0).action->discrete == 1);
  StepRequest last = step("a", 0.2, 2.0);
  last.terminated = true;
  const service::StepOutcome ended = session.step(streams, last, t0);
  CHECK_FALSE(ended.action.has_value());
  CHECK(session.actions == 2);  // no action once the episode ended
  REQUIRE(ended.episode_return.has_value());
  CHECK(*ended.episode_return == 3.5);
  CHECK(ended.episode_length == 2);
  // Each transition joins the previous step's observation and action to this step's reward.
  REQUIRE(session.transitions.size() == 2);
  CHECK(session.transitions[0].obs == std::vector<double>{0.0});
  CHECK(session.transitions[0].action.discrete == 0);
  CHECK(session.transitions[0].reward == 1.5);
  CHECK(session.transitions[0].next_obs == std::vector<double>{0.1});
  CHECK_FALSE(session.transitions[0].terminated);
  CHECK(session.transitions[1].action.discrete == 1);
  CHECK(session.transitions[1].terminated);
  REQUIRE(session.ends.size() == 1);  // recorded with the transition that ends it
  CHECK(session.ends[0].episode_return == 3.5);
  CHECK(session.ends[0].length == 2);
  CHECK(session.ends[0].actor == "a");
  // After the end, the next step starts an episode: no reward is owed.
  CHECK(streams.plan(step("a", 0.0), t0).starts_episode);
}

TEST_CASE("a retry of a numbered step is answered again and not learned twice", "[streams]") {
  RecordingSession session;
  ActorStreams streams;
  const Clock::time_point t0 = Clock::now();
  StepRequest start = step("a", 0.0);
  start.seq = 1;
  session.step(streams, start, t0);
  StepRequest next = step("a", 0.5, 1.0);
  next.seq = 2;
  const service::StepOutcome answered = session.step(streams, next, t0);
  REQUIRE(session.transitions.size() == 1);

  const ActorStreams::Plan retry = streams.plan(next, t0);
  REQUIRE(retry.repeated != nullptr);
  CHECK(retry.repeated->action->discrete == answered.action->discrete);
  CHECK(session.transitions.size() == 1);

  // The same seq with another observation is no retry: it is out of order.
  StepRequest other = step("a", 0.7, 1.0);
  other.seq = 2;
  CHECK_THROWS_AS(streams.plan(other, t0), proto::ProtocolError);
  other.seq = 1;
  CHECK_THROWS_AS(streams.plan(other, t0), proto::ProtocolError);
  // A step that owes a reward and carries none is refused.
  CHECK_THROWS_AS(streams.plan(step("a", 0.7), t0), proto::ProtocolError);
}

TEST_CASE("streams idle for longer than the limit expire and active ones stay", "[streams]") {
  RecordingSession session;
  ActorStreams streams;
  const Clock::time_point t0 = Clock::now();
  session.step(streams, step("old", 0.0), t0);
  session.step(streams, step("busy", 0.0), t0);
  session.step(streams, step("busy", 0.1, 0.0), t0 + std::chrono::seconds(50));
  REQUIRE(streams.size() == 2);

  CHECK(streams.expire_idle(std::chrono::seconds(60), t0 + std::chrono::seconds(60)).empty());
  const auto expired = streams.expire_idle(std::chrono::seconds(60), t0 + std::chrono::seconds(61));
  CHECK(expired == std::vector<std::string>{"old"});
  CHECK(streams.size() == 1);
  CHECK_FALSE(streams.plan(step("busy", 0.2, 0.0), t0).new_stream);
  CHECK(streams.plan(step("old", 0.2), t0).new_stream);

  CHECK(streams.end("busy"));
  CHECK_FALSE(streams.end("busy"));
  CHECK(streams.size() == 0);
}

TEST_CASE("a stream's transitions carry its index: from 1 in the order streams began, never reused", "[streams]") {
  RecordingSession session;
  ActorStreams streams;
  const Clock::time_point t0 = Clock::now();
  for (const char* actor : {"a", "b"}) session.step(streams, step(actor, 0.0), t0);
  for (int t = 1; t <= 2; ++t) {
    for (const char* actor : {"b", "a"}) session.step(streams, step(actor, 0.1 * t, 1.0), t0);
  }
  REQUIRE(session.transitions.size() == 4);
  std::vector<std::uint32_t> indices;
  for (const auto& transition : session.transitions) indices.push_back(transition.stream);
  CHECK(indices == std::vector<std::uint32_t>{2, 1, 2, 1});

  CHECK(streams.end("a"));  // a stream that comes back after it ended is a new one
  session.step(streams, step("a", 0.0), t0);
  session.step(streams, step("a", 0.1, 1.0), t0);
  CHECK(session.transitions.back().stream == 3);
}

TEST_CASE("a stream belongs to its connection: another may retry or continue it, or take it over with a reset",
          "[streams]") {
  RecordingSession session;
  ActorStreams streams;
  const Clock::time_point t0 = Clock::now();
  auto numbered = [](const std::string& connection, double obs, std::optional<double> reward, std::int64_t seq,
                     bool reset = false) {
    StepRequest s = step("plant", obs, reward);
    s.connection = connection;
    s.seq = seq;
    s.reset = reset;
    return s;
  };
  session.step(streams, numbered("A", 0.0, std::nullopt, 0, true), t0);
  session.step(streams, numbered("A", 0.1, 1.0, 1), t0);

  // A client that reconnected (a new connection) retries its last step, or sends the next.
  CHECK(streams.plan(numbered("A2", 0.1, 1.0, 1), t0).repeated != nullptr);
  const ActorStreams::Plan next = streams.plan(numbered("A2", 0.2, 1.0, 2), t0);
  CHECK_FALSE(next.takes_over);
  session.step(streams, numbered("A2", 0.2, 1.0, 2), t0);
  CHECK(session.transitions.size() == 2);

  // A second process with the same actor name: any step but a reset is refused, naming the clash.
  CHECK_THROWS_WITH(streams.plan(numbered("B", 5.0, 1.0, 7), t0), Catch::Contains("another connection") &&
                                                                       Catch::Contains("--actor NAME"));
  const ActorStreams::Plan reset = streams.plan(numbered("B", 5.0, std::nullopt, 0, true), t0);
  CHECK(reset.takes_over);
  const auto taken = session.step(streams, numbered("B", 5.0, std::nullopt, 0, true), t0 + std::chrono::seconds(3));
  CHECK_THAT(taken.actor_warning, Catch::Contains("was stepped by another connection"));
  CHECK(session.transitions.size() == 2);  // nothing spliced: B's episode starts afresh

  // The first process, back with its next step, is told that someone else has the stream.
  CHECK_THROWS_WITH(streams.plan(numbered("A2", 0.3, 1.0, 3), t0 + std::chrono::seconds(10)),
                    Catch::Contains("started an episode on it 7 s ago"));
  // And B goes on as the stream's owner, without warnings.
  const auto on = session.step(streams, numbered("B", 5.1, 1.0, 1), t0 + std::chrono::seconds(4));
  CHECK(on.actor_warning.empty());
  REQUIRE(session.transitions.size() == 3);
  CHECK(session.transitions.back().obs == std::vector<double>{5.0});
}

TEST_CASE("an applied action replaces the proposal in the transition and is refused on an episode's first step",
          "[streams]") {
  RecordingSession session;
  ActorStreams streams;
  const Clock::time_point t0 = Clock::now();
  agents::Action incumbent;
  incumbent.discrete = 7;

  StepRequest first = step("a", 0.0);
  first.applied_action = incumbent;
  CHECK_THROWS_AS(streams.plan(first, t0), proto::ProtocolError);  // nothing was applied before a first step
  session.step(streams, step("a", 0.0), t0);  // proposes 0

  StepRequest shadowed = step("a", 0.1, 1.0);
  shadowed.applied_action = incumbent;
  streams.plan(shadowed, t0);
  const service::StreamStep advanced = streams.advance(shadowed, t0);
  REQUIRE(advanced.transition);
  CHECK(advanced.transition->action.discrete == 7);  // learned with what the plant received
  REQUIRE(advanced.proposed);
  CHECK(advanced.proposed->discrete == 0);  // and what the session had proposed, to compare
  agents::Action next;
  next.discrete = 1;
  streams.finish(shadowed, advanced, next);

  const service::StreamStep own = streams.advance(step("a", 0.2, 1.0), t0);  // no applied action: its own
  CHECK(own.transition->action.discrete == 1);
  CHECK_FALSE(own.proposed);
}
