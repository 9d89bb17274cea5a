#include "service/session.h"

namespace tcrl::service {

Session::Session(SessionInfo info)
    : info_(std::move(info)),
      agent_(agents::make_agent(info_.spec)),
      policy_(agent_->make_policy(info_.spec.seed ^ agents::kPolicySeedSalt)) {}

agents::Action Session::act(std::span<const float> obs, bool explore, agents::ExplorationState& stream) {
  std::lock_guard lock(policy_mutex_);
  return policy_->act(obs, explore, stream, env_steps_.load());
}

std::vector<agents::Action> Session::act_batch(const std::vector<float>& rows, std::size_t n_rows,
                                               bool explore) {
  const Eigen::Map<const nn::Matrix> obs(rows.data(), static_cast<Eigen::Index>(n_rows),
                                         static_cast<Eigen::Index>(rows.size() / n_rows));
  std::lock_guard lock(policy_mutex_);
  return policy_->act_batch(obs, explore, env_steps_.load());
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

std::int64_t Session::learn_pending(std::int64_t max_steps) {
  std::vector<PendingTransition> batch;
  {
    std::lock_guard lock(queue_mutex_);
    batch.swap(queue_);
  }
  std::lock_guard lock(learn_mutex_);
  for (const auto& t : batch) observe_locked(t);
  std::int64_t n = 0;
  for (const std::int64_t due = std::min(agent_->gradient_steps_due(), max_steps); n < due; ++n) {
    agent_->train_step();
  }
  if (n > 0) {
    std::lock_guard policy_lock(policy_mutex_);
    agent_->publish(*policy_);
  }
  return n;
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

}  // namespace tcrl::service
