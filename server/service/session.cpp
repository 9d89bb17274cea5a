#include "service/session.h"

#include <chrono>

#include <nlohmann/json.hpp>

#include "agents/random_streams.h"

namespace tcrl::service {

Session::Session(SessionInfo info)
    : info_(std::move(info)),
      memory_bytes_(agents::estimated_memory_bytes(info_.spec)),
      agent_(agents::make_agent(info_.spec)),
      policy_(agent_->make_policy(agents::stream_seed(info_.spec.seed, agents::RandomStream::exploration))) {}

agents::Action Session::act(std::span<const float> obs, bool explore, agents::ExplorationState& stream) {
  std::lock_guard lock(policy_mutex_);
  return policy_->act(obs, explore, stream, env_steps_.load());
}

std::vector<agents::Action> Session::act_batch(const std::vector<float>& rows, std::size_t n_rows,
                                               bool explore, bool restart_noise) {
  const Eigen::Map<const nn::Matrix> obs(rows.data(), static_cast<Eigen::Index>(n_rows),
                                         static_cast<Eigen::Index>(rows.size() / n_rows));
  std::lock_guard lock(policy_mutex_);
  if (restart_noise) act_streams_.clear();
  if (act_streams_.size() < n_rows) act_streams_.resize(n_rows);  // new streams start at rest
  return policy_->act_batch(obs, explore, env_steps_.load(), std::span(act_streams_).first(n_rows));
}

void Session::begin_episode(agents::ExplorationState& stream) {
  std::lock_guard lock(policy_mutex_);
  policy_->begin_episode(stream);
}

void Session::observe_locked(const PendingTransition& t) {
  agent_->observe({t.obs, t.action, t.reward, t.next_obs, t.terminated, t.truncated});
}

void Session::learn(PendingTransition transition, bool sync) {
  ++env_steps_;
  if (sync) {
    std::lock_guard lock(learn_mutex_);
    observe_locked(transition);
    if (agent_->train_due() > 0) {
      std::lock_guard policy_lock(policy_mutex_);
      agent_->publish(*policy_);
    }
    return;
  }
  std::lock_guard lock(queue_mutex_);
  queue_.push_back(std::move(transition));
}

void Session::wait_for_learner(std::size_t max_lag) {
  std::unique_lock lock(queue_mutex_);
  // The timeout only guards against a learner that stopped; it does not pace anything.
  queue_space_.wait_for(lock, std::chrono::seconds(1), [&] { return queue_.size() <= max_lag; });
}

std::int64_t Session::learn_pending(std::int64_t max_steps) {
  std::lock_guard lock(learn_mutex_);
  std::int64_t n = 0;
  for (;;) {
    // Train what the transitions observed so far owe, then observe the next one: the
    // update-to-data ratio holds exactly, and the queue is the learner's lag.
    for (; n < max_steps && agent_->gradient_steps_due() > 0; ++n) agent_->train_step();
    if (n >= max_steps) break;
    PendingTransition t;
    {
      std::lock_guard queue_lock(queue_mutex_);
      if (queue_.empty()) break;
      t = std::move(queue_.front());
      queue_.pop_front();
    }
    queue_space_.notify_all();
    observe_locked(t);
  }
  if (n > 0) {
    std::lock_guard policy_lock(policy_mutex_);
    agent_->publish(*policy_);
  }
  return n;
}

void Session::observe_all_pending() {
  std::lock_guard lock(learn_mutex_);
  std::deque<PendingTransition> queued;
  {
    std::lock_guard queue_lock(queue_mutex_);
    queued.swap(queue_);
  }
  queue_space_.notify_all();
  for (const auto& t : queued) observe_locked(t);
}

bool Session::has_work() {
  {
    std::lock_guard lock(queue_mutex_);
    if (!queue_.empty()) return true;
  }
  std::lock_guard lock(learn_mutex_);
  return agent_->gradient_steps_due() > 0;
}

agents::AgentStats Session::agent_stats() {
  std::lock_guard lock(learn_mutex_);
  return agent_->stats();
}

std::size_t Session::pending() {
  std::lock_guard lock(queue_mutex_);
  return queue_.size();
}

void Session::record_episode(double episode_return) {
  ++episodes_;
  returns_.push_back(episode_return);
  if (returns_.size() > kMaxReturns) returns_.pop_front();
}

std::string Session::metadata_json() {
  nlohmann::json settings = nlohmann::json::object();
  for (const auto& [key, value] : info_.spec.settings) {
    std::visit([&, k = key](const auto& v) { settings[k] = v; }, value);
  }
  const auto& spec = info_.spec;
  // Every setting, defaults included, so a restore rebuilds this agent even after a
  // release changes a default.
  nlohmann::json effective = nlohmann::json::object();
  for (const auto& field : agents::describe_config(spec.algo, spec.settings)) effective[field.name] = field.value;
  return nlohmann::json{{"format", 2},
                        {"session", info_.id},
                        {"name", info_.name},
                        {"algo", spec.algo},
                        {"obs_dim", spec.obs_dim},
                        {"action", {{"n", spec.action.n}, {"low", spec.action.low}, {"high", spec.action.high}}},
                        {"seed", spec.seed},
                        {"config", settings},
                        {"effective_config", effective},
                        {"env_steps", env_steps_.load()},
                        {"episodes", episodes_},
                        {"returns", returns_}}
      .dump();
}

void Session::save_state(nn::StateWriter& out) {
  observe_all_pending();
  std::lock_guard lock(learn_mutex_);
  agent_->save_state(out);
  std::lock_guard policy_lock(policy_mutex_);
  policy_->save_rng(out);
}

void Session::load_state(nn::StateReader& in, const std::string& metadata) {
  const auto meta = nlohmann::json::parse(metadata);
  std::lock_guard lock(learn_mutex_);
  agent_->load_state(in);
  std::lock_guard policy_lock(policy_mutex_);
  policy_->load_rng(in);
  agent_->publish(*policy_);
  env_steps_ = meta.at("env_steps").get<std::int64_t>();
  episodes_ = meta.at("episodes").get<std::int64_t>();
  returns_ = meta.at("returns").get<std::deque<double>>();
}

}  // namespace tcrl::service
