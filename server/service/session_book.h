// A session's bookkeeping: its finished episodes, step rates, configure log, checkpoint
// status and times. Nothing here touches the agent. One lock, taken last: a caller may
// hold the session's learning locks (service/session_learning.h) while it calls in, never
// the other way round. Any thread.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "service/session_record.h"

namespace tcrl::service {

// Env and gradient steps per second over the last minute, from samples taken about once a
// second.
class StepRates {
 public:
  void sample(double unix_time, std::int64_t env_steps, std::int64_t gradient_steps);
  // Zero until two samples a second or more apart.
  double env_steps_per_second() const;
  double gradient_steps_per_second() const;

 private:
  struct Sample {
    double time;
    std::int64_t env_steps;
    std::int64_t gradient_steps;
  };
  double per_second(std::int64_t Sample::*count) const;

  static constexpr double kWindowSeconds = 60.0;
  std::deque<Sample> samples_;
};

// What the session's checkpoint writes did, for stats and the periodic checkpoints.
struct CheckpointStatus {
  std::optional<std::chrono::system_clock::time_point> written_at;  // the last good checkpoint
  std::int64_t env_steps = -1;  // what it held
  std::int64_t gradient_steps = -1;
  std::uint64_t revision = 0;  // the book's revision() it holds
  std::string path;
  std::string error;  // the last attempt's, when it failed; cleared by a good one
  std::optional<std::chrono::system_clock::time_point> failed_at;
};

// The episode bookkeeping in brief.
struct EpisodeSummary {
  std::int64_t episodes = 0;
  std::optional<double> last_return;
  std::optional<double> mean_return_100;  // of the last 100 (or fewer) kept returns
};

// Unix seconds of t, and of now: how the bookkeeping, stats and checkpoints tell time.
double unix_seconds(std::chrono::system_clock::time_point t);
double unix_now();

class SessionBook {
 public:
  SessionBook();

  void record_episode(EpisodeRecord record);
  EpisodeSummary episode_summary() const;
  // Calls read with the episodes counted and the kept ones (the last kMaxKeptEpisodes,
  // oldest first: the first is episode `episodes - kept.size()`), which hold still meanwhile.
  void read_history(const std::function<void(std::int64_t episodes, const std::deque<EpisodeRecord>& kept)>& read) const;

  // A transition learned with the plant's applied action; agreed: the session had proposed it.
  void count_applied_action(bool agreed);
  // A transition from an actor stream (kept for kMaxKeptStreamCounts streams), and how many
  // the session holds from one: none for a stream it never learned from.
  void count_stream_step(const std::string& actor);
  std::optional<std::int64_t> stream_steps(const std::string& actor) const;

  // Imports (observe with a source): a row of source name learned, sent by import run
  // import_id; a batch ended at rows with the importer's digest; what the session holds
  // of one source (none it never learned from), and of all.
  void count_source_row(const std::string& name, const std::string& import_id);
  void verify_source(const std::string& name, std::int64_t rows, const std::string& digest);
  std::optional<ImportSource> import_source(const std::string& name) const;
  std::map<std::string, ImportSource> import_sources() const;

  // What the guard rails did on a step.
  void count_guard(const GuardDecision& decision);

  // Evaluation episodes (Session::step): a step of one, an episode's end, a round ended, a
  // round abandoned.
  void count_evaluation_step();
  void count_evaluation_episode();
  void record_evaluation_round(EvaluationRound round);
  void count_abandoned_round();
  // The applied actions, guard and evaluation counts, read together.
  SessionCounters counters() const;

  void record_config_change(ConfigChange change);
  std::vector<ConfigChange> config_changes() const;

  void sample_rates(double unix_time, std::int64_t env_steps, std::int64_t gradient_steps);
  double env_steps_per_second() const;
  double gradient_steps_per_second() const;

  void record_checkpoint(std::chrono::system_clock::time_point written_at, std::int64_t env_steps,
                         std::int64_t gradient_steps, std::uint64_t revision, const std::string& path);
  // Counts every change a checkpoint keeps that env and gradient steps do not count: a
  // configure, an evaluation's episode or round, a new kept best (mark_changed), so the
  // periodic checkpoint pass sees it.
  std::uint64_t revision() const;
  void mark_changed();
  void record_checkpoint_failure(const std::string& error);
  CheckpointStatus checkpoint_status() const;

  // Unix seconds the session was created (kept in checkpoints), and last fed or asked for
  // actions; 0 when not known (restored from a format before 5).
  double created_at() const { return created_at_.load(); }
  double last_active_at() const { return last_active_at_.load(); }
  void mark_active() { last_active_at_ = unix_now(); }

  // The record's bookkeeping half: episodes, history, configure log, counters and times.
  void fill(SessionRecord& record) const;
  void restore(const SessionRecord& record);

 private:
  mutable std::mutex mutex_;
  std::int64_t episodes_ = 0;
  std::deque<EpisodeRecord> history_;
  std::deque<ConfigChange> config_changes_;
  SessionCounters counters_;
  struct StreamCount {
    std::int64_t steps = 0;
    std::uint64_t last = 0;  // when it last counted, in counts: the oldest is forgotten first
  };
  std::map<std::string, StreamCount> stream_steps_;
  std::map<std::string, ImportSource> import_sources_;
  std::uint64_t stream_counts_ = 0;
  StepRates rates_;
  CheckpointStatus checkpoint_;
  std::uint64_t revision_ = 0;
  std::atomic<double> created_at_;
  std::atomic<double> last_active_at_;
};

}  // namespace tcrl::service
