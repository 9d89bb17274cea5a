#include "service/session_book.h"

#include <algorithm>

namespace tcrl::service {

double unix_seconds(std::chrono::system_clock::time_point t) {
  return std::chrono::duration<double>(t.time_since_epoch()).count();
}

double unix_now() { return unix_seconds(std::chrono::system_clock::now()); }

void StepRates::sample(double unix_time, std::int64_t env_steps, std::int64_t gradient_steps) {
  samples_.push_back({unix_time, env_steps, gradient_steps});
  while (samples_.size() > 2 && samples_.back().time - samples_[1].time >= kWindowSeconds) samples_.pop_front();
}

double StepRates::per_second(std::int64_t Sample::*count) const {
  if (samples_.size() < 2 || samples_.back().time - samples_.front().time < 1.0) return 0.0;
  return static_cast<double>(samples_.back().*count - samples_.front().*count) /
         (samples_.back().time - samples_.front().time);
}

double StepRates::env_steps_per_second() const { return per_second(&Sample::env_steps); }

double StepRates::gradient_steps_per_second() const { return per_second(&Sample::gradient_steps); }

SessionBook::SessionBook() : created_at_(unix_now()), last_active_at_(created_at_.load()) {}

void SessionBook::record_episode(EpisodeRecord record) {
  std::lock_guard lock(mutex_);
  ++episodes_;
  history_.push_back(std::move(record));
  if (history_.size() > kMaxKeptEpisodes) history_.pop_front();
}

EpisodeSummary SessionBook::episode_summary() const {
  std::lock_guard lock(mutex_);
  EpisodeSummary summary;
  summary.episodes = episodes_;
  if (history_.empty()) return summary;
  summary.last_return = history_.back().episode_return;
  const std::size_t n = std::min<std::size_t>(100, history_.size());
  double sum = 0.0;
  for (auto it = history_.end() - static_cast<std::ptrdiff_t>(n); it != history_.end(); ++it) sum += it->episode_return;
  summary.mean_return_100 = sum / static_cast<double>(n);
  return summary;
}

void SessionBook::read_history(
    const std::function<void(std::int64_t episodes, const std::deque<EpisodeRecord>& kept)>& read) const {
  std::lock_guard lock(mutex_);
  read(episodes_, history_);
}

void SessionBook::record_config_change(ConfigChange change) {
  std::lock_guard lock(mutex_);
  ++revision_;
  config_changes_.push_back(std::move(change));
  if (config_changes_.size() > kMaxKeptConfigChanges) config_changes_.pop_front();
}

std::vector<ConfigChange> SessionBook::config_changes() const {
  std::lock_guard lock(mutex_);
  return {config_changes_.begin(), config_changes_.end()};
}

void SessionBook::sample_rates(double unix_time, std::int64_t env_steps, std::int64_t gradient_steps) {
  std::lock_guard lock(mutex_);
  rates_.sample(unix_time, env_steps, gradient_steps);
}

double SessionBook::env_steps_per_second() const {
  std::lock_guard lock(mutex_);
  return rates_.env_steps_per_second();
}

double SessionBook::gradient_steps_per_second() const {
  std::lock_guard lock(mutex_);
  return rates_.gradient_steps_per_second();
}

void SessionBook::record_checkpoint(std::chrono::system_clock::time_point written_at, std::int64_t env_steps,
                                    std::int64_t gradient_steps, std::uint64_t revision, const std::string& path) {
  std::lock_guard lock(mutex_);
  checkpoint_ = {written_at, env_steps, gradient_steps, revision, path, {}, {}};
}

std::uint64_t SessionBook::revision() const {
  std::lock_guard lock(mutex_);
  return revision_;
}

void SessionBook::mark_changed() {
  std::lock_guard lock(mutex_);
  ++revision_;
}

void SessionBook::record_checkpoint_failure(const std::string& error) {
  std::lock_guard lock(mutex_);
  checkpoint_.error = error;
  checkpoint_.failed_at = std::chrono::system_clock::now();
}

CheckpointStatus SessionBook::checkpoint_status() const {
  std::lock_guard lock(mutex_);
  return checkpoint_;
}

void SessionBook::count_applied_action(bool agreed) {
  std::lock_guard lock(mutex_);
  ++counters_.applied_actions.steps;
  if (agreed) ++counters_.applied_actions.agreed;
}

SessionCounters SessionBook::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

void SessionBook::count_guard(const GuardDecision& d) {
  std::lock_guard lock(mutex_);
  GuardCounts& g = counters_.guards;
  if (d.clipped) ++g.clipped;
  if (d.held || d.limited) ++g.held;
  if (d.fallback) ++g.fallback_steps;
  if (d.entered_fallback) ++g.fallbacks;
}

void SessionBook::count_stream_step(const std::string& actor) {
  std::lock_guard lock(mutex_);
  StreamCount& count = stream_steps_[actor];
  ++count.steps;
  count.last = ++stream_counts_;
  if (stream_steps_.size() > kMaxKeptStreamCounts) {
    auto oldest = stream_steps_.begin();
    for (auto it = stream_steps_.begin(); it != stream_steps_.end(); ++it) {
      if (it->second.last < oldest->second.last) oldest = it;
    }
    stream_steps_.erase(oldest);
  }
}

void SessionBook::count_source_row(const std::string& name, const std::string& import_id) {
  std::lock_guard lock(mutex_);
  ImportSource& source = import_sources_[name];
  ++source.rows;
  source.import_id = import_id;
  source.last_at = unix_now();
}

void SessionBook::verify_source(const std::string& name, std::int64_t rows, const std::string& digest) {
  std::lock_guard lock(mutex_);
  ImportSource& source = import_sources_[name];
  source.verified_rows = rows;
  source.digest = digest;
  source.last_at = unix_now();
}

std::optional<ImportSource> SessionBook::import_source(const std::string& name) const {
  std::lock_guard lock(mutex_);
  const auto it = import_sources_.find(name);
  if (it == import_sources_.end()) return std::nullopt;
  return it->second;
}

std::map<std::string, ImportSource> SessionBook::import_sources() const {
  std::lock_guard lock(mutex_);
  return import_sources_;
}

std::optional<std::int64_t> SessionBook::stream_steps(const std::string& actor) const {
  std::lock_guard lock(mutex_);
  const auto it = stream_steps_.find(actor);
  if (it == stream_steps_.end()) return std::nullopt;
  return it->second.steps;
}

void SessionBook::count_evaluation_step() {
  std::lock_guard lock(mutex_);
  ++counters_.evaluation.env_steps;
}

void SessionBook::count_evaluation_episode() {
  std::lock_guard lock(mutex_);
  ++revision_;
  ++counters_.evaluation.episodes;
}

void SessionBook::record_evaluation_round(EvaluationRound round) {
  std::lock_guard lock(mutex_);
  ++revision_;
  ++counters_.evaluation.rounds;
  counters_.evaluation.last = std::move(round);
}

void SessionBook::count_abandoned_round() {
  std::lock_guard lock(mutex_);
  ++revision_;
  ++counters_.evaluation.abandoned_rounds;
}

void SessionBook::fill(SessionRecord& record) const {
  std::lock_guard lock(mutex_);
  record.episodes = episodes_;
  record.counters = counters_;
  record.stream_steps.clear();
  for (const auto& [actor, count] : stream_steps_) record.stream_steps[actor] = count.steps;
  record.import_sources = import_sources_;
  record.history = history_;
  record.configured = config_changes_;
  record.created_at = created_at_.load();
  record.last_active_at = last_active_at_.load();
}

void SessionBook::restore(const SessionRecord& record) {
  std::lock_guard lock(mutex_);
  episodes_ = record.episodes;
  history_ = record.history;
  config_changes_ = record.configured;
  counters_ = record.counters;
  stream_steps_.clear();
  stream_counts_ = 0;
  for (const auto& [actor, steps] : record.stream_steps) stream_steps_[actor] = {steps, ++stream_counts_};
  import_sources_ = record.import_sources;
  created_at_ = record.created_at;
  last_active_at_ = record.last_active_at;
}

}  // namespace tcrl::service
