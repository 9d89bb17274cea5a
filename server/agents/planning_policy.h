// The mpc algorithm's policy: it acts by planning. Each act rolls action sequences out
// through its copy of the learned plant model (agents/plant_model.h) with the cross-entropy
// planner (agents/planner.h), adds the reward's known comfort part (each band narrowed by
// comfort_margin), and applies the best
// sequence's first action. A stream's state is its last plan, which, shifted by a step,
// warm-starts the next one. The exogenous observation components come from the act's
// forecast (ActContext::ahead: horizon - 1 rows or more), and are held at their present
// values when it has none. Near an episode's known end (ActContext::steps_left) the plan
// stops there, and the forecast needs only the rows up to it.
//
// Exploring, it acts uniformly at random for the first learning_starts env steps (the
// model's identification) and with probability explore_probability after them.
#pragma once

#include <algorithm>
#include <memory>
#include <vector>

#include "agents/config.h"
#include "agents/plant_model.h"
#include "agents/planner.h"
#include "agents/policy.h"

namespace tcrl::agents {

// The comfort bands of an MpcConfig (comfort_bands' groups of index, low, high, price, then
// scheduled_comfort_bands'), as the planner and the learner both read them. A scheduled band
// (schedule >= 0) is [low, high] for a step that starts with that observation component above
// 0.5 (occupied), [low_off, high_off] otherwise.
struct ComfortBand {
  int index;
  double low, high, price;
  int schedule = -1;
  double low_off = 0, high_off = 0;
};
std::vector<ComfortBand> comfort_bands_of(const MpcConfig& config);
// The reward's known part for a step (start_at(i), reached_at(i): component i of the
// observation it starts from and of the one it reaches): minus each band's price times how
// far the reached value is outside it.
template <class StartAt, class ReachedAt>
double comfort_reward(const std::vector<ComfortBand>& bands, StartAt start_at, ReachedAt reached_at) {
  double cost = 0;
  for (const ComfortBand& band : bands) {
    const double x = reached_at(band.index);
    const bool on = band.schedule < 0 || start_at(band.schedule) > 0.5;
    const double low = on ? band.low : band.low_off, high = on ? band.high : band.high_off;
    cost += band.price * std::max({0.0, low - x, x - high});
  }
  return -cost;
}

class PlanningPolicy final : public Policy {
 public:
  // Throws ConfigError (naming tariffs, exogenous, comfort_bands or scheduled_comfort_bands) on
  // an index beyond obs_dim.
  PlanningPolicy(const MpcConfig& config, int obs_dim, const ActionSpace& space, std::uint64_t seed);

  std::unique_ptr<Policy> clone() const override { return std::make_unique<PlanningPolicy>(*this); }
  void save_nets(nn::StateWriter& out) const override { model_.save_coefficients(out); }
  void load_nets(nn::StateReader& in) override { model_.load_coefficients(in); }
  void save_rng(nn::StateWriter& out) const override;
  void load_rng(nn::StateReader& in) override;
  std::vector<const nn::Mlp*> acting_nets() const override { return {}; }
  ExportKind export_kind() const override { return ExportKind::none; }
  int obs_dim() const override { return model_.obs_dim(); }
  ForecastShape forecast_shape() const override;
  double copy_bytes() const override { return memory_bytes(config_, obs_dim(), space_); }
  ActorSlot make_actor_state() const override;
  void reset_actor_state(ActorState& state) const override;

  // The model it plans with; the agent copies its coefficients in to publish.
  LinearPlantModel& model() { return model_; }
  const LinearPlantModel& model() const { return model_; }
  const CemPlanner& planner() const { return planner_; }
  // Takes config's live planning settings (iterations, elites, plan_sigma, comfort_margin,
  // explore_probability) from the next act on; the rest of config must be the policy's own.
  void retune(const MpcConfig& config);
  // The comfort bands as the planner prices them: narrowed by comfort_margin.
  const std::vector<ComfortBand>& planned_bands() const { return bands_; }
  // What the model's copy would hold: for memory estimates.
  static double memory_bytes(const MpcConfig& config, int obs_dim, const ActionSpace& space);

 protected:
  Action act_one(const ActContext& context, ActorSlot& slot) override;

 private:
  void act_rows(const nn::ConstMatrixRef& obs, bool explore, std::int64_t env_steps, std::span<ActorSlot> slots,
                std::vector<Action>& out) override;
  // The action for one preprocessed observation; ahead is the raw forecast (may be empty),
  // steps_left the episode's (0: not known), incumbent the plant's own controller's action
  // (may be null).
  Action decide(std::span<const float> obs, std::span<const double> ahead, bool explore, std::int64_t env_steps,
                std::int64_t steps_left, const Action* incumbent, ActorState& state);
  // The incumbent's candidates: its action held over the horizon, and its action now, then
  // the last plan from the step after this one (when there is one). Throws
  // std::invalid_argument for an action of another space (its continuous values are clipped to the box).
  void add_incumbent_candidates(const Action& incumbent, const std::vector<Action>& last_plan, int horizon,
                                std::vector<std::vector<Action>>& candidates) const;
  Action uniform_action();

  MpcConfig config_;
  ActionSpace space_;
  std::vector<int> exogenous_;
  std::vector<ComfortBand> bands_;  // narrowed by comfort_margin
  LinearPlantModel model_;
  CemPlanner planner_;
  nn::Rng rng_;  // exploration
};

}  // namespace tcrl::agents
