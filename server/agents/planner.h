// Receding-horizon planning with a plant model (agents/plant_model.h): the
// cross-entropy method over action sequences. Each step of a sequence has a discrete choice
// (a categorical distribution per step) and continuous values (a Gaussian per step and
// dimension, clipped to the box). Each iteration draws samples, rolls them out through the
// model with the forecast written over the exogenous components, and refits the
// distributions to the best (the elites). The candidates a caller passes (the incumbent's
// actions, the last plan shifted by one step) are rolled out in every iteration too, so the
// plan is never worse, by the model, than they are. So is a plan by fitted value iteration,
// when the settings ask for one. The first candidate is the warm start:
// the first draw centres on it. With move blocking, a sampled action is held for a block of
// steps, as MPC practice does on long horizons. The plan returned is the best sequence
// rolled out; the caller applies its first action and plans again at the next step.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include <Eigen/Dense>

#include "agents/action.h"
#include "agents/plant_model.h"
#include "nn/rng.h"

namespace tcrl::agents {

struct PlannerSettings {
  int horizon = 32;         // steps planned at most
  int samples = 256;        // sequences per iteration, candidates included
  int iterations = 4;
  int elites = 32;          // the best sequences each refit uses
  double sigma = 0.5;       // the first iteration's spread, in half-ranges of the box
  double min_sigma = 0.05;  // in half-ranges: the spread never collapses below it
  double min_probability = 0.02;  // of each discrete choice, so no choice is ruled out for good
  int block = 1;            // steps a sampled action is held (move blocking): fewer decisions on long horizons
  double warm_probability = 0.5;  // the first draw's probability of the warm start's discrete choice
  // After the sampling, sweeps of block-wise local search on the best sequence: each block's
  // other discrete choices, and each continuous value at its bounds and a step either side
  // (a quarter half-range, halved every sweep), kept where the model says they are better.
  int refine_sweeps = 0;
  // After the first iteration, a plan by fitted value iteration over the states that many of
  // its rollouts visited (agents/value_sequence.h) is rolled out and joins the candidates;
  // 0: none. Its action grid takes value_levels values per continuous dimension.
  int value_states = 0;
  int value_levels = 3;
};

// What one plan starts from.
struct PlanRequest {
  std::span<const float> obs;     // as the model sees it
  int horizon = 0;                // steps to plan, 1 to settings.horizon (fewer near an episode's end)
  std::span<const int> exogenous; // the observation components the forecast gives
  // forecast[k]: those components' values in the observation k + 1 steps ahead; at least
  // horizon - 1 rows when exogenous is not empty (the last step's next observation is unused).
  std::span<const std::vector<float>> forecast;
  std::vector<std::vector<Action>> candidates;  // whole sequences to roll out as they are
  // The part of the reward the user wrote down, when the model learned only the rest: it
  // adds each row's known reward for the step from that row of start to that row of next
  // (n x obs_dim each) to reward.
  std::function<void(const Eigen::MatrixXd& start, const Eigen::MatrixXd& next, Eigen::VectorXd& reward)> known_reward;
};

// One step of a plan by the model: from each row of start (n x obs_dim) with its action,
// next gets the model's next observation with the forecast's row k written over the
// exogenous components (unless k is the plan's last step), and reward the model's reward
// plus the known reward.
void predict_step(const PlanningModel& model, const PlanRequest& request, int k, const Eigen::MatrixXd& start,
                  const std::vector<Action>& actions, Eigen::MatrixXd& next, Eigen::VectorXd& reward);

struct Plan {
  std::vector<Action> actions;  // horizon actions, the first to apply now (always some)
  double value = 0;             // the model's summed reward over them; -inf when no rollout stayed finite
};

class CemPlanner {
 public:
  // Throws std::invalid_argument on settings out of range.
  CemPlanner(const ActionSpace& space, const PlannerSettings& settings, std::uint64_t seed);
  const PlannerSettings& settings() const { return settings_; }
  // Takes new settings from the next plan on: those that leave its buffers' sizes as they
  // are (iterations, elites, the spreads, the probabilities). Throws std::invalid_argument
  // for any other change, or settings out of range.
  void retune(const PlannerSettings& settings);
  // The most sequences it rolls out together (the sampling's or a refining sweep's), for
  // memory estimates.
  static int max_sequences(const ActionSpace& space, const PlannerSettings& settings);
  // Its generator, for checkpoints.
  const nn::Rng& rng() const { return rng_; }
  nn::Rng& rng() { return rng_; }
  // Throws std::invalid_argument on a request of the wrong shape.
  Plan plan(const PlanningModel& model, const PlanRequest& request);

 private:
  // Throws std::invalid_argument on settings out of range.
  static void check_settings(const ActionSpace& space, const PlannerSettings& settings);
  void check(const PlanningModel& model, const PlanRequest& request) const;
  // The model's summed reward of each of the first n sequences_ (horizon steps each).
  // With visited, it also keeps the states that rollouts first_visited .. + visited_rows - 1
  // were in at the start of each step (one matrix per step); with before, the first
  // rollout's return before each step.
  void roll_out(const PlanningModel& model, const PlanRequest& request, int horizon, int n,
                std::vector<Eigen::MatrixXd>* visited = nullptr, int first_visited = 0, int visited_rows = 0,
                std::vector<double>* before = nullptr);
  // The same for the first blocks.size() sequences, each the same as a sequence traced into
  // along_states_ and along_before_ (by roll_out) before its block blocks[i] (nondecreasing):
  // each is rolled out from that sequence's state there, with its return before it, so only
  // the tails are predicted.
  void roll_out_tails(const PlanningModel& model, const PlanRequest& request, std::span<const int> blocks);
  // Rolls out the value plan over visited_, keeps it as best when it is better, and adds it
  // to the candidates.
  void add_value_plan(const PlanningModel& model, const PlanRequest& request, Plan& best,
                      std::vector<std::vector<Action>>& candidates);
  // Local search around best (refine_sweeps of it).
  void refine(const PlanningModel& model, const PlanRequest& request, Plan& best);

  ActionSpace space_;
  PlannerSettings settings_;
  nn::Rng rng_;
  std::vector<std::vector<Action>> sequences_;  // samples x horizon
  std::vector<Eigen::MatrixXd> visited_;        // per step: the first iteration's states, for the value plan
  Eigen::VectorXd returns_;
  Eigen::MatrixXd obs_, next_, tail_obs_;
  std::vector<Eigen::MatrixXd> along_states_;  // a refining sweep's best sequence: its state at each step
  std::vector<double> along_before_;           // and its return before it
  Eigen::VectorXd reward_;
  std::vector<Action> step_actions_;
};

}  // namespace tcrl::agents
