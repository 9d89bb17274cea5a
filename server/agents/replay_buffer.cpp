#include "agents/replay_buffer.h"

#include <stdexcept>
#include <string>

namespace tcrl::agents {

double ReplayBuffer::memory_bytes(int capacity, int obs_dim, bool has_discrete, int continuous_dim) {
  // s and s' rows, continuous actions, a discrete action, a reward, and two end flags
  return double(capacity) * (sizeof(float) * (2.0 * obs_dim + continuous_dim) + (has_discrete ? 4 : 0) + 4 + 2);
}

ReplayBuffer::ReplayBuffer(int capacity, int obs_dim, bool has_discrete, int continuous_dim)
    : capacity_(capacity),
      obs_dim_(obs_dim),
      continuous_dim_(continuous_dim),
      has_discrete_(has_discrete) {
  if (capacity <= 0 || obs_dim <= 0 || continuous_dim < 0) {
    throw std::invalid_argument("replay buffer needs positive capacity and obs_dim, got " +
                                std::to_string(capacity) + " and " + std::to_string(obs_dim));
  }
  obs_.resize(capacity, obs_dim);
  next_obs_.resize(capacity, obs_dim);
  continuous_.resize(capacity, continuous_dim);
  discrete_.resize(has_discrete ? capacity : 0);
  reward_.resize(capacity);
  terminated_.resize(capacity);
  truncated_.resize(capacity);
}

void ReplayBuffer::add(std::span<const float> obs, int discrete, std::span<const float> continuous,
                       float reward, std::span<const float> next_obs, bool terminated,
                       bool truncated) {
  if (static_cast<int>(obs.size()) != obs_dim_ || static_cast<int>(next_obs.size()) != obs_dim_) {
    throw std::invalid_argument("transition has " + std::to_string(obs.size()) + " and " +
                                std::to_string(next_obs.size()) + " observation values, expected " +
                                std::to_string(obs_dim_));
  }
  if (static_cast<int>(continuous.size()) != continuous_dim_) {
    throw std::invalid_argument("transition has " + std::to_string(continuous.size()) +
                                " continuous action values, expected " +
                                std::to_string(continuous_dim_));
  }
  obs_.row(next_) = Eigen::Map<const nn::Matrix>(obs.data(), 1, obs_dim_);
  next_obs_.row(next_) = Eigen::Map<const nn::Matrix>(next_obs.data(), 1, obs_dim_);
  if (continuous_dim_ > 0) {
    continuous_.row(next_) = Eigen::Map<const nn::Matrix>(continuous.data(), 1, continuous_dim_);
  }
  if (has_discrete_) discrete_[next_] = discrete;
  reward_[next_] = reward;
  terminated_[next_] = terminated ? 1 : 0;
  truncated_[next_] = truncated ? 1 : 0;
  next_ = (next_ + 1) % capacity_;
  if (size_ < capacity_) ++size_;
}

void ReplayBuffer::sample(int n, nn::Rng& rng, ReplayBatch& batch) const {
  if (size_ == 0) throw std::logic_error("cannot sample from an empty replay buffer");
  batch.states.resize(2 * n, obs_dim_);
  batch.continuous.resize(n, continuous_dim_);
  batch.discrete.resize(has_discrete_ ? n : 0);
  batch.reward.resize(n);
  batch.not_terminal.resize(n);
  batch.index.resize(n);
  std::uniform_int_distribution<int> pick(0, size_ - 1);
  for (int i = 0; i < n; ++i) {
    const int j = pick(rng);
    batch.index[i] = j;
    batch.states.row(i) = obs_.row(j);
    batch.states.row(n + i) = next_obs_.row(j);
    if (continuous_dim_ > 0) batch.continuous.row(i) = continuous_.row(j);
    if (has_discrete_) batch.discrete[i] = discrete_[j];
    batch.reward[i] = reward_[j];
    batch.not_terminal[i] = terminated_[j] ? 0.0f : 1.0f;
  }
}

void ReplayBuffer::save(nn::StateWriter& out) const {
  out.i64(capacity_);
  out.i64(next_);
  out.i64(size_);
  out.matrix(obs_);
  out.matrix(next_obs_);
  out.matrix(continuous_);
  out.matrix(reward_.transpose());
  nn::Matrix flags(3, capacity_);
  for (int i = 0; i < capacity_; ++i) {
    flags(0, i) = has_discrete_ ? static_cast<float>(discrete_[i]) : 0.0f;
    flags(1, i) = terminated_[i];
    flags(2, i) = truncated_[i];
  }
  out.matrix(flags);
}

void ReplayBuffer::load(nn::StateReader& in) {
  if (in.i64() != capacity_) throw std::runtime_error("checkpoint's replay capacity differs from the config's");
  const std::int64_t next = in.i64();
  const std::int64_t size = in.i64();
  if (next < 0 || next >= capacity_ || size < 0 || size > capacity_) {
    throw std::runtime_error("checkpoint's replay position is out of range");
  }
  in.matrix(obs_, "replay observations");
  in.matrix(next_obs_, "replay next observations");
  in.matrix(continuous_, "replay actions");
  nn::Matrix rewards(1, capacity_);
  in.matrix(rewards, "replay rewards");
  reward_ = rewards.row(0).transpose();
  nn::Matrix flags(3, capacity_);
  in.matrix(flags, "replay flags");
  for (int i = 0; i < capacity_; ++i) {
    if (has_discrete_) discrete_[i] = static_cast<int>(flags(0, i));
    terminated_[i] = flags(1, i) != 0.0f;
    truncated_[i] = flags(2, i) != 0.0f;
  }
  next_ = static_cast<int>(next);
  size_ = static_cast<int>(size);
}

}  // namespace tcrl::agents
