#include "service/session_counters.h"

#include <cmath>
#include <stdexcept>

namespace tcrl::service {

nlohmann::json round_json(const EvaluationRound& r) {
  return {{"mean_return", r.mean_return}, {"episodes", r.episodes}, {"env_steps", r.env_steps},
          {"gradient_steps", r.gradient_steps}, {"time", r.time}, {"actor", r.actor}};
}

EvaluationRound round_from_json(const nlohmann::json& j, std::int64_t env_steps) {
  EvaluationRound r{j.at("mean_return").get<double>(), j.at("episodes").get<int>(), j.at("env_steps").get<std::int64_t>(),
                    j.at("gradient_steps").get<std::int64_t>(), j.at("time").get<double>(), j.at("actor").get<std::string>()};
  if (!std::isfinite(r.mean_return) || r.episodes < 1 || r.env_steps < 0 || r.env_steps > env_steps ||
      r.gradient_steps < 0 || !std::isfinite(r.time) || r.time < 0 || r.actor.size() > 128) {
    throw std::runtime_error("the checkpoint's evaluation round is impossible");
  }
  return r;
}

void write_counters(nlohmann::json& metadata, const SessionCounters& counters) {
  const GuardCounts& g = counters.guards;
  if (g.clipped > 0 || g.held > 0 || g.fallback_steps > 0) {
    metadata["guard_counts"] = {{"clipped", g.clipped}, {"held", g.held}, {"fallback_steps", g.fallback_steps},
                                {"fallbacks", g.fallbacks}};
  }
  const AppliedActions& a = counters.applied_actions;
  if (a.steps > 0) metadata["applied_actions"] = {{"steps", a.steps}, {"agreed", a.agreed}};
  const EvaluationCounts& e = counters.evaluation;
  if (e.rounds > 0 || e.abandoned_rounds > 0 || e.episodes > 0) {
    metadata["evaluation"] = {{"rounds", e.rounds}, {"abandoned_rounds", e.abandoned_rounds},
                              {"episodes", e.episodes}, {"env_steps", e.env_steps}};
    if (e.last) metadata["evaluation"]["last"] = round_json(*e.last);
  }
}

SessionCounters read_counters(const nlohmann::json& meta, std::int64_t env_steps) {
  SessionCounters counters;
  if (const auto applied = meta.find("applied_actions"); applied != meta.end()) {
    AppliedActions& a = counters.applied_actions;
    a = {applied->at("steps").get<std::int64_t>(), applied->at("agreed").get<std::int64_t>()};
    if (a.steps < 0 || a.agreed < 0 || a.agreed > a.steps || a.steps > env_steps) {
      throw std::runtime_error("the checkpoint's applied-action counts are impossible");
    }
  }
  if (const auto guarded = meta.find("guard_counts"); guarded != meta.end()) {
    GuardCounts& g = counters.guards;
    g = {guarded->at("clipped").get<std::int64_t>(), guarded->at("held").get<std::int64_t>(),
         guarded->at("fallback_steps").get<std::int64_t>(), guarded->at("fallbacks").get<std::int64_t>()};
    if (g.clipped < 0 || g.held < 0 || g.fallback_steps < 0 || g.fallbacks < 0 || g.fallbacks > g.fallback_steps) {
      throw std::runtime_error("the checkpoint's guard counts are impossible");
    }
  }
  if (const auto evaluation = meta.find("evaluation"); evaluation != meta.end()) {  // format 8
    EvaluationCounts& e = counters.evaluation;
    e.rounds = evaluation->at("rounds").get<std::int64_t>();
    e.abandoned_rounds = evaluation->at("abandoned_rounds").get<std::int64_t>();
    e.episodes = evaluation->at("episodes").get<std::int64_t>();
    e.env_steps = evaluation->at("env_steps").get<std::int64_t>();
    if (const auto last = evaluation->find("last"); last != evaluation->end()) e.last = round_from_json(*last, env_steps);
    if (e.rounds < 0 || e.abandoned_rounds < 0 || e.episodes < e.rounds || e.env_steps < e.episodes ||
        (e.last.has_value() != (e.rounds > 0))) {
      throw std::runtime_error("the checkpoint's evaluation counts are impossible");
    }
  }
  return counters;
}

}  // namespace tcrl::service
