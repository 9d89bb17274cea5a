#include "service/session.h"

#include <cmath>

#include <spdlog/spdlog.h>

#include "agents/live_settings.h"
#include "proto/error.h"
#include "proto/fields.h"
#include "proto/utf8.h"

namespace tcrl::service {
namespace {

EffectiveConfig effective_fields(const std::string& algo, const agents::Settings& settings) {
  EffectiveConfig fields;
  for (const auto& f : agents::describe_config(algo, settings)) fields.emplace_back(f.name, f.value);
  return fields;
}

// The effective config with changes on top (learning, the session's switch, is not a field).
agents::Settings merged_settings(const EffectiveConfig& effective, const agents::Settings& changes) {
  agents::Settings settings;
  for (const auto& [name, value] : effective) settings[name] = value;
  for (const auto& [name, value] : changes) {
    if (name != "learning") settings[name] = value;
  }
  return settings;
}

// Whether the session's proposal agreed with the action the plant received: the same
// discrete choice, and each continuous value within 5 % of its dimension's range.
bool agrees(const agents::Action& proposed, const agents::Action& applied, const agents::ActionSpace& space) {
  constexpr double kAgreement = 0.05;
  if (proposed.discrete != applied.discrete || proposed.continuous.size() != applied.continuous.size()) return false;
  for (std::size_t j = 0; j < applied.continuous.size(); ++j) {
    const double range = static_cast<double>(space.high[j]) - static_cast<double>(space.low[j]);
    if (std::abs(static_cast<double>(proposed.continuous[j]) - static_cast<double>(applied.continuous[j])) >
        kAgreement * range) {
      return false;
    }
  }
  return true;
}

std::string value_of(const EffectiveConfig& fields, const std::string& name) {
  for (const auto& [n, value] : fields) {
    if (n == name) return value;
  }
  return {};
}

}  // namespace

Session::Session(SessionInfo info, LearnMode mode)
    : info_(std::move(info)),
      effective_config_(effective_fields(info_.spec.algo, info_.spec.settings)),
      memory_bytes_(agents::estimated_memory_bytes(info_.spec)),
      learning_(info_.spec, mode, info_.id, book_) {
  learning_.read_policy([&](const agents::Policy& policy) {
    policy_copy_bytes_ = static_cast<std::size_t>(policy.copy_bytes());
    forecast_shape_ = policy.forecast_shape();
  });
}

void Session::check_reward(double raw, const std::string& field) const {
  const double scaled = learning_.input_scaler().scale_reward(raw);
  if (!std::isfinite(scaled) || std::abs(scaled) > proto::kMaxMagnitude) {
    throw proto::ProtocolError(proto::code::kBadField,
                               field + " = " + std::to_string(raw) + " times reward_scale is outside ±1e6, the learning "
                               "core's range: set reward_scale so typical rewards are within about ±10");
  }
}

std::size_t Session::actor_stream_bytes() const {
  const std::size_t obs = static_cast<std::size_t>(info_.spec.obs_dim) * sizeof(double);
  const std::size_t action = info_.spec.action.low.size();
  // prev_obs and last_obs; prev_action, its OU state and the kept outcome's action; the
  // map node, the name (at most 128 bytes) and the rest of ActorStream.
  return 2 * obs + 3 * action * sizeof(float) + sizeof(ActorStream) + 512;
}

std::size_t Session::act_row_noise_bytes() const {
  // A DDPG head's OU process; a policy of another kind keeps less.
  return info_.spec.action.low.size() * sizeof(float) + sizeof(agents::ActorSlot) + sizeof(agents::OuNoise);
}

std::size_t Session::memory_bytes() const {
  const std::size_t policy_copies = streams_.policies_held() + (kept_best_held_.load() ? 1 : 0);
  return memory_bytes_ + streams_.size() * actor_stream_bytes() + act_row_noise_count_.load() * act_row_noise_bytes() +
         policy_copies * policy_copy_bytes_;
}

StepOutcome Session::step(StepRequest step, Clock::time_point now) {
  StartedStep started = begin_step(std::move(step), now);
  std::optional<agents::Action> action;
  if (started.advanced.needs_action()) action = step_action(started);
  return finish_step(std::move(started), std::move(action), now);
}

Session::StartedStep Session::begin_step(StepRequest step, Clock::time_point now) {
  StartedStep started{.advanced = streams_.advance(step, now), .verdict = {}, .step = {}};
  StreamStep& advanced = started.advanced;
  if (advanced.round_abandoned) book_.count_abandoned_round();
  if (advanced.evaluation) {
    evaluate_step(step, advanced, started.verdict);
  } else if (advanced.starts_episode) {
    learning_.begin_episode(step.obs, *advanced.actor_state);
  } else {
    learn(*advanced.transition, advanced.episode_end, step.actor);
    if (advanced.proposed) {
      book_.count_applied_action(agrees(*advanced.proposed, advanced.transition->action, info_.spec.action));
    }
  }
  started.step = std::move(step);
  return started;
}

agents::Action Session::step_action(StartedStep& started) {
  const StepRequest& step = started.step;
  // An evaluation episode acts greedily with its round's policy, frozen when the round began.
  const agents::ActContext context{.obs = step.obs,
                                    .ahead = step.forecast,
                                    .explore = step.explore,
                                    .incumbent = step.incumbent_action ? &*step.incumbent_action : nullptr,
                                    .steps_left = step.steps_left};
  if (StreamEvaluation* evaluation = started.advanced.evaluation) {
    agents::ActContext greedy = context;
    greedy.explore = false;
    return evaluation->policy->policy().act(greedy, *started.advanced.actor_state);
  }
  return learning_.act(context, *started.advanced.actor_state);
}

StepOutcome Session::finish_step(StartedStep started, std::optional<agents::Action> action, Clock::time_point now) {
  StepRequest& step = started.step;
  StepOutcome& verdict = started.verdict;
  if (action) {
    const GuardConfig limits = guards();
    if (!limits.empty()) {
      GuardDecision decision = guard(limits, *started.advanced.guard, step.obs, std::move(*action));
      book_.count_guard(decision);
      if (decision.entered_fallback) log_fallback(step.actor, decision.why, now);
      verdict.fallback = decision.fallback;
      verdict.guarded = decision.clipped || decision.held || decision.limited;
      action = std::move(decision.action);
    }
  }
  return streams_.finish(std::move(step), started.advanced, std::move(action), verdict);
}

bool Session::plans() const { return info_.spec.algo == "mpc"; }

void Session::evaluate_step(const StepRequest& step, StreamStep& advanced, StepOutcome& verdict) {
  StreamEvaluation& evaluation = *advanced.evaluation;
  if (advanced.round_starts) {
    evaluation.policy = streams_.hold(learning_.freeze_policy());
    evaluation.round.env_steps = learning_.env_steps();
    evaluation.round.gradient_steps = learning_.published_stats().agent.gradient_steps;
    evaluation.round.actor = step.actor;
  }
  if (advanced.starts_episode) return;
  book_.count_evaluation_step();
  if (!advanced.episode_end) return;
  book_.count_evaluation_episode();
  EvaluationOutcome outcome{evaluation.done, evaluation.episodes, std::nullopt, false};
  if (advanced.round_ends) {
    EvaluationRound round = evaluation.round;
    round.mean_return = evaluation.return_sum / evaluation.episodes;
    round.episodes = evaluation.episodes;
    round.time = unix_now();
    outcome.mean_return = round.mean_return;
    book_.record_evaluation_round(round);
    outcome.kept = learning_.offer_best(evaluation.policy.release(), round);
    if (outcome.kept) book_.mark_changed();  // after it is kept: a checkpoint that counts it holds it
    if (outcome.kept) {
      kept_best_held_ = true;
      spdlog::info("session {}: best policy kept: evaluation mean {:.6g} over {} episode{} (the policy of env step {})",
                   info_.id, round.mean_return, round.episodes, round.episodes == 1 ? "" : "s", round.env_steps);
    }
  }
  verdict.evaluation = outcome;
}

void Session::log_fallback(const std::string& actor, const std::string& why, Clock::time_point now) {
  constexpr auto kLogEvery = std::chrono::seconds(10);
  if (now - last_guard_log_ < kLogEvery) {
    ++unlogged_fallbacks_;
    return;
  }
  spdlog::warn("session {}: actor \"{}\": {}: the plant's own controller takes over (fallback){}", info_.id,
               proto::clip(actor, 128), why,
               unlogged_fallbacks_ > 0 ? " (" + std::to_string(unlogged_fallbacks_) + " more fallbacks since the last line)" : "");
  last_guard_log_ = now;
  unlogged_fallbacks_ = 0;
}

GuardConfig Session::guards() const {
  std::lock_guard lock(config_mutex_);
  return guards_;
}

void Session::set_guards(GuardConfig guards) {
  std::lock_guard lock(config_mutex_);
  guards_ = std::move(guards);
}

ConfigChange Session::configure_guards(GuardConfig guards, const std::string& client_name) {
  const std::string before = guards_json(this->guards()).dump(), after = guards_json(guards).dump();
  set_guards(std::move(guards));
  ConfigChange change{unix_now(), learning_.env_steps(), client_name, {{"guards", before, after}}};
  book_.record_config_change(change);
  spdlog::info("session {} guard rails set at {} env steps{}: {} -> {}", info_.id, change.env_steps,
               client_name.empty() ? "" : " by " + client_name, before, after);
  return change;
}

void Session::check_rollback(const std::string& to) const {
  if (to != "acting" && to != "learning" && to != "off") {
    throw agents::ConfigError("rollback", "rollback is \"acting\" (act with the kept best policy, learning goes on from "
                                          "the current nets), \"learning\" (the learner takes the kept best's nets) or "
                                          "\"off\" (act with what is learned), not \"" + proto::clip(to, 64) + "\"");
  }
  if (to != "off" && !learning_.kept_best().round) {
    throw agents::ConfigError("rollback", "no best policy is kept yet: it is kept from evaluation episodes (a step's "
                                          "evaluation field; the clients' --keep-best)");
  }
}

ConfigChange Session::rollback(const std::string& to, const std::string& client_name) {
  check_rollback(to);
  const KeptBest before = learning_.kept_best();
  const std::string from = before.acting ? "acting" : "off";
  if (to == "learning") {
    SessionLearning::Pause pause(learning_);
    pause.restore_best();
    pause.publish();
  } else {
    learning_.act_with_best(to == "acting");
  }
  std::string detail = to;
  if (before.round && to != "off") {
    detail += " (the policy of env step " + std::to_string(before.round->env_steps) + ", evaluation mean " +
              std::to_string(before.round->mean_return) + ")";
  }
  ConfigChange change{unix_now(), learning_.env_steps(), client_name, {{"rollback", from, detail}}};
  book_.record_config_change(change);
  spdlog::info("session {} rollback at {} env steps{}: {} -> {}", info_.id, change.env_steps,
               client_name.empty() ? "" : " by " + client_name, from, detail);
  return change;
}

void Session::check_train_offline() const {
  const PublishedStats stats = learning_.published_stats();
  if (!stats.agent.learning) {
    throw agents::ConfigError("gradient_steps", "learning is off: switch it on (configure learning=true) first");
  }
  if (learning_.env_steps() == 0) {
    throw agents::ConfigError("gradient_steps", "the session has no transitions to learn from: send the plant's "
                                                "history first (observe; tcrl import)");
  }
  if (stats.agent.replay_size == 0 && held_transitions() > 0) {
    throw agents::ConfigError("gradient_steps", "the session's " + std::to_string(held_transitions()) +
                                                    " transitions wait for the input warm-up, which ends after " +
                                                    std::to_string(input_scaler().warmup_steps()) +
                                                    " env steps (learning_starts): send more history first");
  }
}

ConfigChange Session::train_offline(std::int64_t steps, const std::string& client_name) {
  std::int64_t owed = 0;
  {
    // Checked again here, on the agent itself: check_train_offline() reads what only the
    // network thread may, and the writer may run this later.
    SessionLearning::Pause pause(learning_);
    owed = learning_.owe_offline_steps(pause, steps);
    pause.publish();
  }
  ConfigChange change{unix_now(), learning_.env_steps(), client_name,
                      {{"train_offline", "0", std::to_string(steps) + " gradient steps (owed now: " +
                                                  std::to_string(owed) + ")"}}};
  book_.record_config_change(change);
  spdlog::info("session {}: {} offline gradient steps asked at {} env steps{}", info_.id, steps, change.env_steps,
               client_name.empty() ? "" : " by " + client_name);
  return change;
}

std::vector<agents::Action> Session::act_batch(const std::vector<double>& rows, std::size_t n_rows,
                                               bool explore, bool restart_noise, std::span<const double> forecast,
                                               std::int64_t steps_left, const agents::Action* incumbent) {
  if (restart_noise) act_row_noise_.clear();
  if (act_row_noise_.size() < n_rows) act_row_noise_.resize(n_rows);  // new rows' noise starts at rest
  act_row_noise_count_ = act_row_noise_.size();
  if (!forecast.empty() || steps_left > 0 || incumbent != nullptr) {
    if (n_rows != 1) throw std::invalid_argument("a forecast, steps_left or an incumbent action goes with one observation");
    return {learning_.act({.obs = rows, .ahead = forecast, .explore = explore, .incumbent = incumbent,
                           .steps_left = steps_left},
                          act_row_noise_.front())};
  }
  return learning_.act_batch(rows, n_rows, explore, std::span(act_row_noise_).first(n_rows));
}

void Session::learn(const RawTransition& raw, std::optional<EpisodeEnd> episode_end, const std::string& actor) {
  std::optional<EpisodeRecord> record;
  if (episode_end) record = EpisodeRecord{episode_end->episode_return, episode_end->length, -1, 0.0,
                                          std::move(episode_end->actor)};
  learning_.learn(raw, std::move(record), actor);
}

SessionStatus Session::status() const {
  SessionStatus status;
  status.learner = learning_.published_stats();
  SessionLearning::Counts counts = learning_.counts();
  status.env_steps = counts.env_steps;
  status.pending = counts.pending;
  status.episodes = counts.episodes;
  status.env_steps_per_second = book_.env_steps_per_second();
  status.gradient_steps_per_second = book_.gradient_steps_per_second();
  status.checkpoint = book_.checkpoint_status();
  status.actors = streams_.size();
  status.counters = book_.counters();
  status.kept_best = learning_.kept_best();
  status.act_times = learning_.act_times();
  return status;
}

EffectiveConfig Session::effective_config() const {
  std::lock_guard lock(config_mutex_);
  return effective_config_;
}

void Session::check_configure(const agents::Settings& changes) const {
  agents::check_live_settings(info_.spec.algo, changes);
  agents::describe_config(info_.spec.algo, merged_settings(effective_config(), changes));
}

ConfigChange Session::configure(const agents::Settings& changes, const std::string& client_name) {
  check_configure(changes);
  agents::Settings for_agent = changes;
  std::optional<bool> learning;
  if (const auto it = for_agent.find("learning"); it != for_agent.end()) {
    learning = std::get<bool>(it->second);
    for_agent.erase(it);
  }
  SessionLearning::Pause pause(learning_);
  agents::Agent& agent = pause.agent();
  const auto before = effective_config();
  const bool was_learning = agent.stats().learning;
  const std::int64_t env_steps = learning_.env_steps();
  // The agent checks every value before it changes anything; the rest cannot fail.
  const agents::Settings applied = for_agent.empty() ? agents::Settings{} : agent.reconfigure(for_agent, env_steps);
  if (learning) agent.set_learning(*learning);
  auto after = effective_fields(info_.spec.algo, merged_settings(before, applied));

  ConfigChange change{unix_now(), env_steps, client_name, {}};
  if (learning) change.changes.push_back({"learning", was_learning ? "true" : "false", *learning ? "true" : "false"});
  for (const auto& [name, value] : applied) change.changes.push_back({name, value_of(before, name), value_of(after, name)});
  {
    std::lock_guard lock(config_mutex_);
    effective_config_ = std::move(after);
  }
  book_.record_config_change(change);
  pause.publish();  // the policy acts with the new exploration from the next action on
  std::vector<std::string> parts;
  for (const SettingChange& c : change.changes) parts.push_back(c.name + " " + c.from + " -> " + c.to);
  spdlog::info("session {} configured at {} env steps{}: {}", info_.id, change.env_steps,
               client_name.empty() ? "" : " by " + client_name, agents::join(parts, ", "));
  return change;
}

SessionSnapshot Session::snapshot() {
  // The learner leaves its turn at the next gradient step and skips this session until
  // the copy is taken, training the others meanwhile; a configure waits.
  const SessionLearning::Pause pause(learning_);
  // Read first: a change made while the copy is taken may be in it or not, and is saved again.
  const std::uint64_t revision = book_.revision();
  SessionRecord record;
  record.info = info_;
  record.effective_config = effective_config();
  record.guards = guards_json(guards());
  LearningSnapshot learned = learning_.snapshot(pause, record);
  return {record_json(record), std::move(learned.state), learned.env_steps, learned.gradient_steps, revision};
}

void Session::load_state(nn::StateReader& in, const SessionRecord& record) {
  learning_.load_state(in, record);
  kept_best_held_ = record.kept_best.round.has_value();
  set_guards(parse_guards(record.guards, info_.spec.obs_dim, info_.spec.action));
}

void Session::record_checkpoint(const SessionSnapshot& snapshot, const std::string& path) {
  book_.record_checkpoint(std::chrono::system_clock::now(), snapshot.env_steps, snapshot.gradient_steps,
                          snapshot.revision, path);
}

void Session::record_restore(std::chrono::system_clock::time_point written_at, const std::string& path) {
  book_.record_checkpoint(written_at, learning_.env_steps(), learning_.published_stats().agent.gradient_steps,
                          book_.revision(), path);
}

bool Session::changed_since_checkpoint() const {
  const CheckpointStatus status = book_.checkpoint_status();
  return !status.written_at || learning_.env_steps() != status.env_steps ||
         learning_.published_stats().agent.gradient_steps != status.gradient_steps ||
         book_.revision() != status.revision;
}

}  // namespace tcrl::service
