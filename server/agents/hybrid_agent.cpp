#include "agents/hybrid_agent.h"

#include <algorithm>
#include <stdexcept>

#include "agents/config_fields.h"
#include "agents/random_streams.h"

namespace tcrl::agents {
namespace {

// The DDPG head's input: the observation, then the discrete choice one-hot when conditioned.
void continuous_input(std::span<const float> obs, int choice, bool condition, int n, std::vector<float>& out) {
  out.assign(obs.begin(), obs.end());
  if (!condition) return;
  out.resize(obs.size() + static_cast<std::size_t>(n), 0.0f);
  out[obs.size() + static_cast<std::size_t>(choice)] = 1.0f;
}

// Acting: the DQN head's choices, then the DDPG head's box actions given them, for all
// rows at once. The heads' generators are their own; preprocessing happens once, here. A
// stream's state is the DDPG head's.
class HybridPolicy final : public Policy {
 public:
  HybridPolicy(std::unique_ptr<Policy> discrete, std::unique_ptr<Policy> continuous, bool condition, int n)
      : discrete_(std::move(discrete)), continuous_(std::move(continuous)), condition_(condition), n_(n) {}

  int obs_dim() const override { return discrete_->obs_dim(); }
  ExportKind export_kind() const override { return ExportKind::hybrid; }
  std::unique_ptr<Policy> clone() const override {
    auto copy = std::make_unique<HybridPolicy>(discrete_->clone(), continuous_->clone(), condition_, n_);
    copy->set_input_scaler(input_scaler());
    return copy;
  }
  void save_nets(nn::StateWriter& out) const override {
    discrete_->save_nets(out);
    continuous_->save_nets(out);
  }
  void load_nets(nn::StateReader& in) override {
    discrete_->load_nets(in);
    continuous_->load_nets(in);
  }
  void save_rng(nn::StateWriter& out) const override {
    discrete_->save_rng(out);
    continuous_->save_rng(out);
  }
  void load_rng(nn::StateReader& in) override {
    discrete_->load_rng(in);
    continuous_->load_rng(in);
  }

  std::vector<const nn::Mlp*> acting_nets() const override {
    return {discrete_->acting_nets().front(), continuous_->acting_nets().front()};
  }
  Policy& discrete() { return *discrete_; }
  Policy& continuous() { return *continuous_; }
  const Policy& discrete() const { return *discrete_; }
  const Policy& continuous() const { return *continuous_; }

  ActorSlot make_actor_state() const override { return continuous_->make_actor_state(); }
  void reset_actor_state(ActorState& state) const override { continuous_->reset_actor_state(state); }

 private:
  void act_rows(const nn::ConstMatrixRef& obs, bool explore, std::int64_t env_steps, std::span<ActorSlot> slots,
                std::vector<Action>& out) override {
    const std::vector<Action> choices = discrete_->act_preprocessed(obs, explore, env_steps, slots);
    input_.resize(obs.rows(), continuous_->obs_dim());
    input_.leftCols(obs.cols()) = obs;
    if (condition_) {
      input_.rightCols(n_).setZero();
      for (Eigen::Index i = 0; i < obs.rows(); ++i) input_(i, obs.cols() + choices[i].discrete) = 1.0f;
    }
    const std::vector<Action> boxes = continuous_->act_preprocessed(input_, explore, env_steps, slots);
    for (Eigen::Index i = 0; i < obs.rows(); ++i) out.push_back({choices[i].discrete, boxes[i].continuous});
  }

  std::unique_ptr<Policy> discrete_, continuous_;
  bool condition_;
  int n_;
  nn::Matrix input_;  // the DDPG head's rows
};

void check_space(const ActionSpace& action) {
  validate(action);
  if (!action.has_discrete() || action.continuous_dim() == 0) {
    throw ConfigError("action", "a hybrid agent needs an action space with both n and low/high");
  }
}

}  // namespace

HybridAgent::HybridAgent(std::string algo, const HybridConfig& config, int obs_dim, const ActionSpace& action,
                         std::uint64_t seed)
    : HybridAgent(config, std::move(algo), obs_dim, action, seed) {}

HybridAgent::HybridAgent(std::string algo, const TcHybridConfig& config, int obs_dim, const ActionSpace& action,
                         std::uint64_t seed)
    : HybridAgent(config, std::move(algo), obs_dim, action, seed) {}

template <class Config>
HybridAgent::HybridAgent(const Config& config, std::string algo, int obs_dim, const ActionSpace& action,
                         std::uint64_t seed)
    : algo_(std::move(algo)), obs_dim_(obs_dim), space_(action), input_(config.input),
      condition_(config.condition_on_discrete) {
  validate(config);
  check_space(action);
  discrete_ = std::make_unique<DqnAgent>(algo_, config.discrete, obs_dim, ActionSpace::discrete(action.n), seed);
  continuous_ = std::make_unique<DdpgAgent>(algo_, config.continuous, continuous_obs_dim(condition_, obs_dim, action),
                                            box_of(action), stream_seed(seed, RandomStream::hybrid_box));
  if (condition_ && config.relabel_next_choice) {
    continuous_->set_next_input_hook([this](Eigen::Map<nn::Matrix> next) { relabel(next); });
  }
}

void HybridAgent::relabel(Eigen::Map<nn::Matrix> next) {
  discrete_->greedy_actions(next.leftCols(obs_dim_), next_choices_);
  next.rightCols(space_.n).setZero();
  for (Eigen::Index i = 0; i < next.rows(); ++i) next(i, obs_dim_ + next_choices_[static_cast<std::size_t>(i)]) = 1.0f;
}

std::unique_ptr<Policy> HybridAgent::make_policy(std::uint64_t seed) const {
  return std::make_unique<HybridPolicy>(discrete_->make_policy(seed),
                                        continuous_->make_policy(stream_seed(seed, RandomStream::hybrid_box)),
                                        condition_, space_.n);
}

int HybridAgent::learning_starts() const {
  return std::min(discrete_->learning_starts(), continuous_->learning_starts());
}

void HybridAgent::publish(Policy& policy) const {
  auto& hybrid = dynamic_cast<HybridPolicy&>(policy);
  discrete_->publish(hybrid.discrete());
  continuous_->publish(hybrid.continuous());
}

void HybridAgent::adopt_acting_nets(const Policy& policy) {
  const auto& hybrid = dynamic_cast<const HybridPolicy&>(policy);
  discrete_->adopt_acting_nets(hybrid.discrete());
  continuous_->adopt_acting_nets(hybrid.continuous());
}

void HybridAgent::observe(const Transition& t) {
  if (t.action.discrete < 0 || t.action.discrete >= space_.n ||
      static_cast<int>(t.action.continuous.size()) != space_.continuous_dim()) {
    throw std::invalid_argument("a hybrid transition needs a discrete index in 0.." + std::to_string(space_.n - 1) +
                                " and " + std::to_string(space_.continuous_dim()) + " continuous values");
  }
  discrete_->observe({t.obs, Action{t.action.discrete, {}}, t.reward, t.next_obs, t.terminated, t.truncated});
  // At s' the DDPG head will act given the DQN head's choice there: its greedy one.
  const int next_choice = condition_ ? discrete_->greedy_action(t.next_obs) : 0;
  continuous_input(t.obs, t.action.discrete, condition_, space_.n, c_obs_);
  continuous_input(t.next_obs, next_choice, condition_, space_.n, c_next_obs_);
  continuous_->observe({c_obs_, Action{-1, t.action.continuous}, t.reward, c_next_obs_, t.terminated, t.truncated});
}

std::int64_t HybridAgent::gradient_steps_due() const {
  return discrete_->gradient_steps_due() + continuous_->gradient_steps_due();
}

Settings HybridAgent::reconfigure(const Settings& changes, std::int64_t env_steps) {
  Settings for_discrete, for_continuous;
  for (const auto& [name, value] : changes) {
    if (const auto own = head_setting(kDiscreteHead, name)) {
      for_discrete[*own] = value;
    } else if (const auto own = head_setting(kContinuousHead, name)) {
      for_continuous[*own] = value;
    } else {
      throw ConfigError(name, name + " cannot change on a live session: a hybrid session's live settings are its "
                                     "heads' (" + kDiscreteHead.prefix + "..., " + kContinuousHead.prefix + "...)");
    }
  }
  // Both heads are checked before either changes.
  const auto discrete_plan = discrete_->plan(for_discrete, env_steps);
  const auto continuous_plan = continuous_->plan(for_continuous, env_steps);
  if (!for_discrete.empty()) discrete_->adopt(discrete_plan, env_steps);
  if (!for_continuous.empty()) continuous_->adopt(continuous_plan, env_steps);
  Settings applied;
  for (const auto& [name, value] : discrete_plan.applied) applied[kDiscreteHead.prefix + name] = value;
  for (const auto& [name, value] : continuous_plan.applied) applied[kContinuousHead.prefix + name] = value;
  return applied;
}

void HybridAgent::owe_gradient_steps(std::int64_t steps) {
  discrete_->owe_gradient_steps(steps);
  continuous_->owe_gradient_steps(steps);
}

void HybridAgent::set_learning(bool on) {
  discrete_->set_learning(on);
  continuous_->set_learning(on);
}

void HybridAgent::train_step() {
  if (discrete_->gradient_steps_due() > 0) {
    discrete_->train_step();
  } else {
    continuous_->train_step();
  }
}

AgentStats HybridAgent::stats() const {
  const AgentStats q = discrete_->stats(), c = continuous_->stats();
  AgentStats s;
  s.env_steps = q.env_steps;
  s.gradient_steps = q.gradient_steps + c.gradient_steps;
  s.gradient_steps_owed = q.gradient_steps_owed + c.gradient_steps_owed;
  s.target_updates = q.target_updates + c.target_updates;
  s.skipped_target_updates = q.skipped_target_updates + c.skipped_target_updates;
  s.nonfinite_steps = q.nonfinite_steps + c.nonfinite_steps;
  s.last_td_loss = q.last_td_loss + c.last_td_loss;  // the two heads' TD losses, summed
  s.last_tc_loss = q.last_tc_loss + c.last_tc_loss;
  s.epsilon = q.epsilon;
  s.noise_scale = c.noise_scale;
  s.noise_scales = c.noise_scales;
  s.replay_size = q.replay_size;  // each head keeps the same transitions
  s.learning = q.learning;        // switched for both together
  return s;
}

bool HybridAgent::nets_finite() const { return discrete_->nets_finite() && continuous_->nets_finite(); }

void HybridAgent::save_state(nn::StateWriter& out) const {
  discrete_->save_state(out);
  continuous_->save_state(out);
}

void HybridAgent::load_state(nn::StateReader& in) {
  discrete_->load_state(in);
  continuous_->load_state(in);
}

}  // namespace tcrl::agents
