// The arithmetic of one gradient step of an algorithm with its default nets, counted from
// the passes its loss makes (server/agents/dqn_loss.cpp, ddpg_loss.cpp): 2 FLOPs per
// multiply-add of the matrix products. The elementwise work (biases, activations, the loss,
// Adam) is left out: it is a few percent of the FLOPs, though not of the time.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "agents/config.h"

namespace tcrl::bench {

// Multiply-adds of one row through the layers of an MLP with these widths.
inline double row_macs(const std::vector<int>& widths) {
  double macs = 0;
  for (std::size_t i = 1; i < widths.size(); ++i) macs += double(widths[i - 1]) * widths[i];
  return macs;
}

// A forward pass costs the row's multiply-adds; a backward pass for the parameters costs them
// again for dW and again for dL/dx of every layer but the first; a backward to the input
// alone costs them once.
struct NetPasses {
  std::vector<int> widths;  // input, hidden..., output
  double forward_rows = 0, backward_rows = 0, input_backward_rows = 0;
  double flops() const {
    const double first = double(widths[0]) * widths[1];
    return 2 * (row_macs(widths) * (forward_rows + 2 * backward_rows + input_backward_rows) - first * backward_rows);
  }
};

inline std::vector<int> widths(int n_in, const std::vector<int>& hidden, int n_out) {
  std::vector<int> w{n_in};
  w.insert(w.end(), hidden.begin(), hidden.end());
  w.push_back(n_out);
  return w;
}

// FLOPs of one step of `algo` on nets of obs_dim inputs and `outputs` actions (Q-values for
// DQN, action dimensions for DDPG), with the algorithm's default config; none for the hybrids.
inline std::optional<double> step_flops(const std::string& algo, int obs_dim, int outputs) {
  if (algo == "dqn" || algo == "tc-dqn") {
    const agents::DqnConfig c;
    const double b = c.batch, online_rows = algo == "tc-dqn" || c.double_dqn ? 2 * b : b;
    const auto w = widths(obs_dim, c.hidden, outputs);
    return NetPasses{w, b}.flops() +                                                 // target on s'
           NetPasses{w, online_rows, algo == "tc-dqn" ? online_rows : b}.flops();  // online
  }
  if (algo == "ddpg" || algo == "tc-ddpg") {
    const agents::DdpgConfig c;
    const double b = c.batch, critic_rows = algo == "tc-ddpg" ? 2 * b : b;
    const auto actor = widths(obs_dim, c.actor_hidden, outputs);
    const auto critic = widths(obs_dim + outputs, c.critic_hidden, 1);
    return NetPasses{actor, b}.flops() +                        // target actor on s'
           NetPasses{critic, b}.flops() +                       // target critic on [s', a~']
           NetPasses{critic, critic_rows + b, critic_rows, b}.flops() +  // critic loss, then Q(s, mu(s))
           NetPasses{actor, b, b}.flops();                      // the actor through it
  }
  return std::nullopt;
}

}  // namespace tcrl::bench
