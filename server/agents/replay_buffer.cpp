#include "agents/replay_buffer.h"

#include <cmath>
#include <stdexcept>
#include <vector>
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
  // The filled rows only: the buffer fills from row 0, so they are the first size_.
  out.i64(capacity_);
  out.i64(next_);
  out.i64(size_);
  out.matrix_rows(obs_, size_);
  out.matrix_rows(next_obs_, size_);
  out.matrix_rows(continuous_, size_);
  nn::Matrix per_row(size_, 4);  // discrete action, reward, terminated, truncated
  for (int i = 0; i < size_; ++i) {
    per_row(i, 0) = has_discrete_ ? static_cast<float>(discrete_[i]) : 0.0f;
    per_row(i, 1) = reward_[i];
    per_row(i, 2) = terminated_[i];
    per_row(i, 3) = truncated_[i];
  }
  out.matrix(per_row);
}

void ReplayBuffer::load(nn::StateReader& in, int n_actions) {
  if (in.i64() != capacity_) throw std::runtime_error("checkpoint's replay capacity differs from the config's");
  const std::int64_t next = in.i64();
  const std::int64_t size = in.i64();
  if (next < 0 || next >= capacity_ || size < 0 || size > capacity_ || (size < capacity_ && next != size)) {
    throw std::runtime_error("checkpoint's replay position is out of range");
  }
  const int rows = static_cast<int>(size);
  std::vector<float> discrete(rows), reward(rows), terminated(rows), truncated(rows);
  if (in.format() < kFormatFilledReplay) {  // every row, filled or not
    in.matrix(obs_, "replay observations");
    in.matrix(next_obs_, "replay next observations");
    in.matrix(continuous_, "replay actions");
    nn::Matrix rewards(1, capacity_), flags(3, capacity_);
    in.matrix(rewards, "replay rewards");
    in.matrix(flags, "replay flags");
    for (int i = 0; i < rows; ++i) {
      discrete[i] = flags(0, i);
      reward[i] = rewards(0, i);
      terminated[i] = flags(1, i);
      truncated[i] = flags(2, i);
    }
  } else {
    in.matrix_rows(obs_, rows, "replay observations");
    in.matrix_rows(next_obs_, rows, "replay next observations");
    in.matrix_rows(continuous_, rows, "replay actions");
    nn::Matrix per_row(rows, 4);
    in.matrix(per_row, "replay rewards and flags");
    for (int i = 0; i < rows; ++i) {
      discrete[i] = per_row(i, 0);
      reward[i] = per_row(i, 1);
      terminated[i] = per_row(i, 2);
      truncated[i] = per_row(i, 3);
    }
  }
  // Checked as if it came from the network: a sampled index must never leave the nets' shapes.
  const auto refuse = [](int i, const std::string& what) {
    throw std::runtime_error("checkpoint's replay transition " + std::to_string(i) + " has " + what);
  };
  for (int i = 0; i < rows; ++i) {
    if (!obs_.row(i).allFinite() || !next_obs_.row(i).allFinite() || !continuous_.row(i).allFinite() ||
        !std::isfinite(reward[i])) {
      refuse(i, "a value that is not finite");
    }
    if (has_discrete_ && !(discrete[i] >= 0.0f && discrete[i] < static_cast<float>(n_actions) &&
                           discrete[i] == std::floor(discrete[i]))) {
      refuse(i, "discrete action " + std::to_string(discrete[i]) + ", outside 0.." + std::to_string(n_actions - 1));
    }
    for (float flag : {terminated[i], truncated[i]}) {
      if (flag != 0.0f && flag != 1.0f) refuse(i, "an end flag that is neither 0 nor 1");
    }
    if (has_discrete_) discrete_[i] = static_cast<int>(discrete[i]);
    reward_[i] = reward[i];
    terminated_[i] = terminated[i] != 0.0f;
    truncated_[i] = truncated[i] != 0.0f;
  }
  next_ = static_cast<int>(next);
  size_ = rows;
}

}  // namespace tcrl::agents
