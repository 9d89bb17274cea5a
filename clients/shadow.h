// Shadow mode (--shadow): the plant's incumbent controller drives the plant while a session
// learns from what it does. Each step the incumbent's action is applied and sent back as
// the next step's applied_action, so the session learns the incumbent's transitions; its
// own proposals are only compared (the session's stats count how often they agreed). The
// greedy evaluation acts with what the session learned.
#pragma once

#include <memory>
#include <string>

#include "clients/episode_runner.h"
#include "envs/incumbent.h"

namespace tcrl::clients {

class ShadowController final : public Controller {
 public:
  // learner must take applied actions (Controller::apply_instead); incumbent_name goes into
  // the summary ("rule" or "baseline").
  ShadowController(std::unique_ptr<Controller> learner, envs::Incumbent incumbent, std::string incumbent_name);
  envs::EnvAction begin_episode(const std::vector<double>& obs) override;
  std::optional<envs::EnvAction> step(const std::vector<double>& obs, double reward, bool terminated,
                                      bool truncated) override;
  envs::EnvAction greedy(const std::vector<double>& obs) override { return learner_->greedy(obs); }
  nlohmann::json summary_fields() override;
  // Validation episodes act with what the session learned, as the evaluation does.
  void keep_greedy() override { learner_->keep_greedy(); }
  void act_with_kept() override { learner_->act_with_kept(); }
  bool validates_itself() const override { return learner_->validates_itself(); }
  void see_forecast(std::vector<double> rows) override { learner_->see_forecast(std::move(rows)); }
  bool wants_forecast() const override { return learner_->wants_forecast(); }
  void set_validation(std::optional<int> round) override {
    validating_ = round.has_value();
    learner_->set_validation(round);
  }

 private:
  envs::EnvAction applied(const std::vector<double>& obs);

  std::unique_ptr<Controller> learner_;
  envs::Incumbent incumbent_;
  std::string incumbent_name_;
  bool validating_ = false;
};

// Wraps learner in a ShadowController when options.shadow is set (the incumbent is
// options' rule or the env's simple baseline); returns it unchanged otherwise.
std::unique_ptr<Controller> with_shadow(const RunOptions& options, std::unique_ptr<Controller> learner);

}  // namespace tcrl::clients
