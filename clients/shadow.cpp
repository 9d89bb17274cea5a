#include "clients/shadow.h"

#include <algorithm>

namespace tcrl::clients {

ShadowController::ShadowController(std::unique_ptr<Controller> learner, envs::Incumbent incumbent,
                                   std::string incumbent_name, std::optional<Identification> identification,
                                   envs::EnvSpec spec)
    : learner_(std::move(learner)),
      incumbent_(std::move(incumbent)),
      incumbent_name_(std::move(incumbent_name)),
      identification_(identification),
      spec_(std::move(spec)),
      rng_(identification ? identification->seed : 0) {}

void ShadowController::perturb(envs::EnvAction& action) {
  const double p = identification_->perturbation;
  if (p <= 0.0) return;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  bool changed = false;
  if (action.discrete >= 0 && spec_.n_actions > 1 && unit(rng_) < p) {
    // One step up or down: a building plant's choices are ordered (stages, set-points), and
    // a neighbour is near the incumbent where a random choice may be far from it.
    const int step = unit(rng_) < 0.5 ? -1 : 1;
    action.discrete = std::clamp(action.discrete + step, 0, spec_.n_actions - 1);
    changed = true;
  }
  for (std::size_t i = 0; i < action.continuous.size() && i < spec_.low.size(); ++i) {
    const double range = spec_.high[i] - spec_.low[i];
    action.continuous[i] =
        std::clamp(action.continuous[i] + (2.0 * unit(rng_) - 1.0) * p * range, spec_.low[i], spec_.high[i]);
    changed = true;
  }
  perturbed_ += changed ? 1 : 0;
}

envs::EnvAction ShadowController::applied(const std::vector<double>& obs) {
  envs::EnvAction action = incumbent_(obs);
  if (identification_) perturb(action);
  learner_->apply_instead(action);
  return action;
}

envs::EnvAction ShadowController::drive(const std::vector<double>& obs, envs::EnvAction proposal) {
  const bool incumbent = !validating_ && (!identification_ || training_steps_ < identification_->steps);
  training_steps_ += validating_ ? 0 : 1;
  return incumbent ? applied(obs) : proposal;  // the plant does not receive the proposal while the incumbent drives
}

envs::EnvAction ShadowController::begin_episode(const std::vector<double>& obs) {
  return drive(obs, learner_->begin_episode(obs));
}

std::optional<envs::EnvAction> ShadowController::step(const std::vector<double>& obs, double reward, bool terminated,
                                                      bool truncated) {
  std::optional<envs::EnvAction> proposal = learner_->step(obs, reward, terminated, truncated);
  if (!proposal) return proposal;
  return drive(obs, std::move(*proposal));
}

nlohmann::json ShadowController::summary_fields() {
  nlohmann::json fields = learner_->summary_fields();
  if (identification_) {
    fields["identified_by"] = incumbent_name_;
    fields["identification"] = {{"steps", std::min(training_steps_, identification_->steps)},
                                {"perturbed", perturbed_},
                                {"perturbation", identification_->perturbation}};
  } else {
    fields["shadow"] = incumbent_name_;
  }
  return fields;
}

std::unique_ptr<Controller> with_shadow(const RunOptions& options, const envs::EnvSpec& spec,
                                        std::unique_ptr<Controller> learner) {
  if (!options.shadow && options.identify_steps == 0) return learner;
  std::optional<Identification> identification;
  if (options.identify_steps > 0) {
    identification = Identification{options.identify_steps,
                                    options.identify_perturbation.value_or(kDefaultIdentifyPerturbation),
                                    options.seed ^ 0x1de9ULL};
  }
  return std::make_unique<ShadowController>(std::move(learner), incumbent_of(options), incumbent_name(options),
                                            identification, spec);
}

}  // namespace tcrl::clients
