// The episode loop every run shares: training episodes until the step budget (or the solve
// rule), then greedy evaluation episodes, with the bookkeeping of RunReport. Who chooses
// the actions and learns is a Controller: an in-process agent, or a tcrl-server session.
#pragma once

#include <functional>
#include <optional>
#include <stdexcept>
#include <vector>

#include <nlohmann/json.hpp>

#include "clients/forecast.h"
#include "envs/environment.h"
#include "clients/run_options.h"

namespace tcrl::clients {

class Controller {
 public:
  virtual ~Controller() = default;
  // The first observation of a training episode; returns the first action.
  virtual envs::EnvAction begin_episode(const std::vector<double>& obs) = 0;
  // The result of the last action (reward as the agent should see it); returns the next
  // action, or none when the step ended the episode.
  virtual std::optional<envs::EnvAction> step(const std::vector<double>& obs, double reward,
                                              bool terminated, bool truncated) = 0;
  // The greedy action (no exploration, no learning), for evaluation.
  virtual envs::EnvAction greedy(const std::vector<double>& obs) = 0;
  // Fields the summary adds (updates, target updates, losses, config).
  virtual nlohmann::json summary_fields() = 0;
  // The best policy kept (--keep-best): keep_greedy() keeps a copy of what greedy() acts
  // with now; act_with_kept() makes greedy() act with the last copy kept from then on.
  // A controller that cannot keep one throws std::invalid_argument.
  // Shadow mode: the plant receives action instead of the one this controller returned
  // last, and the next step() learns with it. A controller that cannot throws
  // std::invalid_argument.
  virtual void apply_instead(const envs::EnvAction&) {
    throw std::invalid_argument("this controller cannot learn from another controller's actions (--shadow)");
  }
  virtual void keep_greedy() { throw std::invalid_argument("this controller cannot keep a policy (--keep-best)"); }
  virtual void act_with_kept() { throw std::invalid_argument("this controller cannot keep a policy (--keep-best)"); }
  // A controller that keeps the best policy itself (a server session does, from its
  // evaluation rounds) validates in episodes: while set_validation(round) is set, the
  // episodes begun are greedy validation episodes, of rounds of `round`, learned from by
  // nobody, and step() rewards are the env's own; keep_greedy() is not called, and
  // act_with_kept() switches to the best it kept. Otherwise (the default) the runner
  // validates with greedy() and keeps with keep_greedy().
  virtual bool validates_itself() const { return false; }
  virtual void set_validation(std::optional<int> /*round*/) {}
  // What lies ahead (clients/forecast.h): the env's forecast of its exogenous signals from
  // the next step on, when it has one, and the actions the episode has left before the env
  // truncates it. Told before each begin_episode, step and greedy when looks_ahead(): a
  // planning controller acts with it.
  virtual void see_ahead(Lookahead /*ahead*/) {}
  // Whether it plans: the runner computes the env's forecast only for one that does.
  virtual bool looks_ahead() const { return false; }
};

// Called after each training episode with its JSON line and the current steps/s.
using EpisodeCallback = std::function<void(const nlohmann::json& episode, double steps_per_s)>;

// Runs options.steps training steps (fewer with until_solved), then options.eval_episodes
// greedy episodes on fresh seeded starts; returns the summary object. With
// options.keep_best_every, every that many training episodes (and once after the last)
// the greedy policy runs options.validation_episodes validation episodes (the same ones
// each time: envs::kValidationSeedOffset), the policy with the best mean is kept, and the
// evaluation acts with it; episode lines carry "validation_return", the summary "kept_best".
nlohmann::json run_episodes(const RunOptions& options, Controller& controller,
                            const EpisodeCallback& on_episode);

// The plant's incumbent controller (incumbent_of(options): the rule of --rule, else the
// env's simple baseline) on the evaluation episodes of options, without training; the
// summary of run_episodes. Throws std::invalid_argument for an env without one.
nlohmann::json run_baseline(const RunOptions& options);

}  // namespace tcrl::clients
