// A Controller backed by a tcrl-server session: each env step is one step request whose
// reply carries the next action; evaluation uses act with explore off. Steps carry a
// sequence number, so a step the client retries is not applied twice. In shadow mode the
// action the plant received goes with the next step as its applied_action.
#pragma once

#include <string>

#include "clients/episode_runner.h"
#include "clients/forecast.h"
#include "clients/net/lazy_pirate_client.h"
#include "envs/incumbent.h"

namespace tcrl::clients {

class ServerController final : public Controller {
 public:
  // fallback is the plant's incumbent, applied when a step's reply says "fallback" (the
  // session's guard rails); without one such a reply stops the run with an error.
  ServerController(LazyPirateClient& client, std::string session, std::string actor,
                   std::optional<envs::Incumbent> fallback = std::nullopt);

  envs::EnvAction begin_episode(const std::vector<double>& obs) override;
  std::optional<envs::EnvAction> step(const std::vector<double>& obs, double reward, bool terminated,
                                      bool truncated) override;
  envs::EnvAction greedy(const std::vector<double>& obs) override;
  nlohmann::json summary_fields() override;
  // Sent as the next step's applied_action.
  void apply_instead(const envs::EnvAction& action) override { applied_ = action; }
  // --keep-best through the session: validation episodes are its evaluation rounds, and
  // the session keeps the best; act_with_kept() rolls its acting policy back to it.
  bool validates_itself() const override { return true; }
  void set_validation(std::optional<int> round) override { validation_round_ = round; }
  void act_with_kept() override;
  // A planning session's steps and acts carry the env's forecast, fitted to shape, the
  // episode's steps_left and, with --incumbent-candidate, the incumbent's action.
  void send_lookahead(ForecastShape shape) { forecast_shape_ = shape; }
  void see_ahead(Lookahead ahead) override {
    forecast_ = fitted_forecast(std::move(ahead.forecast), forecast_shape_.width, forecast_shape_.horizon,
                                ahead.steps_left);
    steps_left_ = ahead.steps_left;
    incumbent_ = std::move(ahead.incumbent);
  }
  bool looks_ahead() const override { return forecast_shape_.horizon > 0; }

 private:
  // A reply's action, or on a fallback the incumbent's (then sent as the next applied_action).
  envs::EnvAction answer(const proto::Value& reply, const std::vector<double>& obs);
  // After a server restart: compares the transitions the session holds from this stream with
  // those sent, and says loudly how many were lost.
  void check_restored(const proto::Value& reply);
  // The env's forecast as the request's forecast field, when there is one, and steps_left.
  void add_lookahead(proto::Map& request) const;

  LazyPirateClient& client_;
  std::string session_;
  std::string actor_;
  std::int64_t next_seq_ = 1;
  std::optional<envs::EnvAction> applied_;
  std::optional<int> validation_round_;  // episodes begun now are evaluation ones, of rounds of this many
  bool evaluating_ = false;              // the current episode is one
  std::optional<envs::Incumbent> fallback_;
  std::int64_t fallback_steps_ = 0;
  std::int64_t sent_transitions_ = 0;  // the steps that carried a reward, as the session should hold them
  std::int64_t lost_transitions_ = 0;  // lost in server restarts from older checkpoints
  ForecastShape forecast_shape_;       // width 0: the session reads none; horizon 0: it does not plan
  std::vector<double> forecast_;       // the env's last, fitted to it
  std::int64_t steps_left_ = 0;        // the episode's, as the env last said
  std::optional<envs::EnvAction> incumbent_;  // --incumbent-candidate: its action on the next obs
};

// Creates a session for the env (algo, obs_dim, action space, seed, settings as config,
// the --guards file's guard rails; with --residual, the residual space: clients/residual.h)
// and returns its id. Throws ServerError / ServerUnavailable.
std::string create_session(LazyPirateClient& client, const RunOptions& options,
                           const agents::Settings& settings);

}  // namespace tcrl::clients
