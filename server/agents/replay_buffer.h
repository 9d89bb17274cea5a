// Fixed-capacity ring of transitions with uniform sampling. Terminated and truncated are
// kept apart: only termination stops bootstrapping. All storage is allocated up front.
#pragma once

#include <span>

#include "agents/state_formats.h"
#include "nn/matrix.h"
#include "nn/rng.h"
#include "nn/state_io.h"

namespace tcrl::agents {

// A sampled mini-batch of n transitions, laid out for stacked forward passes.
struct ReplayBatch {
  nn::Matrix states;              // 2n x obs_dim: rows [0, n) are s, rows [n, 2n) are s'
  Eigen::VectorXi discrete;       // n discrete actions (empty without a discrete part)
  nn::Matrix continuous;          // n x action_dim continuous actions
  nn::Vector reward;              // n rewards
  nn::Vector not_terminal;        // n values: 0 where the episode terminated, else 1
  Eigen::VectorXi index;          // n positions in the buffer the transitions were drawn from

  int size() const { return static_cast<int>(reward.size()); }
  nn::ConstMatrixMap obs() const { return nn::top_rows(states, size()); }
  nn::ConstMatrixMap next_obs() const {
    return nn::ConstMatrixMap(states.data() + states.cols() * size(), size(), states.cols());
  }
};

class ReplayBuffer {
 public:
  // Throws std::invalid_argument on a non-positive capacity or obs_dim.
  ReplayBuffer(int capacity, int obs_dim, bool has_discrete, int continuous_dim);
  // What such a buffer allocates.
  static double memory_bytes(int capacity, int obs_dim, bool has_discrete, int continuous_dim);

  // Stores one transition, overwriting the oldest when full. Throws std::invalid_argument
  // on wrong sizes.
  void add(std::span<const float> obs, int discrete, std::span<const float> continuous,
           float reward, std::span<const float> next_obs, bool terminated, bool truncated);

  // Fills batch with n transitions drawn uniformly with replacement. Throws
  // std::logic_error when the buffer is empty.
  void sample(int n, nn::Rng& rng, ReplayBatch& batch) const;

  // Every stored transition and the ring position. load() checks what it reads as if it
  // came from the network (positions, finite values, discrete actions in 0..n_actions-1,
  // end flags) and throws std::runtime_error when anything is off or the checkpoint's
  // capacity or sizes differ from this buffer's.
  void save(nn::StateWriter& out) const;
  void load(nn::StateReader& in, int n_actions);

  int size() const { return size_; }
  int capacity() const { return capacity_; }
  bool truncated_at(int i) const { return truncated_[i] != 0; }
  bool terminated_at(int i) const { return terminated_[i] != 0; }

 private:
  int capacity_;
  int obs_dim_;
  int continuous_dim_;
  bool has_discrete_;
  nn::Matrix obs_;
  nn::Matrix next_obs_;
  nn::Matrix continuous_;
  Eigen::VectorXi discrete_;
  nn::Vector reward_;
  Eigen::Matrix<unsigned char, Eigen::Dynamic, 1> terminated_;
  Eigen::Matrix<unsigned char, Eigen::Dynamic, 1> truncated_;
  int next_ = 0;
  int size_ = 0;
};

}  // namespace tcrl::agents
