// A model of the plant a session learns from its own transitions: from an observation and
// an action it predicts the next observation (as a change from this one) and the step's
// reward. LinearPlantModel is the control engineer's identification, an ARX-style model
// linear in features of (observation, action), fitted by recursive least squares as each
// transition arrives. Its features are the observation, the action (continuous values and
// the discrete choice one-hot) and their pairwise products, so a valve's effect that
// scales with a temperature, or a set-point's with an opening, is in its class.
//
// The model works on observations as the agents see them (scaled: agents/scaled_feed.h).
// It keeps the running one-step prediction error, measured on each transition before it
// learns from it (prequential), per output. Its predictions use scratch space of its own, so one
// thread at a time may use a model (or its features).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Dense>

#include "agents/action.h"
#include "nn/state_io.h"

namespace tcrl::agents {

// What a planner (agents/planner.h) rolls out: a batch of next observations and rewards.
class PlanningModel {
 public:
  virtual ~PlanningModel() = default;
  virtual int obs_dim() const = 0;
  // Row i of obs (n x obs_dim) with actions[i]: next gets the rows' next observations,
  // reward their rewards. Throws std::invalid_argument on a batch of the wrong shape.
  virtual void predict_batch(const Eigen::MatrixXd& obs, const std::vector<Action>& actions, Eigen::MatrixXd& next,
                             Eigen::VectorXd& reward) const = 0;
};

// A transition as a plant model learns it (the reward's learned part), and its layout in
// checkpoints: each vector with its size first. load_transition throws std::runtime_error
// when a size is not obs_dim's or the space's, or the discrete choice is not one of the space's.
struct PlantTransition {
  std::vector<float> obs;
  Action action;
  float reward = 0;
  std::vector<float> next_obs;
};
void save_transition(nn::StateWriter& out, const PlantTransition& t);
PlantTransition load_transition(nn::StateReader& in, int obs_dim, const ActionSpace& space);

// The features of an (observation, action) pair: 1, s, u, e, s*u, s*e, u*e, where u is
// the continuous action and e the discrete choice one-hot (each product a block of every
// pair of components); at order 3 also each continuous value squared and cubed and the
// triples s*u*e (a pump's cube law; a cooling power, valve times temperature, whose price
// per unit depends on the set-point chosen). Then, for each observation component in
// tariffs, all of those times it (a cost is often a price times an energy, and the energy
// is in the first block).
//
// Of the features gated by the one-hot choice only one choice's are ever nonzero, so each
// choice has its active features (at most a fraction 1/n of the gated ones); predicting
// computes only those.
class PlantFeatures {
 public:
  // order: 2 or 3. Throws std::invalid_argument on a tariff component out of range or
  // another order.
  PlantFeatures(int obs_dim, const ActionSpace& space, std::vector<int> tariffs = {}, int order = 2);
  // How many features such a model has, computed without building it (in double: a wide
  // observation times a wide action overflows an int). The constructor refuses more than
  // kMaxFeatures.
  static double count(int obs_dim, const ActionSpace& space, std::size_t tariffs, int order = 2);
  static constexpr double kMaxFeatures = 8192;  // a covariance of 512 MiB
  int size() const { return base_ * (1 + static_cast<int>(tariffs_.size())); }
  // Writes the features of (obs, action) into out (size() values).
  void fill(std::span<const float> obs, const Action& action, Eigen::Ref<Eigen::VectorXd> out) const;
  // The features that can be nonzero with this discrete choice (-1 without one), in
  // increasing order; active_fill writes their values in that order.
  const std::vector<int>& active(int choice) const { return active_.at(choice < 0 ? 0 : choice); }
  int choices() const { return static_cast<int>(active_.size()); }  // 1 without a discrete choice
  void active_fill(std::span<const float> obs, const Action& action, double* out) const;
  // The first of those, the block before any tariff's products, from a row of doubles
  // (obs_dim values; the action unchecked): predicting with the tariffs folded into the
  // coefficients, when every row of a batch has the same tariff values.
  int active_base_count(int choice) const { return static_cast<int>(active(choice).size() / (1 + tariffs_.size())); }
  void active_base_fill(const double* obs, const Action& action, double* out) const { base_fill(obs, action, out); }
  // Throws std::invalid_argument on an action not of the space.
  void check_action(const Action& action) const;
  // Throws std::invalid_argument on an observation of another size or an action not of the space.
  void check(std::span<const float> obs, const Action& action) const;
  int base_size() const { return base_; }
  const std::vector<int>& tariffs() const { return tariffs_; }

  // Each observation component and continuous action value enters the features normalised,
  // (x - offset) * inverse_scale, so that signals in any units (W next to °C next to a flag)
  // give a well-conditioned fit; the class of functions is the same. Identity until set.
  struct Normalization {
    std::vector<double> obs_offset, obs_inverse_scale;        // obs_dim each
    std::vector<double> action_offset, action_inverse_scale;  // continuous_dim each
  };
  // Throws std::invalid_argument on vectors of the wrong sizes or a scale that is not finite
  // and positive.
  void set_normalization(Normalization normalization);
  const Normalization& normalization() const { return normalization_; }
  // The identity, and the actions' by their box (its middle, its half-width).
  Normalization identity() const;
  static Normalization by_box(int obs_dim, const ActionSpace& space);
  // An observation component as it enters the features.
  double normalized(int component, double value) const {
    return (value - normalization_.obs_offset[component]) * normalization_.obs_inverse_scale[component];
  }

 private:
  // One choice's active base features, in order, written by base_fill.
  std::vector<int> active_base(int choice) const;
  template <class Value>
  int base_fill(const Value* obs, const Action& action, double* out) const;

  int obs_dim_, n_, continuous_, order_;
  int base_;
  std::vector<int> tariffs_;
  Normalization normalization_;
  mutable std::vector<double> normalized_;  // scratch: one row's normalised observation, then its actions
  std::vector<std::vector<int>> active_;  // per choice (one list without a discrete choice)
};

class LinearPlantModel final : public PlanningModel {
 public:
  // forgetting in (0, 1]: each transition's weight shrinks by it per later transition (1:
  // ordinary least squares; below 1 the model follows a plant that drifts). prior: the
  // initial covariance scale of the normalised features (large: the first transitions
  // decide). Throws std::invalid_argument on a value out of range.
  // tariffs, order: as PlantFeatures'.
  // normalize_after: the continuous actions are normalised by their box from the start; the
  // observation components by the mean and spread of the first normalize_after transitions'
  // observations, which the model holds until then and learns at once when it has them (0:
  // not normalised). A component that did not vary is scaled by its size (at least 1).
  LinearPlantModel(int obs_dim, const ActionSpace& space, double forgetting = 1.0, double prior = 1e4,
                   std::vector<int> tariffs = {}, int order = 2, int normalize_after = 0);

  // Learns one transition.
  void learn(std::span<const float> obs, const Action& action, float reward, std::span<const float> next_obs);
  // The predicted next observation (obs_dim values) and reward.
  struct Prediction {
    std::vector<float> next_obs;
    float reward = 0.0f;
  };
  Prediction predict(std::span<const float> obs, const Action& action) const;
  void predict_batch(const Eigen::MatrixXd& obs, const std::vector<Action>& actions, Eigen::MatrixXd& next,
                     Eigen::VectorXd& reward) const override;
  int obs_dim() const override { return obs_dim_; }

  std::int64_t transitions() const { return transitions_; }
  // Root-mean-square one-step error per output (the observation's components, then the
  // reward) over the transitions learned, each measured before it was learned; exponentially
  // weighted with the forgetting factor when it is below 1.
  std::vector<double> one_step_rmse() const;

  // Transitions held until the observations' normalisation is decided.
  std::size_t held() const { return held_.size(); }
  const PlantFeatures::Normalization& normalization() const { return features_.normalization(); }

  // The coefficients, covariance, error sums, normalisation and held transitions, for
  // checkpoints; load_state throws std::runtime_error when the state is of another shape.
  // A state of a format before agents::kFormatModelNormalization has no normalisation: the
  // model keeps the identity, which it learned with.
  void save_state(nn::StateWriter& out) const;
  void load_state(nn::StateReader& in);
  // The coefficients and the normalisation, which is all predicting needs: a planning
  // policy's copy of the model takes them from the learning one (publish), and a kept policy
  // saves them.
  // take_coefficients throws std::invalid_argument on a model of another shape.
  void take_coefficients(const LinearPlantModel& from);
  void save_coefficients(nn::StateWriter& out) const;
  void load_coefficients(nn::StateReader& in);
  // False once a coefficient is inf or NaN.
  bool finite() const { return theta_.allFinite(); }

 private:
  void save_normalization(nn::StateWriter& out) const;
  void load_normalization(nn::StateReader& in);  // the identity before its format
  // Recursive least squares on one transition.
  void fit(std::span<const float> obs, const Action& action, float reward, std::span<const float> next_obs);
  // The observations' normalisation from the held transitions, which are then learned.
  void normalize_and_learn_held();

  int obs_dim_;
  PlantFeatures features_;
  double forgetting_;
  int normalize_after_;
  ActionSpace space_;
  std::vector<PlantTransition> held_;
  Eigen::MatrixXd theta_;       // features x outputs
  Eigen::MatrixXd covariance_;  // features x features
  Eigen::VectorXd squared_error_;
  double error_weight_ = 0.0;
  std::int64_t transitions_ = 0;
  // Scratch.
  mutable Eigen::VectorXd phi_;
  mutable Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> batch_features_;  // a row per sample
  mutable Eigen::MatrixXd batch_out_, active_theta_;
  mutable std::vector<float> row_;
  mutable std::vector<double> obs_row_;
  mutable std::vector<std::vector<Eigen::Index>> rows_of_choice_;
};

}  // namespace tcrl::agents
