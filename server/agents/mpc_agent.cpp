#include "agents/mpc_agent.h"

#include <cmath>
#include <stdexcept>

#include "agents/config_fields.h"
#include "agents/reconfiguration.h"

namespace tcrl::agents {
namespace {

// At most this many transitions wait for their model update (a session's learner lag is
// far below it); a checkpoint refuses more.
constexpr std::size_t kMaxPending = 1'000'000;

void check_transition(const Transition& t, int obs_dim, const ActionSpace& space) {
  if (static_cast<int>(t.obs.size()) != obs_dim || static_cast<int>(t.next_obs.size()) != obs_dim) {
    throw std::invalid_argument("a transition's observations have " + std::to_string(t.obs.size()) + " and " +
                                std::to_string(t.next_obs.size()) + " values, expected " + std::to_string(obs_dim));
  }
  if (space.has_discrete() && (t.action.discrete < 0 || t.action.discrete >= space.n)) {
    throw std::invalid_argument("a transition's discrete action " + std::to_string(t.action.discrete) +
                                " is outside [0, " + std::to_string(space.n) + ")");
  }
  if (static_cast<int>(t.action.continuous.size()) != space.continuous_dim()) {
    throw std::invalid_argument("a transition's action has " + std::to_string(t.action.continuous.size()) +
                                " continuous values, expected " + std::to_string(space.continuous_dim()));
  }
}

MpcConfig validated(const MpcConfig& config, int obs_dim) {
  validate(config);
  if (obs_dim < 1) throw ConfigError("obs_dim", "obs_dim must be at least 1");
  return config;
}

const PlanningPolicy& planning(const Policy& policy) {
  const auto* p = dynamic_cast<const PlanningPolicy*>(&policy);
  if (p == nullptr) throw std::logic_error("an mpc agent was given another kind of policy");
  return *p;
}

}  // namespace

MpcAgent::MpcAgent(std::string algo, const MpcConfig& config, int obs_dim, const ActionSpace& action,
                   std::uint64_t seed)
    : algo_(std::move(algo)),
      config_(validated(config, obs_dim)),
      obs_dim_(obs_dim),
      space_(action),
      bands_(comfort_bands_of(config)),
      model_(PlanningPolicy(config_, obs_dim, action, seed).model()),  // the policy checks the indices
      horizon_error_(obs_dim, config_.horizon, {config_.exogenous.begin(), config_.exogenous.end()}) {}

double MpcAgent::memory_bytes(const MpcConfig& config, int obs_dim, const ActionSpace& action) {
  const double features = PlantFeatures::count(obs_dim, action, config.tariffs.size(), config.model_order);
  const double model = (features * features + features * (obs_dim + 1)) * sizeof(double);
  return model + 2.0 * PlanningPolicy::memory_bytes(config, obs_dim, action);
}

double MpcAgent::step_flops(const MpcConfig& config, int obs_dim, const ActionSpace& action) {
  const double features = PlantFeatures::count(obs_dim, action, config.tariffs.size(), config.model_order);
  return 4.0 * features * features + 2.0 * features * (obs_dim + 1);
}

std::unique_ptr<Policy> MpcAgent::make_policy(std::uint64_t seed) const {
  auto policy = std::make_unique<PlanningPolicy>(config_, obs_dim_, space_, seed);
  publish(*policy);
  return policy;
}

void MpcAgent::publish(Policy& policy) const {
  auto* p = dynamic_cast<PlanningPolicy*>(&policy);
  if (p == nullptr) throw std::logic_error("an mpc agent was given another kind of policy");
  p->model().take_coefficients(model_);
  p->retune(config_);
}

void MpcAgent::adopt_acting_nets(const Policy& policy) { model_.take_coefficients(planning(policy).model()); }

void MpcAgent::observe(const Transition& t) {
  check_transition(t, obs_dim_, space_);
  ++env_steps_;
  if (!learning_) return;
  const double known = config_.input.reward_scale * comfort_reward(
      bands_, [&](int c) { return t.obs[c]; }, [&](int c) { return t.next_obs[c]; });
  pending_.push_back({{{t.obs.begin(), t.obs.end()},
                       t.action,
                       static_cast<float>(t.reward - known),
                       {t.next_obs.begin(), t.next_obs.end()}},
                      t.terminated || t.truncated});
}

std::int64_t MpcAgent::gradient_steps_due() const { return static_cast<std::int64_t>(pending_.size()); }

Settings MpcAgent::reconfigure(const Settings& changes, std::int64_t) {
  // Only the planner's search settings are live: they take effect at the next publish.
  Reconfiguration<MpcConfig> next = plan_reconfiguration(config_, changes, algo_, "", 0.0f);
  validate(next.config);
  config_ = next.config;
  return next.applied;
}

void MpcAgent::set_learning(bool on) {
  learning_ = on;
  if (!on) pending_.clear();  // transitions seen while off are counted, not learned
}

std::optional<std::string> MpcAgent::offline_refusal() const {
  return "mpc's plant model learns each transition once, as it arrives, by recursive least squares: it keeps no "
         "replay to pass over again";
}

void MpcAgent::owe_gradient_steps(std::int64_t) { throw ConfigError("gradient_steps", *offline_refusal()); }

void MpcAgent::train_step() {
  if (pending_.empty()) throw std::logic_error("mpc has no transition waiting for a model update");
  const Pending& p = pending_.front();
  const PlantTransition& t = p.transition;
  horizon_error_.record(model_, t.obs, t.action, t.reward, t.next_obs, p.ends_episode);
  model_.learn(t.obs, t.action, t.reward, t.next_obs);
  pending_.pop_front();
  ++updates_;
}

AgentStats MpcAgent::stats() const {
  AgentStats s;
  s.env_steps = env_steps_;
  s.gradient_steps = updates_;
  s.gradient_steps_owed = gradient_steps_due();
  s.learning = learning_;
  s.model_rmse = model_.one_step_rmse();
  s.model_horizon_rmse = horizon_error_.rmse();
  s.model_horizon = horizon_error_.horizon();
  s.model_horizon_windows = horizon_error_.windows();
  return s;
}

void MpcAgent::save_state(nn::StateWriter& out) const {
  model_.save_state(out);
  out.i64(env_steps_);
  out.i64(updates_);
  out.u64(learning_ ? 1 : 0);
  out.u64(pending_.size());
  for (const Pending& p : pending_) save_transition(out, p.transition);
}

void MpcAgent::load_state(nn::StateReader& in) {
  model_.load_state(in);
  env_steps_ = in.i64();
  updates_ = in.i64();
  learning_ = in.u64() != 0;
  if (env_steps_ < 0 || updates_ < 0) throw std::runtime_error("checkpoint's mpc counts are negative");
  const std::uint64_t n = in.u64();
  if (n > kMaxPending) throw std::runtime_error("checkpoint's mpc holds " + std::to_string(n) + " waiting transitions");
  pending_.clear();
  for (std::uint64_t i = 0; i < n; ++i) {
    // ends_episode is not kept: a window measured across it after a restore is off once.
    Pending p{load_transition(in, obs_dim_, space_), false};
    pending_.push_back(std::move(p));
  }
  horizon_error_.restart();  // not in checkpoints
}

}  // namespace tcrl::agents
