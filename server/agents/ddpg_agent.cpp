#include "agents/ddpg_agent.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <tuple>

#include "agents/config_fields.h"
#include "agents/learning_state.h"
#include "agents/random_streams.h"

namespace tcrl::agents {
namespace {

// Output layers start near zero, as in the DDPG paper (Lillicrap et al.).
constexpr float kOutputInitLimit = 3e-3f;

template <class Config>
const Config& validated(const Config& config, int obs_dim, const ActionSpace& action) {
  validate(config);
  validate(action);
  if (obs_dim <= 0) throw ConfigError("obs_dim", "obs_dim = " + std::to_string(obs_dim) + " must be >= 1");
  if (action.has_discrete() || action.continuous_dim() == 0) {
    throw ConfigError("action", "DDPG needs a box action space (low/high) and no discrete part");
  }
  return config;
}

nn::MlpSpec actor_spec(const DdpgConfig& c, int obs_dim, int action_dim) {
  return {obs_dim, c.actor_hidden, action_dim, nn::Activation::relu, nn::Activation::tanh,
          kOutputInitLimit};
}

nn::MlpSpec critic_spec(const DdpgConfig& c, int obs_dim, int action_dim) {
  return {obs_dim + action_dim, c.critic_hidden, 1, nn::Activation::relu,
          nn::Activation::identity, kOutputInitLimit};
}

}  // namespace

struct DdpgAgent::TwinCritic {
  nn::Mlp critic;
  nn::Mlp target;
  nn::Adam adam;
};

double DdpgAgent::memory_bytes(const DdpgConfig& config, int obs_dim, const ActionSpace& action) {
  const int a = action.continuous_dim();
  const nn::MlpSpec actor = actor_spec(config, obs_dim, a), critic = critic_spec(config, obs_dim, a);
  const int critics = config.twin_critic ? 2 : 1;
  return 2 * nn::Mlp::memory_bytes(actor, config.batch) +
         critics * (nn::Mlp::memory_bytes(critic, 2 * config.batch) + nn::Mlp::memory_bytes(critic, config.batch)) +
         nn::Mlp::memory_bytes(actor, Policy::kMaxBatch) +  // the session's published policy
        
         ReplayBuffer::memory_bytes(config.replay_capacity, obs_dim, false, a) +
         sizeof(float) * 2.0 * config.batch * (critic.n_in + obs_dim + 2);  // the mini-batch and the loss buffers
}

double DdpgAgent::step_flops(const DdpgConfig& config, int obs_dim, const ActionSpace& action) {
  const int a = action.continuous_dim();
  const double b = config.batch, critics = config.twin_critic ? 2 : 1;
  const double actor = nn::Mlp::row_multiply_adds(actor_spec(config, obs_dim, a));
  const double critic = nn::Mlp::row_multiply_adds(critic_spec(config, obs_dim, a));
  // Target actor and critics on s'; each critic forward and backward on up to 2b rows (the
  // TC loss's); Q(s, mu(s)) forward and back to the action; the actor forward and backward.
  return 2 * (actor * (b + 3 * b) + critics * critic * (b + 3 * 2 * b) + critic * 2 * b);
}

DdpgAgent::DdpgAgent(std::string algo, const DdpgConfig& config, int obs_dim, const ActionSpace& action,
                     std::uint64_t seed)
    : DdpgAgent(std::move(algo), validated(config, obs_dim, action), std::nullopt, obs_dim, action, seed) {}

DdpgAgent::DdpgAgent(std::string algo, const TcDdpgConfig& config, int obs_dim, const ActionSpace& action,
                     std::uint64_t seed)
    : DdpgAgent(std::move(algo), validated(config, obs_dim, action), config.tc, obs_dim, action, seed) {}

DdpgAgent::DdpgAgent(std::string algo, const DdpgConfig& config, std::optional<TcSettings> tc, int obs_dim,
                     const ActionSpace& action, std::uint64_t seed)
    : OffPolicyAgent(std::move(algo), config, obs_dim, action),
      tc_(tc),
      action_dim_(action.continuous_dim()),
      box_(action),
      init_rng_(stream_rng(seed, RandomStream::init)),
      replay_rng_(stream_rng(seed, RandomStream::replay)),
      target_noise_rng_(stream_rng(seed, RandomStream::target_noise)),
      actor_(actor_spec(config, obs_dim, action_dim_), config.batch, init_rng_),
      critic_(critic_spec(config, obs_dim, action_dim_), 2 * config.batch, init_rng_),
      target_actor_(actor_spec(config, obs_dim, action_dim_), config.batch, init_rng_),
      target_critic_(critic_spec(config, obs_dim, action_dim_), config.batch, init_rng_),
      actor_adam_({config.actor_lr}),
      critic_adam_({config.critic_lr}),
      exploration_(config, action),
      target_action_(config.batch, action_dim_),
      loss_(config.batch, obs_dim, action_dim_),
      critic_target_updater_({config.critic_target, config.target_every, config.tau, tc ? tc->eta : std::nullopt}) {
  target_actor_.copy_weights_from(actor_);
  target_critic_.copy_weights_from(critic_);
  if (config.twin_critic) {
    const nn::MlpSpec spec = critic_spec(config, obs_dim, action_dim_);
    twin_ = std::make_unique<TwinCritic>(TwinCritic{nn::Mlp(spec, 2 * config.batch, init_rng_),
                                                    nn::Mlp(spec, config.batch, init_rng_), nn::Adam({config.critic_lr})});
    twin_->target.copy_weights_from(twin_->critic);
  }
}

DdpgAgent::~DdpgAgent() = default;

std::unique_ptr<Policy> DdpgAgent::make_policy(std::uint64_t seed) const {
  auto policy = std::make_unique<DdpgPolicy>(actor_spec(config_, obs_dim_, action_dim_), exploration_,
                                             action_space_, seed);
  publish(*policy);
  return policy;
}

void DdpgAgent::publish(Policy& policy) const {
  auto& ddpg = dynamic_cast<DdpgPolicy&>(policy);
  ddpg.net().copy_weights_from(actor_);
  ddpg.set_exploration(exploration_);
}

void DdpgAgent::adopt_acting_nets(const Policy& policy) {
  actor_.copy_weights_from(*policy.acting_nets().at(0));
  target_actor_.copy_weights_from(actor_);
}

void DdpgAgent::check_action(const Action& action) const {
  if (static_cast<int>(action.continuous.size()) != action_dim_) {
    throw std::invalid_argument("action has " + std::to_string(action.continuous.size()) + " values, expected " +
                                std::to_string(action_dim_));
  }
}

void DdpgAgent::restart_exploration(std::int64_t from_env_steps) {
  exploration_ = BoxNoise(config_, action_space_, from_env_steps);
}

void DdpgAgent::adopt_learning_rates(const DdpgConfig& next) {
  actor_adam_.set_lr(next.actor_lr);
  critic_adam_.set_lr(next.critic_lr);
  if (twin_) twin_->adam.set_lr(next.critic_lr);
}

void DdpgAgent::add_exploration_stats(AgentStats& stats) const {
  stats.noise_scale = exploration_.scale(0, stats_.env_steps);
  stats.noise_scales.resize(static_cast<std::size_t>(action_dim_));
  for (int d = 0; d < action_dim_; ++d) stats.noise_scales[static_cast<std::size_t>(d)] = exploration_.scale(d, stats_.env_steps);
}

void DdpgAgent::compute_target_actions() {
  target_action_ = target_actor_.forward(batch_.next_obs());
  box_.to_action_units(target_action_);
  if (config_.target_noise > 0.0f) {
    std::normal_distribution<float> normal(0.0f, 1.0f);
    for (Eigen::Index i = 0; i < target_action_.rows(); ++i) {
      for (int j = 0; j < action_dim_; ++j) {
        const float bound = config_.target_noise_clip * box_.half_range[j];
        const float noise = config_.target_noise * box_.half_range[j] * normal(target_noise_rng_);
        target_action_(i, j) += std::clamp(noise, -bound, bound);
      }
    }
  }
  box_.clip(target_action_);
}

bool DdpgAgent::step_critic(nn::Mlp& critic, nn::Adam& adam) {
  if (config_.grad_clip > 0.0f) critic.clip_grad_norm(config_.grad_clip);
  return adam.step(critic);
}

void DdpgAgent::train_step() {
  replay_.sample(config_.batch, replay_rng_, batch_);
  if (next_input_hook_) {
    const Eigen::Index n = batch_.size();
    next_input_hook_(Eigen::Map<nn::Matrix>(batch_.states.data() + batch_.states.cols() * n, n, batch_.states.cols()));
  }
  compute_target_actions();
  const std::optional<float> tc_weight = tc_ ? std::optional<float>(tc_->weight) : std::nullopt;
  LossTerms terms, twin_terms;
  if (twin_) {
    std::tie(terms, twin_terms) = loss_.twin_critics(critic_, target_critic_, twin_->critic, twin_->target, batch_,
                                                     target_action_, config_.gamma, tc_weight);
  } else {
    terms = loss_.critic(critic_, target_critic_, batch_, target_action_, config_.gamma, tc_weight);
  }
  // An overflow must not reach the weights of either critic: Adam also refuses gradients
  // it cannot square.
  bool applied = terms.finite() && (!twin_ || twin_terms.finite());
  if (applied) applied = step_critic(critic_, critic_adam_);
  if (applied && twin_) applied = step_critic(twin_->critic, twin_->adam);
  ++stats_.gradient_steps;
  if (!applied) {
    ++stats_.nonfinite_steps;
    critic_target_updater_.after_step(false, terms.tc, critic_, target_critic_, stats_);
    return;
  }

  // A delayed actor (policy_delay > 1) learns from a critic that has had that many steps
  // to follow the last change of the policy.
  const bool actor_due = stats_.gradient_steps % config_.policy_delay == 0;
  if (actor_due) {
    bool actor_applied = std::isfinite(loss_.actor(actor_, critic_, batch_, box_, config_.bc_weight));
    if (actor_applied) {
      if (config_.grad_clip > 0.0f) actor_.clip_grad_norm(config_.grad_clip);
      actor_applied = actor_adam_.step(actor_);
    }
    if (!actor_applied) ++stats_.nonfinite_steps;
  }

  // The gate reads the worse of the twins' TC terms; both targets follow its decision.
  const float tc_loss = twin_ ? std::max(terms.tc, twin_terms.tc) : terms.tc;
  stats_.last_td_loss = twin_ ? 0.5f * (terms.td + twin_terms.td) : terms.td;
  stats_.last_tc_loss = tc_loss;
  if (actor_due) target_actor_.polyak_from(actor_, config_.tau);
  if (critic_target_updater_.after_step(true, tc_loss, critic_, target_critic_, stats_) && twin_) {
    critic_target_updater_.update(twin_->critic, twin_->target);
  }
}

bool DdpgAgent::nets_finite() const {
  return actor_.weights_finite() && critic_.weights_finite() && target_actor_.weights_finite() &&
         target_critic_.weights_finite() && (!twin_ || (twin_->critic.weights_finite() && twin_->target.weights_finite()));
}

void DdpgAgent::save_head(nn::StateWriter& out) const {
  out.mlp(actor_);
  out.mlp(critic_);
  out.mlp(target_actor_);
  out.mlp(target_critic_);
  out.i64(actor_adam_.steps());
  out.i64(critic_adam_.steps());
  if (twin_) {  // the config, kept with the checkpoint, says whether these are there
    out.mlp(twin_->critic);
    out.mlp(twin_->target);
    out.i64(twin_->adam.steps());
  }
  out.rng(replay_rng_);
  out.rng(target_noise_rng_);
  critic_target_updater_.save(out);
}

void DdpgAgent::load_head(nn::StateReader& in) {
  in.mlp(actor_, "actor");
  in.mlp(critic_, "critic");
  in.mlp(target_actor_, "target actor");
  in.mlp(target_critic_, "target critic");
  actor_adam_.restore_steps(in.i64());
  critic_adam_.restore_steps(in.i64());
  if (twin_) {
    in.mlp(twin_->critic, "twin critic");
    in.mlp(twin_->target, "twin target critic");
    twin_->adam.restore_steps(in.i64());
  }
  in.rng(replay_rng_);
  in.rng(target_noise_rng_);
  critic_target_updater_.load(in);
}

}  // namespace tcrl::agents
