#include "agents/config_fields.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include "agents/input_scaler.h"

namespace tcrl::agents {
namespace {

// The largest exploration noise scale, in half-ranges of the action box (start and end alike).
constexpr double kMaxNoiseSigma = 1e3;

// Why the fixed settings that are not part of the learning rule are fixed.
const std::string kFixedNets = "the nets, their targets and the optimiser's moments were built with these widths";
const std::string kFixedReplay = "the replay buffer was allocated for this many transitions and holds the session's data";
const std::string kFixedBatch = "the mini-batch and loss buffers were allocated for it";
const std::string kFixedInput =
    "the replay buffer holds transitions scaled with it, and the nets learned on them: a change would mix two scales";
const std::string kFixedStart =
    "it only decides when learning begins; `learning` and updates_per_step control a live session's learning";
const std::string kFixedNoiseKind =
    "it is the kind of exploration process the actor streams run; noise_sigma and its schedule (noise_sigma_end, "
    "noise_decay_steps) set its size and can change";

const std::vector<std::pair<std::string, TargetUpdate>> kTargetUpdates = {
    {"hard", TargetUpdate::hard}, {"polyak", TargetUpdate::polyak}, {"episode", TargetUpdate::episode}};

// The rows DQN and DDPG share, written once: the replay buffer and the update schedule
// (a DDPG session's learning_starts also acts uniformly at random, which its help says)...
template <class Config>
void add_replay_fields(std::vector<ConfigField>& fields, Config& c, const std::string& learning_starts_help) {
  fields.insert(fields.end(), {
      int_field("batch", c.batch, 1, 4096, "transitions per gradient step").fixed_by(kFixedBatch),
      float_field("gamma", c.gamma, 0, 1, false, "discount factor"),
      int_field("replay_capacity", c.replay_capacity, 1, 10'000'000, "transitions the replay buffer keeps")
          .fixed_by(kFixedReplay),
      int_field("learning_starts", c.learning_starts, 0, 1'000'000'000, learning_starts_help).fixed_by(kFixedStart),
      float_field("updates_per_step", c.updates_per_step, 0, 64, true, "gradient steps per env step")
          .changes_live(LiveSetting::update_ratio),
  });
}

// ... and how a gradient step is guarded and what a time limit means.
template <class Config>
void add_step_fields(std::vector<ConfigField>& fields, Config& c) {
  fields.insert(fields.end(), {
      float_field("grad_clip", c.grad_clip, 0, 1e6, false, "max gradient L2 norm, 0 = off"),
      bool_field("bootstrap_truncated", c.bootstrap_truncated,
                 "a time-limit end (truncated) bootstraps from the next state; false stores it as terminal"),
  });
}

void add_tc_fields(std::vector<ConfigField>& fields, TcSettings& tc) {
  fields.push_back(float_field("tc_weight", tc.weight, 0, 1e6, false,
                               "lambda, the weight of the temporal-consistency loss"));
  fields.push_back(optional_float_field(
      "tc_eta", tc.eta, "target update gate: update only when L_TC <= tc_eta"));
}

// Pairs of fields that must agree; checked after each field's own range.
std::optional<std::string> check_consistency(int batch, int replay_capacity) {
  if (batch > replay_capacity) {
    return "batch = " + std::to_string(batch) + " is larger than replay_capacity = " +
           std::to_string(replay_capacity);
  }
  return std::nullopt;
}

// The hybrid's heads, each under its prefix, then the input scaling they share.
template <class Q, class C>
ConsistencyError hybrid_consistency_error(const HybridConfigOf<Q, C>& c) {
  for (auto [head, error] : {std::pair{kDiscreteHead, consistency_error(c.discrete)},
                             std::pair{kContinuousHead, consistency_error(c.continuous)}}) {
    if (error) return std::pair{std::string(head.prefix) + error->first, error->second};
  }
  return input_error(c.input);
}

// A head's fields under its prefix, without the input fields (the hybrid has them once).
template <class Head>
void add_head_fields(std::vector<ConfigField>& fields, Head& head, const HybridHead& names) {
  InputConfig unused;
  std::vector<ConfigField> input;
  add_input_fields(input, unused);
  for (ConfigField& field : config_fields(head)) {
    const bool is_input =
        std::any_of(input.begin(), input.end(), [&](const ConfigField& f) { return f.name == field.name; });
    if (is_input) continue;
    field.name = std::string(names.prefix) + field.name;
    field.help = std::string(names.label) + ": " + field.help;
    fields.push_back(std::move(field));
  }
}

template <class Q, class C>
std::vector<ConfigField> hybrid_fields(HybridConfigOf<Q, C>& c) {
  std::vector<ConfigField> fields;
  add_head_fields(fields, c.discrete, kDiscreteHead);
  add_head_fields(fields, c.continuous, kContinuousHead);
  fields.push_back(bool_field("condition_on_discrete", c.condition_on_discrete,
                              "the DDPG head's actor and critic also see the discrete choice, one-hot")
                       .fixed_by("the DDPG head's input width depends on it"));
  fields.push_back(bool_field("relabel_next_choice", c.relabel_next_choice,
                              "conditioned: the DDPG head's targets take the DQN head's greedy choice at s' as it "
                              "is at each gradient step, not as it was when the transition was stored")
                       .fixed_by("it is part of the learning rule the DDPG head's critic was trained with"));
  add_input_fields(fields, c.input);
  return fields;
}

}  // namespace

void add_input_fields(std::vector<ConfigField>& fields, InputConfig& input) {
  const std::size_t first = fields.size();
  fields.push_back(enum_field<ObsScaling>(
      "obs_scaling", input.obs_scaling,
      {{obs_scaling_name(ObsScaling::automatic), ObsScaling::automatic},
       {obs_scaling_name(ObsScaling::none), ObsScaling::none},
       {obs_scaling_name(ObsScaling::running), ObsScaling::running},
       {obs_scaling_name(ObsScaling::range), ObsScaling::range}},
      "how raw observations are scaled before the nets: running (mean and std of what the session saw before "
      "learning started, then held), range (obs_low..obs_high to [-1, 1]), none, or auto (running when an "
      "observation before learning started was beyond +-10, else none)"));
  fields.push_back(numbers_field("obs_low", input.obs_low, "obs_scaling range: each signal's low end (obs_dim values)"));
  fields.push_back(numbers_field("obs_high", input.obs_high, "obs_scaling range: each signal's high end (obs_dim values)"));
  fields.push_back(float_field("obs_clip", input.obs_clip, 0, 1e6, true,
                               "scaled observations are clipped to [-obs_clip, obs_clip]"));
  fields.push_back(int_field("obs_freeze_after", input.obs_freeze_after, 0, 2'000'000'000,
                             "obs_scaling running: the statistics stop changing after this many observations, 0 = when "
                             "learning starts"));
  fields.push_back(float_field("reward_scale", input.reward_scale, 0, 1e30, true,
                               "rewards are multiplied by this before learning (returns are reported unscaled)"));
  fields.push_back(enum_field<RewardScaling>(
      "reward_scaling", input.reward_scaling,
      {{reward_scaling_name(RewardScaling::automatic), RewardScaling::automatic},
       {reward_scaling_name(RewardScaling::fixed), RewardScaling::fixed},
       {reward_scaling_name(RewardScaling::warmup), RewardScaling::warmup}},
      "fixed (rewards times reward_scale), warmup (also divided by the root mean square of those before learning "
      "started) or auto (warmup when one of those was beyond +-100, else fixed)"));
  for (std::size_t i = first; i < fields.size(); ++i) fields[i].fixed_because = kFixedInput;
}

// What is wrong with an input config on its own (its sizes against obs_dim are checked by
// the InputScaler that uses it).
ConsistencyError input_error(const InputConfig& input) {
  const bool range = input.obs_scaling == ObsScaling::range;
  if (!range && (!input.obs_low.empty() || !input.obs_high.empty())) {
    return std::pair{std::string("obs_low"), std::string("obs_low and obs_high apply to obs_scaling range only")};
  }
  if (!range) return std::nullopt;
  if (input.obs_low.empty() || input.obs_low.size() != input.obs_high.size()) {
    return std::pair{std::string("obs_low"), "obs_scaling range needs obs_low and obs_high of obs_dim values each, got " +
                                                 std::to_string(input.obs_low.size()) + " and " +
                                                 std::to_string(input.obs_high.size())};
  }
  for (std::size_t i = 0; i < input.obs_low.size(); ++i) {
    if (!(input.obs_low[i] < input.obs_high[i])) {
      return std::pair{std::string("obs_low"), "obs_low[" + std::to_string(i) + "] = " + number_text(input.obs_low[i]) +
                                                   " is not below obs_high[" + std::to_string(i) +
                                                   "] = " + number_text(input.obs_high[i])};
    }
  }
  return std::nullopt;
}


std::vector<ConfigField> config_fields(DqnConfig& c) {
  std::vector<ConfigField> fields = {
      widths_field("hidden", c.hidden, "hidden layer widths of the Q-network (ReLU)").fixed_by(kFixedNets),
      float_field("lr", c.lr, 0, 1, true, "Adam learning rate").changes_live(LiveSetting::learning_rate),
  };
  add_replay_fields(fields, c, "env steps before learning starts");
  fields.insert(fields.end(), {
      float_field("eps_start", c.eps_start, 0, 1, false, "initial exploration epsilon")
          .changes_live(LiveSetting::exploration),
      float_field("eps_end", c.eps_end, 0, 1, false, "final exploration epsilon").changes_live(LiveSetting::exploration),
      int_field("eps_decay_steps", c.eps_decay_steps, 0, 1'000'000'000, "env steps of linear epsilon decay")
          .changes_live(LiveSetting::exploration),
      enum_field<EpsilonSchedule>("eps_schedule", c.eps_schedule,
                                  {{"linear", EpsilonSchedule::linear}, {"exponential", EpsilonSchedule::exponential}},
                                  "epsilon schedule: linear over eps_decay_steps, or multiplied by eps_decay per env step")
          .changes_live(LiveSetting::exploration),
      float_field("eps_decay", c.eps_decay, 0, 1, true, "epsilon factor per env step (eps_schedule exponential)")
          .changes_live(LiveSetting::exploration),
      enum_field<nn::LossKind>("loss", c.loss, {{"huber", nn::LossKind::huber}, {"mse", nn::LossKind::mse}},
                               "TD loss"),
      float_field("huber_delta", c.huber_delta, 0, 1e6, true, "Huber loss threshold"),
      enum_field<TargetUpdate>("target_update", c.target_update, kTargetUpdates,
                               "target network update rule (episode: a hard copy after each episode end)"),
      int_field("target_every", c.target_every, 1, 1'000'000'000, "gradient steps between hard target copies"),
      float_field("tau", c.tau, 0, 1, true, "Polyak rate of the target network"),
      bool_field("double_dqn", c.double_dqn, "double DQN targets"),
      float_field("bc_weight", c.bc_weight, 0, 1e3, false,
                  "behaviour cloning: weight of a large-margin term that keeps the replay's actions ahead of "
                  "the others by bc_margin (DQfD); for learning from an incumbent's actions (shadow mode, "
                  "imported history); 0 = off")
          .changes_live(LiveSetting::learning_rate),
      float_field("bc_margin", c.bc_margin, 0, 1e6, false, "the large margin of bc_weight, in Q-value units")
          .changes_live(LiveSetting::learning_rate),
  });
  add_step_fields(fields, c);
  add_input_fields(fields, c.input);
  return fields;
}

std::vector<ConfigField> config_fields(TcDqnConfig& c) {
  auto fields = config_fields(static_cast<DqnConfig&>(c));
  add_tc_fields(fields, c.tc);
  return fields;
}

std::vector<ConfigField> config_fields(DdpgConfig& c) {
  std::vector<ConfigField> fields = {
      widths_field("actor_hidden", c.actor_hidden, "hidden layer widths of the actor (ReLU)").fixed_by(kFixedNets),
      widths_field("critic_hidden", c.critic_hidden, "hidden layer widths of the critic (ReLU)").fixed_by(kFixedNets),
      float_field("actor_lr", c.actor_lr, 0, 1, true, "Adam learning rate of the actor")
          .changes_live(LiveSetting::learning_rate),
      float_field("critic_lr", c.critic_lr, 0, 1, true, "Adam learning rate of the critic")
          .changes_live(LiveSetting::learning_rate),
  };
  add_replay_fields(fields, c, "env steps of uniform random actions before learning starts");
  fields.insert(fields.end(), {
      enum_field<NoiseKind>("noise", c.noise,
                            {{"gaussian", NoiseKind::gaussian}, {"ou", NoiseKind::ornstein_uhlenbeck}},
                            "exploration noise")
          .fixed_by(kFixedNoiseKind),
      float_field("noise_sigma", c.noise_sigma, 0, kMaxNoiseSigma, false, "exploration noise scale, in half-ranges")
          .changes_live(LiveSetting::exploration),
      optional_float_field("noise_sigma_end", c.noise_sigma_end,
                           "noise scale reached linearly over noise_decay_steps env steps; none = constant noise_sigma",
                           kMaxNoiseSigma)
          .changes_live(LiveSetting::exploration),
      int_field("noise_decay_steps", c.noise_decay_steps, 0, 1'000'000'000,
                "env steps of linear noise decay (with noise_sigma_end)")
          .changes_live(LiveSetting::exploration),
      float_field("ou_theta", c.ou_theta, 0, 1e3, false, "Ornstein-Uhlenbeck mean reversion rate")
          .fixed_by(kFixedNoiseKind),
      float_field("ou_dt", c.ou_dt, 0, 1e3, true, "Ornstein-Uhlenbeck time step").fixed_by(kFixedNoiseKind),
      float_field("tau", c.tau, 0, 1, true, "Polyak rate of the target networks"),
      enum_field<TargetUpdate>("critic_target", c.critic_target, kTargetUpdates,
                               "critic target update rule (episode: a hard copy after each episode end)"),
      int_field("target_every", c.target_every, 1, 1'000'000'000, "gradient steps between hard critic copies"),
      float_field("target_noise", c.target_noise, 0, 1e3, false, "target-action noise sigma, in half-ranges"),
      float_field("target_noise_clip", c.target_noise_clip, 0, 1e3, false,
                  "target-action noise clip, in half-ranges"),
      bool_field("twin_critic", c.twin_critic,
                 "clipped double-Q: two critics learn from the smaller of their two target values"),
      int_field("policy_delay", c.policy_delay, 1, 1000,
                "the actor and its target learn on every policy_delay-th gradient step only (TD3: 2)"),
      float_field("bc_weight", c.bc_weight, 0, 1e3, false,
                  "behaviour cloning (TD3+BC): the actor also minimises bc_weight times the squared distance, "
                  "in half-ranges, of its action to the replay's, against the critic's value over its mean "
                  "magnitude; for learning from an incumbent's actions (shadow mode, imported history); 0 = off")
          .changes_live(LiveSetting::learning_rate),
  });
  add_step_fields(fields, c);
  add_input_fields(fields, c.input);
  return fields;
}

std::vector<ConfigField> config_fields(TcDdpgConfig& c) {
  auto fields = config_fields(static_cast<DdpgConfig&>(c));
  add_tc_fields(fields, c.tc);
  return fields;
}

std::vector<ConfigField> config_fields(HybridConfig& c) { return hybrid_fields(c); }
std::vector<ConfigField> config_fields(TcHybridConfig& c) { return hybrid_fields(c); }

ConsistencyError consistency_error(const DqnConfig& c) {
  if (auto e = check_consistency(c.batch, c.replay_capacity)) return std::pair{std::string("batch"), *e};
  if (auto e = input_error(c.input)) return e;
  if (c.eps_end > c.eps_start) {
    return std::pair{std::string("eps_end"),
                     "eps_end = " + number_text(c.eps_end) + " is above eps_start = " + number_text(c.eps_start)};
  }
  return std::nullopt;
}

ConsistencyError consistency_error(const DdpgConfig& c) {
  if (auto e = check_consistency(c.batch, c.replay_capacity)) return std::pair{std::string("batch"), *e};
  if (auto e = input_error(c.input)) return e;
  // The OU step x <- (1 - theta dt) x + sigma sqrt(dt) z grows without bound unless
  // |1 - theta dt| < 1: beyond it the noise, and the actions, overflow to NaN.
  if (c.noise == NoiseKind::ornstein_uhlenbeck && !(c.ou_theta * c.ou_dt < 2.0f)) {
    return std::pair{std::string("ou_theta"), "ou_theta * ou_dt = " + number_text(c.ou_theta * c.ou_dt) +
                                                  " must be below 2, or the OU noise grows without bound"};
  }
  return std::nullopt;
}

ConsistencyError consistency_error(const HybridConfig& c) { return hybrid_consistency_error(c); }
ConsistencyError consistency_error(const TcHybridConfig& c) { return hybrid_consistency_error(c); }

void throw_unknown_field(const std::string& name, const std::vector<ConfigField>& fields, const std::string& algo) {
  std::vector<std::string> names;
  for (const ConfigField& field : fields) names.push_back(field.name);
  throw ConfigError(name, "unknown config field '" + name + "' for " + algo + did_you_mean(name, names) +
                              "; known: " + join(names, ", "));
}

}  // namespace tcrl::agents
