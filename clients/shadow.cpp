#include "clients/shadow.h"

namespace tcrl::clients {

ShadowController::ShadowController(std::unique_ptr<Controller> learner, envs::Incumbent incumbent,
                                   std::string incumbent_name)
    : learner_(std::move(learner)), incumbent_(std::move(incumbent)), incumbent_name_(std::move(incumbent_name)) {}

envs::EnvAction ShadowController::applied(const std::vector<double>& obs) {
  envs::EnvAction action = incumbent_(obs);
  learner_->apply_instead(action);
  return action;
}

envs::EnvAction ShadowController::begin_episode(const std::vector<double>& obs) {
  envs::EnvAction proposal = learner_->begin_episode(obs);  // the plant does not receive it, but in validation
  return validating_ ? proposal : applied(obs);
}

std::optional<envs::EnvAction> ShadowController::step(const std::vector<double>& obs, double reward, bool terminated,
                                                      bool truncated) {
  std::optional<envs::EnvAction> proposal = learner_->step(obs, reward, terminated, truncated);
  if (!proposal || validating_) return proposal;
  return applied(obs);
}

nlohmann::json ShadowController::summary_fields() {
  nlohmann::json fields = learner_->summary_fields();
  fields["shadow"] = incumbent_name_;
  return fields;
}

std::unique_ptr<Controller> with_shadow(const RunOptions& options, std::unique_ptr<Controller> learner) {
  if (!options.shadow) return learner;
  return std::make_unique<ShadowController>(std::move(learner), incumbent_of(options), incumbent_name(options));
}

}  // namespace tcrl::clients
