// Shadow mode (--shadow) and safe identification (--identify): the plant's incumbent
// controller drives the plant while a session learns from what it does. Each step the
// incumbent's action is applied and sent back as the next step's applied_action, so the
// session learns the incumbent's transitions; its own proposals are only compared (the
// session's stats count how often they agreed). The greedy evaluation acts with what the
// session learned.
//
// In shadow mode the incumbent drives every training step. In identification it drives
// the first steps only, perturbed so that the session's model sees the plant answer more
// than the incumbent's own habits, and then hands the plant to the session.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>

#include "clients/episode_runner.h"
#include "envs/environment.h"
#include "envs/incumbent.h"

namespace tcrl::clients {

// How the incumbent's actions are perturbed while it identifies the plant: each step, with
// probability perturbation, its discrete choice moves one step up or down (equally likely;
// at the first or last choice a step past it leaves the choice as it is), and each
// continuous action gets uniform noise of up to perturbation times its range either way,
// clipped to the range.
struct Identification {
  std::int64_t steps = 0;  // training steps the incumbent drives
  double perturbation = 0.0;
  std::uint64_t seed = 0;
};

class ShadowController final : public Controller {
 public:
  // learner must take applied actions (Controller::apply_instead); incumbent_name goes into
  // the summary ("rule" or "baseline"). Without identification the incumbent drives every
  // training step, unperturbed; with it, spec gives the action's ranges.
  ShadowController(std::unique_ptr<Controller> learner, envs::Incumbent incumbent, std::string incumbent_name,
                   std::optional<Identification> identification = std::nullopt, envs::EnvSpec spec = {});
  envs::EnvAction begin_episode(const std::vector<double>& obs) override;
  std::optional<envs::EnvAction> step(const std::vector<double>& obs, double reward, bool terminated,
                                      bool truncated) override;
  envs::EnvAction greedy(const std::vector<double>& obs) override { return learner_->greedy(obs); }
  nlohmann::json summary_fields() override;
  // Validation episodes act with what the session learned, as the evaluation does.
  void keep_greedy() override { learner_->keep_greedy(); }
  void act_with_kept() override { learner_->act_with_kept(); }
  bool validates_itself() const override { return learner_->validates_itself(); }
  void see_ahead(Lookahead ahead) override { learner_->see_ahead(std::move(ahead)); }
  bool looks_ahead() const override { return learner_->looks_ahead(); }
  void set_validation(std::optional<int> round) override {
    validating_ = round.has_value();
    learner_->set_validation(round);
  }

 private:
  // What the plant receives this step: the incumbent's action while it drives (validation
  // episodes never; identification its first steps), else the learner's proposal.
  envs::EnvAction drive(const std::vector<double>& obs, envs::EnvAction proposal);
  envs::EnvAction applied(const std::vector<double>& obs);
  void perturb(envs::EnvAction& action);

  std::unique_ptr<Controller> learner_;
  envs::Incumbent incumbent_;
  std::string incumbent_name_;
  std::optional<Identification> identification_;
  envs::EnvSpec spec_;
  std::mt19937_64 rng_;
  std::int64_t training_steps_ = 0;  // actions chosen outside validation episodes
  std::int64_t perturbed_ = 0;       // of those the incumbent drove, the actions perturbed
  bool validating_ = false;
};

// Wraps learner in a ShadowController when options.shadow or options.identify_steps is set
// (the incumbent is options' rule or the env's simple baseline; spec is the env's); returns
// it unchanged otherwise.
std::unique_ptr<Controller> with_shadow(const RunOptions& options, const envs::EnvSpec& spec,
                                        std::unique_ptr<Controller> learner);

}  // namespace tcrl::clients
