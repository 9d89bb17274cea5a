// The mpc agent (docs/ALGORITHMS.md, "Model-predictive control with a learned model"): it
// learns a linear plant model (agents/plant_model.h) from each transition as it arrives,
// by recursive least squares, and acts through a PlanningPolicy (agents/planning_policy.h)
// that plans with it. Its "gradient steps" are the model's updates, one per transition, so
// a session's learner runs them, counts them and publishes after them as it does for the
// nets. Before each update, the model's error over the plan's horizon is measured
// (agents/model_horizon_error.h). The model learns the reward minus its known comfort part (comfort_bands,
// scheduled_comfort_bands). There is no replay: offline passes do not apply.
#pragma once

#include <deque>
#include <string>

#include "agents/agent.h"
#include "agents/config.h"
#include "agents/model_horizon_error.h"
#include "agents/plant_model.h"
#include "agents/planning_policy.h"

namespace tcrl::agents {

class MpcAgent final : public Agent {
 public:
  // Throws ConfigError on an invalid config or an index beyond obs_dim.
  MpcAgent(std::string algo, const MpcConfig& config, int obs_dim, const ActionSpace& action, std::uint64_t seed);
  static double memory_bytes(const MpcConfig& config, int obs_dim, const ActionSpace& action);
  // About how many FLOPs one model update takes.
  static double step_flops(const MpcConfig& config, int obs_dim, const ActionSpace& action);

  const std::string& algo() const override { return algo_; }
  int obs_dim() const override { return obs_dim_; }
  const ActionSpace& action_space() const override { return space_; }
  const InputConfig& input_config() const override { return config_.input; }
  int learning_starts() const override { return config_.learning_starts; }

  std::unique_ptr<Policy> make_policy(std::uint64_t seed) const override;
  void publish(Policy& policy) const override;
  void adopt_acting_nets(const Policy& policy) override;
  void observe(const Transition& transition) override;
  std::int64_t gradient_steps_due() const override;
  Settings reconfigure(const Settings& changes, std::int64_t env_steps) override;
  void set_learning(bool on) override;
  void owe_gradient_steps(std::int64_t steps) override;
  std::optional<std::string> offline_refusal() const override;
  void train_step() override;
  AgentStats stats() const override;
  bool nets_finite() const override { return model_.finite(); }
  void save_state(nn::StateWriter& out) const override;
  void load_state(nn::StateReader& in) override;

  const LinearPlantModel& model() const { return model_; }

 private:
  // A transition waiting for its model update: the reward's part the model learns (the
  // reward minus its comfort part).
  struct Pending {
    PlantTransition transition;
    bool ends_episode;
  };

  std::string algo_;
  MpcConfig config_;
  int obs_dim_;
  ActionSpace space_;
  std::vector<ComfortBand> bands_;
  LinearPlantModel model_;
  ModelHorizonError horizon_error_;
  std::deque<Pending> pending_;
  std::int64_t env_steps_ = 0;
  std::int64_t updates_ = 0;
  bool learning_ = true;
};

}  // namespace tcrl::agents
