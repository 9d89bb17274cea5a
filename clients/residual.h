// Learning a correction to the plant's incumbent controller (--residual) with any
// controller: the residual's space is clients/residual_space.h.
#pragma once

#include <memory>
#include <string>

#include "clients/episode_runner.h"
#include "clients/residual_space.h"
#include "envs/incumbent.h"

namespace tcrl::clients {

// A Controller that learns a residual through another one (an in-process agent or a
// server session created with ResidualSpace::agent_spec()).
class ResidualController final : public Controller {
 public:
  // incumbent_name goes into the summary ("rule" or "baseline").
  ResidualController(std::unique_ptr<Controller> learner, envs::Incumbent incumbent, std::string incumbent_name,
                     ResidualSpace space);
  envs::EnvAction begin_episode(const std::vector<double>& obs) override;
  std::optional<envs::EnvAction> step(const std::vector<double>& obs, double reward, bool terminated,
                                      bool truncated) override;
  envs::EnvAction greedy(const std::vector<double>& obs) override;
  nlohmann::json summary_fields() override;
  void keep_greedy() override { learner_->keep_greedy(); }
  void act_with_kept() override { learner_->act_with_kept(); }
  bool validates_itself() const override { return learner_->validates_itself(); }
  void see_ahead(Lookahead ahead) override { learner_->see_ahead(std::move(ahead)); }
  bool looks_ahead() const override { return learner_->looks_ahead(); }
  void set_validation(std::optional<int> round) override { learner_->set_validation(round); }

 private:
  std::unique_ptr<Controller> learner_;
  envs::Incumbent incumbent_;
  std::string incumbent_name_;
  ResidualSpace space_;
};

// The spec the agent or session learns on: the env's, or its residual space with --residual.
envs::EnvSpec learner_spec(const RunOptions& options);

// Wraps learner in a ResidualController when options.residual is set (the incumbent is
// options' rule or the env's simple baseline); returns it unchanged otherwise.
std::unique_ptr<Controller> with_residual(const RunOptions& options, std::unique_ptr<Controller> learner);

}  // namespace tcrl::clients
