#include "service/session_learning.h"

#include <chrono>

#include <cmath>
#include <sstream>

#include <spdlog/spdlog.h>

#include "agents/state_formats.h"
#include "service/sized_state.h"

namespace tcrl::service {

namespace {

// A step of more FLOPs than this is guessed long before any has run: about 1 ms at 200
// GFLOP/s, 10 ms at 20. Measured times decide from the first step on.
constexpr double kLongStepFlops = 2e8;
// Once long, a session's steps count as short again below this (so a step near the bound
// does not move it from lane to lane).
constexpr std::chrono::milliseconds kShortStep{2};
// Weight of the newest step's time in the moving average.
constexpr double kStepTimeWeight = 0.2;
// A turn publishes the acting nets every this many gradient steps, and at its end.
constexpr std::int64_t kPublishEverySteps = 16;

}  // namespace

SessionLearning::SessionLearning(const agents::AgentSpec& spec, LearnMode mode, std::string id, SessionBook& book)
    : mode_(mode), id_(std::move(id)), book_(book), core_(agents::make_agent(spec), spec.seed) {
  long_steps_ = agents::estimated_step_flops(spec) > kLongStepFlops;
  published_.agent = core_.agent().stats();
  published_.lane = lane_name();
}

const char* SessionLearning::lane_name() const {
  if (mode_ == LearnMode::sync) return "sync";
  return long_steps_ ? "long-step" : "short-step";
}

agents::Action SessionLearning::act(agents::ActContext context, agents::ActorSlot& stream) {
  std::lock_guard lock(policy_mutex_);
  agents::Policy& acting = best_record_.acting ? best_->policy() : core_.policy();
  context.env_steps = env_steps_.load();
  const auto began = std::chrono::steady_clock::now();
  agents::Action action = acting.act(context, stream);
  std::lock_guard record_lock(record_mutex_);
  act_times_.add(std::chrono::steady_clock::now() - began);
  return action;
}

ActTimes::Summary SessionLearning::act_times() const {
  std::lock_guard lock(record_mutex_);
  return act_times_.summary();
}

std::vector<agents::Action> SessionLearning::act_batch(const std::vector<double>& rows, std::size_t n_rows,
                                                       bool explore, std::span<agents::ActorSlot> streams) {
  std::lock_guard lock(policy_mutex_);
  agents::Policy& acting = best_record_.acting ? best_->policy() : core_.policy();
  const auto began = std::chrono::steady_clock::now();
  std::vector<agents::Action> actions = acting.act_batch(rows, n_rows, explore, env_steps_.load(), streams);
  std::lock_guard record_lock(record_mutex_);
  act_times_.add(std::chrono::steady_clock::now() - began);
  return actions;
}

void SessionLearning::begin_episode(std::span<const double> obs, agents::ActorSlot& stream) {
  std::lock_guard lock(queue_mutex_);
  std::lock_guard policy_lock(policy_mutex_);
  core_.begin_episode(obs, stream);
  take_input_notice_locked();
}

void SessionLearning::read_policy(const std::function<void(const agents::Policy&)>& read) {
  std::lock_guard lock(policy_mutex_);
  read(best_record_.acting ? best_->policy() : core_.policy());
}

std::unique_ptr<agents::FrozenPolicy> SessionLearning::freeze_policy() {
  std::lock_guard lock(policy_mutex_);  // the scaler changes only on this thread
  return std::make_unique<agents::FrozenPolicy>(core_.policy(), core_.feed().scaler());
}

bool SessionLearning::offer_best(std::unique_ptr<agents::FrozenPolicy> policy, const EvaluationRound& round) {
  std::lock_guard lock(policy_mutex_);
  if (best_record_.round && round.mean_return <= best_record_.round->mean_return) return false;
  best_ = std::move(policy);
  std::lock_guard record_lock(record_mutex_);
  best_record_.round = round;
  return true;
}

KeptBest SessionLearning::kept_best() const {
  std::lock_guard lock(record_mutex_);
  return best_record_;
}

bool SessionLearning::read_best(const std::function<void(const agents::Policy&)>& read) {
  std::lock_guard lock(policy_mutex_);
  if (!best_) return false;
  read(best_->policy());
  return true;
}

void SessionLearning::act_with_best(bool on) {
  std::lock_guard lock(policy_mutex_);
  if (on && !best_) throw std::logic_error("no best policy is kept");
  std::lock_guard record_lock(record_mutex_);
  best_record_.acting = on;
}

void SessionLearning::restore_best_locked() {
  std::lock_guard lock(policy_mutex_);
  if (!best_) throw std::logic_error("no best policy is kept");
  core_.agent().adopt_acting_nets(best_->policy());
  core_.publish();
  std::lock_guard record_lock(record_mutex_);
  best_record_.acting = false;
}

void SessionLearning::take_input_notice_locked() {
  if (auto notice = core_.feed().take_notice()) {
    input_warning_ = *notice;
    ++input_warnings_;
    spdlog::warn("session {}: {}", id_, input_warning_);
  }
}

std::size_t SessionLearning::queue_room(std::size_t max_lag, std::size_t wanted) {
  std::lock_guard lock(queue_mutex_);
  if (mode_ == LearnMode::sync) {
    if (!owes_offline_.load()) return SIZE_MAX;
    room_wanted_ = true;
    return 0;
  }
  const std::size_t free = queue_.size() < max_lag ? max_lag - queue_.size() : 0;
  if (free < wanted) room_wanted_ = true;
  return free;
}

void SessionLearning::learn(const agents::RawTransition& raw, std::optional<EpisodeRecord> episode_end,
                            const std::string& actor, const ImportTag* imported) {
  // One critical section (sync: under learn_mutex_ too, in the lock order), so a snapshot
  // sees the scaling, the transition and the bookkeeping agree.
  std::unique_lock learn_lock(learn_mutex_, std::defer_lock);
  if (mode_ == LearnMode::sync) learn_lock.lock();
  std::lock_guard lock(queue_mutex_);
  if (mode_ == LearnMode::sync) {
    agents::OnlineLearner::Learned learned;
    {
      std::lock_guard policy_lock(policy_mutex_);
      learned = core_.learn(raw);
    }
    take_input_notice_locked();
    if (learned.observed > 0) publish_locked(false);
  } else {
    std::vector<agents::ScaledTransition> ready = core_.scale(raw);
    take_input_notice_locked();
    for (agents::ScaledTransition& t : ready) queue_.push_back(std::move(t));
  }
  ++env_steps_;
  if (!actor.empty()) book_.count_stream_step(actor);
  if (imported != nullptr) book_.count_source_row(imported->source, imported->import_id);
  if (episode_end) {
    episode_end->env_steps = env_steps_.load();
    episode_end->time = unix_now();
    book_.record_episode(std::move(*episode_end));
  }
}

SessionLearning::Turn SessionLearning::learn_pending(std::chrono::microseconds budget, const std::atomic<bool>& stop) {
  Turn turn;
  if (pauses_wanted_.load() > 0) return turn;  // a snapshot or a configure: the others first
  // Another learner thread (or a snapshot) has the session: its holder reports what is left.
  const std::unique_lock lock(learn_mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return turn;
  agents::Agent& agent = core_.agent();
  const auto interrupted = [&] { return stop.load() || pauses_wanted_.load() > 0; };
  using Clock = std::chrono::steady_clock;
  const Clock::time_point deadline = Clock::now() + budget;
  bool stopped_early = false;
  for (;;) {
    // Train what the transitions observed so far owe, then observe the next one: the
    // update-to-data ratio holds exactly, and the queue is the learner's lag. The turn ends
    // at its deadline, after at least one step.
    while (agent.gradient_steps_due() > 0) {
      if (interrupted() || (turn.steps > 0 && Clock::now() >= deadline)) {
        stopped_early = true;
        break;
      }
      const Clock::time_point started = Clock::now();
      agent.train_step();
      ++turn.steps;
      time_step(std::chrono::duration<double>(Clock::now() - started).count());
      // The actors act with a policy at most this many steps old, however long the turn (the
      // statistics are published at its end).
      if (turn.steps % kPublishEverySteps == 0) {
        std::lock_guard policy_lock(policy_mutex_);
        core_.publish();
      }
    }
    if (stopped_early || (turn.steps > 0 && Clock::now() >= deadline)) break;
    agents::ScaledTransition t;
    bool wake_waiter = false;
    {
      std::lock_guard queue_lock(queue_mutex_);
      if (queue_.empty()) break;
      t = std::move(queue_.front());
      queue_.pop_front();
      wake_waiter = std::exchange(room_wanted_, false);
    }
    if (wake_waiter && room_listener_) room_listener_();
    core_.observe(t);
  }
  publish_locked(turn.steps % kPublishEverySteps != 0);  // the policy unless the last step published it
  bool wake_waiter = false;
  {
    std::lock_guard queue_lock(queue_mutex_);
    const bool owes = agent.gradient_steps_due() > 0;
    turn.more = !queue_.empty() || owes;
    if (mode_ == LearnMode::sync && !owes && owes_offline_.exchange(false)) wake_waiter = std::exchange(room_wanted_, false);
  }
  if (wake_waiter && room_listener_) room_listener_();  // a sync session's waiting steps go on
  return turn;
}

void SessionLearning::time_step(double seconds) {
  step_seconds_ = step_seconds_ == 0.0 ? seconds : (1 - kStepTimeWeight) * step_seconds_ + kStepTimeWeight * seconds;
  if (mode_ == LearnMode::sync) return;  // no lanes: the network thread trains it
  const double bound = std::chrono::duration<double>(long_steps_ ? kShortStep : kLongStep).count();
  if (long_steps_ ? step_seconds_ < bound : step_seconds_ > bound) {
    long_steps_ = !long_steps_;
    spdlog::info("session {}: its gradient steps take {:.1f} ms: it learns in the learner's {} lane", id_,
                 1e3 * step_seconds_, long_steps_ ? "long-step" : "short-step");
  }
}

std::int64_t SessionLearning::owe_offline_steps(const Pause& /*pause*/, std::int64_t steps) {
  agents::Agent& agent = core_.agent();
  if (auto refusal = agent.offline_refusal()) throw agents::ConfigError("gradient_steps", *refusal);
  if (!agent.stats().learning) {
    throw agents::ConfigError("gradient_steps", "learning is off: switch it on (configure learning=true) first");
  }
  if (agent.stats().replay_size == 0) {
    throw agents::ConfigError("gradient_steps", "the replay buffer is still empty (its transitions are queued for "
                                                "the learner or held by the input warm-up): ask again in a moment");
  }
  const std::int64_t owed = agent.gradient_steps_due();
  if (steps > kMaxOwedGradientSteps - owed) {
    throw agents::ConfigError("gradient_steps", "the session owes " + std::to_string(owed) +
                                                    " gradient steps already, and at most " +
                                                    std::to_string(kMaxOwedGradientSteps) +
                                                    " may be owed at once: ask for at most " +
                                                    std::to_string(kMaxOwedGradientSteps - owed) +
                                                    ", wait for them (stats: gradient_steps_owed), or cancel them "
                                                    "(configure learning=false, then learning=true)");
  }
  agent.owe_gradient_steps(steps);
  const std::int64_t now_owed = agent.gradient_steps_due();
  if (mode_ == LearnMode::sync && now_owed > 0) owes_offline_ = true;
  return now_owed;
}

void SessionLearning::publish_locked(bool policy) {
  if (policy) {
    std::lock_guard policy_lock(policy_mutex_);
    core_.publish();
  }
  PublishedStats fresh{core_.agent().stats(), core_.agent().nets_finite()};
  fresh.gradient_step_seconds = step_seconds_;
  fresh.lane = lane_name();
  log_gate_locked(fresh.agent);
  std::lock_guard stats_lock(stats_mutex_);
  const std::int64_t new_steps = fresh.agent.gradient_steps - published_.agent.gradient_steps;
  if (new_steps > 0) {
    // The last step's losses stand for the new steps; the first sample starts the averages.
    const bool first = !published_.losses_sampled;
    fresh.losses_sampled = true;
    const double keep = first ? 0.0 : std::pow(1.0 - 1.0 / PublishedStats::kLossSmoothingSteps, new_steps);
    fresh.smoothed_td_loss = keep * published_.smoothed_td_loss + (1.0 - keep) * fresh.agent.last_td_loss;
    fresh.smoothed_tc_loss = keep * published_.smoothed_tc_loss + (1.0 - keep) * fresh.agent.last_tc_loss;
  } else {
    fresh.smoothed_td_loss = published_.smoothed_td_loss;
    fresh.smoothed_tc_loss = published_.smoothed_tc_loss;
    fresh.losses_sampled = published_.losses_sampled;
  }
  published_ = std::move(fresh);
}

void SessionLearning::log_gate_locked(const agents::AgentStats& stats) {
  const std::int64_t new_skips = stats.skipped_target_updates - gate_skips_logged_;
  if (new_skips <= 0) return;
  const auto now = std::chrono::steady_clock::now();
  if (gate_skips_logged_ > 0 && now - gate_logged_at_ < std::chrono::minutes(1)) return;
  spdlog::info("session {}: the TC gate (tc_eta) refused {} target update{} since {} ({} of {} so far)", id_,
               new_skips, new_skips == 1 ? "" : "s", gate_skips_logged_ > 0 ? "the last such line" : "the start",
               stats.skipped_target_updates, stats.skipped_target_updates + stats.target_updates);
  gate_skips_logged_ = stats.skipped_target_updates;
  gate_logged_at_ = now;
}

PublishedStats SessionLearning::published_stats() const {
  std::lock_guard lock(stats_mutex_);
  return published_;
}

SessionLearning::Counts SessionLearning::counts() const {
  std::lock_guard lock(queue_mutex_);
  return {env_steps_.load(), queue_.size(), book_.episode_summary()};
}

SessionLearning::Pause::Pause(SessionLearning& learning) : learning_(learning) {
  ++learning_.pauses_wanted_;
  lock_ = std::unique_lock(learning_.learn_mutex_);
}

SessionLearning::Pause::~Pause() {
  lock_.unlock();
  --learning_.pauses_wanted_;
}

LearningSnapshot SessionLearning::snapshot(const Pause& /*pause*/, SessionRecord& record) {
  std::deque<agents::ScaledTransition> queued;
  std::ostringstream input_state;
  bool wake_waiter = false;
  {
    // Every transition counted in env_steps is either observed already or in this queue.
    std::lock_guard queue_lock(queue_mutex_);
    record.env_steps = env_steps_.load();
    book_.fill(record);
    const PublishedStats published = published_stats();
    if (published.losses_sampled) record.smoothed_losses = std::pair{published.smoothed_td_loss, published.smoothed_tc_loss};
    nn::StateWriter input_out(input_state);
    core_.feed().save_state(input_out);
    queued.swap(queue_);
    wake_waiter = std::exchange(room_wanted_, false);
  }
  if (wake_waiter && room_listener_) room_listener_();
  for (const auto& t : queued) core_.observe(t);
  if (!queued.empty()) publish_locked(false);

  const std::string input_bytes = input_state.str();
  // The acting generators move with every act, and their text form with them: taken once, so
  // both passes of sized_state write the same bytes.
  std::ostringstream policy_rng, kept;
  {
    nn::StateWriter rng_out(policy_rng), kept_out(kept);
    std::lock_guard policy_lock(policy_mutex_);
    core_.policy().save_rng(rng_out);
    if (best_) best_->save_state(kept_out);
    record.kept_best = best_record_;
  }
  const std::string policy_rng_bytes = policy_rng.str();
  const std::string kept_bytes = kept.str();
  std::string state = sized_state([&](nn::StateWriter& out) {
    core_.agent().save_state(out);
    out.raw(policy_rng_bytes);
    out.bytes(input_bytes);
    out.bytes(kept_bytes);
  });
  return {std::move(state), record.env_steps, core_.agent().stats().gradient_steps};
}

void SessionLearning::load_state(nn::StateReader& in, const SessionRecord& record) {
  std::lock_guard lock(learn_mutex_);
  core_.agent().load_state(in);
  {
    std::lock_guard policy_lock(policy_mutex_);
    core_.policy().load_rng(in);
  }
  publish_locked(true);
  if (record.smoothed_losses) {  // the averages go on where they were
    std::lock_guard stats_lock(stats_mutex_);
    published_.smoothed_td_loss = record.smoothed_losses->first;
    published_.smoothed_tc_loss = record.smoothed_losses->second;
    published_.losses_sampled = true;
  }
  std::lock_guard queue_lock(queue_mutex_);
  if (in.format() >= agents::kFormatInputScaling) {
    std::istringstream input_state(in.bytes());
    nn::StateReader input_in(input_state, in.format());
    core_.feed().load_state(input_in, core_.agent().action_space());
  }
  std::lock_guard policy_lock(policy_mutex_);
  best_.reset();
  {
    std::lock_guard record_lock(record_mutex_);
    best_record_ = record.kept_best;
  }
  if (in.format() >= agents::kFormatKeptPolicy) {
    const std::string kept_bytes = in.bytes();
    if (!kept_bytes.empty()) {
      std::istringstream kept_state(kept_bytes);
      nn::StateReader kept_in(kept_state, in.format());
      best_ = std::make_unique<agents::FrozenPolicy>(core_.policy(), core_.feed().scaler());
      best_->load_state(kept_in);
      if (kept_state.peek() != std::char_traits<char>::eof()) throw std::runtime_error("the checkpoint's kept best policy is too long");
    }
  }
  if (best_record_.round.has_value() != (best_ != nullptr)) {
    throw std::runtime_error("the checkpoint's kept best policy and its record do not agree");
  }
  env_steps_ = record.env_steps;
  book_.restore(record);
}

}  // namespace tcrl::service
