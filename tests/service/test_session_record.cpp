#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "service/session_book.h"
#include "service/session_record.h"

using namespace tcrl;
using service::SessionRecord;

namespace {

SessionRecord sample_record() {
  SessionRecord r;
  r.info = {"0123456789abcdef", "plant", {"tc-dqn", 3, agents::ActionSpace::discrete(2), {{"hidden", std::string("16")}}, 7},
            "owner-key"};
  r.effective_config = {{"hidden", "16"}, {"gamma", "0.99"}};
  r.env_steps = 40;
  r.episodes = 3;
  r.created_at = 1000.0;
  r.last_active_at = 1010.5;
  r.history = {{1.5, 10, 10, 1001.0, "a"}, {-2.0, 30, 40, 1010.0, "b"}};
  r.configured = {{1005.0, 20, "alice", {{"eps_end", "0.05", "0.01"}}}};
  return r;
}

}  // namespace

TEST_CASE("a session record reads back what it wrote, rebuilt from its effective config", "[checkpoint]") {
  const SessionRecord written = sample_record();
  const SessionRecord read = service::parse_record(service::record_json(written));
  CHECK(read.info.id == written.info.id);
  CHECK(read.info.name == "plant");
  CHECK(read.info.owner == "owner-key");
  CHECK(read.info.spec.algo == "tc-dqn");
  CHECK(read.info.spec.obs_dim == 3);
  CHECK(read.info.spec.action.n == 2);
  CHECK(read.info.spec.seed == 7);
  // The agent is rebuilt from every setting it had, not only those it was created with.
  CHECK(read.info.spec.settings.size() == 2);
  CHECK(std::get<std::string>(read.info.spec.settings.at("gamma")) == "0.99");
  CHECK(read.env_steps == 40);
  CHECK(read.episodes == 3);
  CHECK(read.created_at == 1000.0);
  CHECK(read.last_active_at == 1010.5);
  REQUIRE(read.history.size() == 2);
  CHECK(read.history[1].episode_return == -2.0);
  CHECK(read.history[1].actor == "b");
  REQUIRE(read.configured.size() == 1);
  CHECK(read.configured[0].client == "alice");
  CHECK(read.configured[0].changes.at(0).to == "0.01");
  CHECK(nlohmann::json::parse(service::record_json(written)).at("format") == service::kCheckpointFormat);
  CHECK_FALSE(read.smoothed_losses);  // none before the first gradient step
  SessionRecord trained = written;
  trained.smoothed_losses = std::pair{0.25, 0.125};
  CHECK(service::parse_record(service::record_json(trained)).smoothed_losses == trained.smoothed_losses);
  CHECK(read.counters.applied_actions.steps == 0);  // none applied: the key is not written
  CHECK_FALSE(nlohmann::json::parse(service::record_json(written)).contains("applied_actions"));
  trained.counters.applied_actions = {30, 12};
  const SessionRecord shadowed = service::parse_record(service::record_json(trained));
  CHECK(shadowed.counters.applied_actions.steps == 30);
  CHECK(shadowed.counters.applied_actions.agreed == 12);
}

TEST_CASE("a session record refuses impossible bookkeeping", "[checkpoint]") {
  auto edited = [](const std::function<void(nlohmann::json&)>& edit) {
    auto meta = nlohmann::json::parse(service::record_json(sample_record()));
    edit(meta);
    return meta.dump();
  };
  // An episode that ended after the session's last env step.
  CHECK_THROWS_WITH(service::parse_record(edited([](auto& m) { m["history"][1][2] = 41; })),
                    Catch::Matchers::Contains("impossible entry"));
  // More kept episodes than were counted.
  CHECK_THROWS_WITH(service::parse_record(edited([](auto& m) { m["episodes"] = 1; })),
                    Catch::Matchers::Contains("2 episodes of history for 1 episodes"));
  CHECK_THROWS_WITH(service::parse_record(edited([](auto& m) {
                      m["configured"] = nlohmann::json::array();
                      for (std::size_t i = 0; i <= service::kMaxKeptConfigChanges; ++i) {
                        m["configured"].push_back({1.0, 0, "", nlohmann::json::array()});
                      }
                    })),
                    Catch::Matchers::Contains("too many configure records"));
  CHECK_THROWS_WITH(service::parse_record(edited([](auto& m) { m["smoothed_losses"] = {-1.0, 0.0}; })),
                    Catch::Matchers::Contains("smoothed losses"));
  CHECK_THROWS_WITH(service::parse_record(edited([](auto& m) { m["applied_actions"] = {{"steps", 5}, {"agreed", 6}}; })),
                    Catch::Matchers::Contains("applied-action counts are impossible"));
  CHECK_THROWS_WITH(service::parse_record(edited([](auto& m) { m["applied_actions"] = {{"steps", 999}, {"agreed", 0}}; })),
                    Catch::Matchers::Contains("applied-action counts are impossible"));
  CHECK_THROWS(service::parse_record(edited([](auto& m) { m["env_steps"] = "forty"; })));
  CHECK_THROWS(service::parse_record(edited([](auto& m) { m.erase("effective_config"); })));
}

TEST_CASE("a format 2 to 4 record has returns only and no times", "[checkpoint]") {
  auto meta = nlohmann::json::parse(service::record_json(sample_record()));
  meta.erase("history");
  meta.erase("created_at");
  meta.erase("last_active_at");
  meta.erase("configured");
  meta.erase("owner");
  meta["returns"] = {4.0, 5.0};
  const SessionRecord read = service::parse_record(meta.dump());
  REQUIRE(read.history.size() == 2);
  CHECK(read.history[0].episode_return == 4.0);
  CHECK(read.history[0].env_steps == -1);
  CHECK(read.history[0].time == 0.0);
  CHECK(read.created_at == 0.0);
  CHECK(read.info.owner.empty());
  CHECK(read.configured.empty());
}

TEST_CASE("an mpc record written before model_order existed rebuilds the order-2 model it learned", "[checkpoint]") {
  SessionRecord old = sample_record();
  old.info.spec.algo = "mpc";
  old.effective_config = {{"horizon", "24"}};
  CHECK(std::get<std::string>(service::parse_record(service::record_json(old)).info.spec.settings.at("model_order")) == "2");
  SessionRecord current = old;
  current.effective_config.emplace_back("model_order", "3");
  CHECK(std::get<std::string>(service::parse_record(service::record_json(current)).info.spec.settings.at("model_order")) == "3");
  old.info.spec.algo = "tc-dqn";  // only mpc has the setting
  CHECK_FALSE(service::parse_record(service::record_json(old)).info.spec.settings.contains("model_order"));
}

TEST_CASE("the book keeps the last episodes and configure ops, counting every one", "[book]") {
  service::SessionBook book;
  CHECK_FALSE(book.episode_summary().last_return);
  for (std::size_t i = 0; i < service::kMaxKeptEpisodes + 5; ++i) {
    book.record_episode({static_cast<double>(i), 1, static_cast<std::int64_t>(i + 1), 0.0, "a"});
  }
  const service::EpisodeSummary summary = book.episode_summary();
  CHECK(summary.episodes == static_cast<std::int64_t>(service::kMaxKeptEpisodes + 5));
  CHECK(*summary.last_return == static_cast<double>(service::kMaxKeptEpisodes + 4));
  // The mean of the last 100: (n-100 .. n-1).
  CHECK(*summary.mean_return_100 == Approx(static_cast<double>(service::kMaxKeptEpisodes + 5) - 50.5));
  book.read_history([](std::int64_t episodes, const std::deque<service::EpisodeRecord>& kept) {
    CHECK(kept.size() == service::kMaxKeptEpisodes);
    CHECK(kept.front().episode_return == static_cast<double>(episodes) - static_cast<double>(kept.size()));
  });
  for (std::size_t i = 0; i < service::kMaxKeptConfigChanges + 1; ++i) {
    book.record_config_change({static_cast<double>(i), 0, "", {}});
  }
  const auto changes = book.config_changes();
  CHECK(changes.size() == service::kMaxKeptConfigChanges);
  CHECK(changes.front().time == 1.0);
}

TEST_CASE("the book fills a record and restores from one", "[book]") {
  service::SessionBook book;
  book.restore(sample_record());
  book.record_episode({7.0, 5, 45, 1020.0, "a"});
  SessionRecord out;
  book.fill(out);
  CHECK(out.episodes == 4);
  REQUIRE(out.history.size() == 3);
  CHECK(out.history.back().episode_return == 7.0);
  CHECK(out.configured.size() == 1);
  CHECK(out.created_at == 1000.0);
  CHECK(out.last_active_at == 1010.5);
  CHECK(out.counters.applied_actions.steps == 0);
  book.count_applied_action(true);
  book.count_applied_action(false);
  book.fill(out);
  CHECK(out.counters.applied_actions.steps == 2);
  CHECK(out.counters.applied_actions.agreed == 1);
  book.mark_active();
  CHECK(book.last_active_at() > 1010.5);
}

TEST_CASE("the book counts each actor stream's transitions, keeps them in the record and forgets the idlest",
          "[book]") {
  service::SessionBook book;
  CHECK_FALSE(book.stream_steps("plant"));
  for (int i = 0; i < 3; ++i) book.count_stream_step("plant");
  book.count_stream_step("other");
  CHECK(book.stream_steps("plant") == 3);
  SessionRecord record = sample_record();
  book.fill(record);
  CHECK(record.stream_steps == std::map<std::string, std::int64_t>{{"plant", 3}, {"other", 1}});
  const SessionRecord read = service::parse_record(service::record_json(record));
  CHECK(read.stream_steps == record.stream_steps);
  service::SessionBook restored;
  restored.restore(read);
  CHECK(restored.stream_steps("other") == 1);
  for (std::size_t i = 0; i < service::kMaxKeptStreamCounts; ++i) restored.count_stream_step("a" + std::to_string(i));
  CHECK_FALSE(restored.stream_steps("plant"));  // the two idlest went first
  CHECK_FALSE(restored.stream_steps("other"));
  CHECK(restored.stream_steps("a0") == 1);
  auto meta = nlohmann::json::parse(service::record_json(record));
  meta["stream_steps"]["plant"] = 1000;  // more than the session's env steps
  CHECK_THROWS_WITH(service::parse_record(meta.dump()), Catch::Matchers::Contains("stream counts are impossible"));
}

TEST_CASE("the book's checkpoint status keeps the last good checkpoint past a failure", "[book]") {
  service::SessionBook book;
  CHECK_FALSE(book.checkpoint_status().written_at);
  const auto t = std::chrono::system_clock::now();
  book.record_checkpoint(t, 10, 4, book.revision(), "/state/x.ckpt");
  book.record_checkpoint_failure("disk full");
  const service::CheckpointStatus status = book.checkpoint_status();
  CHECK(status.written_at == t);
  CHECK(status.env_steps == 10);
  CHECK(status.error == "disk full");
  CHECK(status.failed_at);
  book.record_checkpoint(t, 12, 5, book.revision(), "/state/x.ckpt");
  CHECK(book.checkpoint_status().error.empty());
}

TEST_CASE("the book's revision counts what a checkpoint keeps and env steps do not", "[book]") {
  service::SessionBook book;
  const std::uint64_t start = book.revision();
  book.count_evaluation_step();  // counted with the episode's end
  CHECK(book.revision() == start);
  book.count_evaluation_episode();
  book.record_evaluation_round(service::EvaluationRound{});
  book.count_abandoned_round();
  book.record_config_change(service::ConfigChange{});
  book.mark_changed();  // a new kept best
  CHECK(book.revision() == start + 5);
}

TEST_CASE("a session's counters go into a checkpoint's metadata and come back whole, each left out while zero",
          "[session_record]") {
  service::SessionCounters counters;
  nlohmann::json empty = nlohmann::json::object();
  service::write_counters(empty, counters);
  CHECK(empty.empty());
  counters.applied_actions = {7, 3};
  counters.guards = {2, 1, 4, 1};
  counters.evaluation = {2, 1, 6, 600, service::EvaluationRound{-12.5, 3, 400, 90, 1700000000.0, "plant"}};
  nlohmann::json meta = nlohmann::json::object();
  service::write_counters(meta, counters);
  CHECK(meta.size() == 3);
  const service::SessionCounters read = service::read_counters(meta, 1000);
  CHECK(read.applied_actions.steps == 7);
  CHECK(read.applied_actions.agreed == 3);
  CHECK(read.guards.fallback_steps == 4);
  CHECK(read.guards.fallbacks == 1);
  CHECK(read.evaluation.env_steps == 600);
  REQUIRE(read.evaluation.last);
  CHECK(read.evaluation.last->actor == "plant");
  CHECK(read.evaluation.last->mean_return == -12.5);
  // checked against the session's env steps, as anything read from a file
  CHECK_THROWS_WITH(service::read_counters(meta, 5), Catch::Contains("applied-action counts are impossible"));
}
