#include "train/train_loop.h"

#include <chrono>
#include <numeric>

#include "agents/agent_factory.h"
#include "environment.h"
#include "run_report.h"

namespace tcrl::clients {
namespace {

// Evaluation starts are drawn from a stream apart from training's.
constexpr std::uint64_t kEvalSeedOffset = 1'000'003;

agents::ActionSpace action_space(const envs::EnvSpec& spec) {
  if (spec.n_actions > 0) return agents::ActionSpace::discrete(spec.n_actions);
  return agents::ActionSpace::box({spec.low.begin(), spec.low.end()},
                                  {spec.high.begin(), spec.high.end()});
}

envs::EnvAction to_env_action(const agents::Action& a) {
  return {a.discrete, {a.continuous.begin(), a.continuous.end()}};
}

void to_floats(const std::vector<double>& values, std::vector<float>& out) {
  out.assign(values.begin(), values.end());
}

std::vector<double> evaluate(agents::Agent& agent, const std::string& env_name, std::uint64_t seed,
                             int episodes) {
  auto env = envs::make_environment(env_name);
  agents::ExplorationState stream;
  std::vector<double> returns;
  std::vector<float> obs;
  for (int e = 0; e < episodes; ++e) {
    to_floats(env->reset(e == 0 ? std::optional<std::uint64_t>(seed + kEvalSeedOffset) : std::nullopt), obs);
    agent.begin_episode(stream);
    double total = 0.0;
    for (;;) {
      const auto step = env->step(to_env_action(agent.act(obs, false, stream)));
      total += step.reward;
      to_floats(step.obs, obs);
      if (step.terminated || step.truncated) break;
    }
    returns.push_back(total);
  }
  return returns;
}

}  // namespace

nlohmann::json train(const RunOptions& options, const agents::Settings& settings,
                     const EpisodeCallback& on_episode) {
  auto env = envs::make_environment(options.env);
  const envs::EnvSpec& spec = env->spec();
  auto agent = agents::make_agent(
      {options.algo, spec.obs_dim, action_space(spec), settings, options.seed});
  RunReport report(options.env, options.algo, options.seed);

  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  auto elapsed_s = [&] { return std::chrono::duration<double>(Clock::now() - t_start).count(); };

  agents::ExplorationState stream;
  std::vector<float> obs, next_obs;
  to_floats(env->reset(options.seed), obs);
  agent->begin_episode(stream);
  double episode_return = 0.0;
  int episode_length = 0;
  std::int64_t step = 0;
  while (step < options.steps) {
    const agents::Action action = agent->act(obs, true, stream);
    const envs::EnvStep result = env->step(to_env_action(action));
    ++step;
    to_floats(result.obs, next_obs);
    float agent_reward = static_cast<float>(result.reward);
    if (options.early_fall_reward && result.terminated && !result.truncated) {
      agent_reward = static_cast<float>(*options.early_fall_reward);
    }
    agent->observe({obs, action, agent_reward, next_obs, result.terminated, result.truncated});
    agent->train_due();
    episode_return += result.reward;
    ++episode_length;
    std::swap(obs, next_obs);
    if (result.terminated || result.truncated) {
      const auto line = report.add_episode(episode_return, episode_length, step);
      if (on_episode) on_episode(line, step / elapsed_s());
      if (options.until_solved && report.solved()) break;
      to_floats(env->reset(), obs);
      agent->begin_episode(stream);
      episode_return = 0.0;
      episode_length = 0;
    }
  }
  const double wall_s = elapsed_s();
  const agents::AgentStats stats = agent->stats();

  const auto t_eval = Clock::now();
  report.set_eval_returns(evaluate(*agent, options.env, options.seed, options.eval_episodes));
  const double eval_wall_s = std::chrono::duration<double>(Clock::now() - t_eval).count();

  nlohmann::json config = nlohmann::json::object();
  for (const auto& field : agents::describe_config(options.algo, settings)) config[field.name] = field.value;
  return report.summary(
      step, wall_s,
      {{"updates", stats.gradient_steps},
       {"gradient_steps_per_s", wall_s > 0 ? stats.gradient_steps / wall_s : 0.0},
       {"target_updates", stats.target_updates},
       {"skipped_target_updates", stats.skipped_target_updates},
       {"last_td_loss", stats.last_td_loss},
       {"last_tc_loss", stats.last_tc_loss},
       {"eval_wall_s", eval_wall_s},
       {"early_fall_reward", options.early_fall_reward ? nlohmann::json(*options.early_fall_reward)
                                                       : nlohmann::json(nullptr)},
       {"config", config}});
}

}  // namespace tcrl::clients
