#include "clients/residual.h"

namespace tcrl::clients {

ResidualController::ResidualController(std::unique_ptr<Controller> learner, envs::Incumbent incumbent,
                                       std::string incumbent_name, ResidualSpace space)
    : learner_(std::move(learner)),
      incumbent_(std::move(incumbent)),
      incumbent_name_(std::move(incumbent_name)),
      space_(std::move(space)) {}

envs::EnvAction ResidualController::begin_episode(const std::vector<double>& obs) {
  const envs::EnvAction incumbent = incumbent_(obs);
  return space_.plant_action(incumbent, learner_->begin_episode(space_.agent_obs(obs, incumbent)));
}

std::optional<envs::EnvAction> ResidualController::step(const std::vector<double>& obs, double reward,
                                                        bool terminated, bool truncated) {
  const envs::EnvAction incumbent = incumbent_(obs);
  const auto residual = learner_->step(space_.agent_obs(obs, incumbent), reward, terminated, truncated);
  if (!residual) return std::nullopt;
  return space_.plant_action(incumbent, *residual);
}

envs::EnvAction ResidualController::greedy(const std::vector<double>& obs) {
  const envs::EnvAction incumbent = incumbent_(obs);
  return space_.plant_action(incumbent, learner_->greedy(space_.agent_obs(obs, incumbent)));
}

nlohmann::json ResidualController::summary_fields() {
  nlohmann::json fields = learner_->summary_fields();
  fields["residual"] = true;
  fields["incumbent"] = incumbent_name_;
  return fields;
}

envs::EnvSpec learner_spec(const RunOptions& options) {
  const envs::EnvSpec env = make_environment(options)->spec();
  return options.residual ? ResidualSpace(env).agent_spec() : env;
}

std::unique_ptr<Controller> with_residual(const RunOptions& options, std::unique_ptr<Controller> learner) {
  if (!options.residual) return learner;
  return std::make_unique<ResidualController>(std::move(learner), incumbent_of(options), incumbent_name(options),
                                              ResidualSpace(make_environment(options)->spec()));
}

}  // namespace tcrl::clients
