#include "service/ops/status_ops.h"

#include <algorithm>

#include "agents/agent_factory.h"
#include "proto/error.h"
#include "proto/fields.h"
#include "proto/value_json.h"
#include "service/wire_views.h"

namespace tcrl::service::ops {

using proto::Array;
using proto::Map;
using proto::Value;

OpResult hello(OpContext& context, Request& request) {
  const ServerOptions& options = context.options;
  const Access& access = context.access;
  Array algos;
  for (const auto& a : agents::algorithms()) algos.emplace_back(a.name);
  Array names;
  for (const std::string& op : context.op_names) names.emplace_back(op);
  return Map{{"server", "tcrl"},
             {"version", TCRL_VERSION},
             {"protocol", proto::kProtocolVersion},
             {"algos", std::move(algos)},
             {"ops", std::move(names)},
             {"learner", options.sync_learner ? "sync" : "async"},
             {"learner_threads", static_cast<std::int64_t>(context.learner != nullptr ? context.learner->threads() : 0)},
             {"long_step_threads",
              static_cast<std::int64_t>(context.learner != nullptr ? context.learner->long_step_threads() : 0)},
             {"curve", access.curve()},
             {"client", !access.curve() ? Value()
                                        : Value(Map{{"key", request.client},
                                                    {"name", access.name_of(request.client)},
                                                    {"admin", access.admin(request.client)}})},
             {"limits", Map{{"max_message_bytes", static_cast<std::int64_t>(options.max_message_bytes)},
                            {"max_reply_bytes", static_cast<std::int64_t>(options.max_reply_bytes)},
                            {"max_unread_replies", static_cast<std::int64_t>(options.max_unread_replies)},
                            {"max_sessions", static_cast<std::int64_t>(options.max_sessions)},
                            {"max_actors_per_session", static_cast<std::int64_t>(options.max_actors_per_session)},
                            {"max_batch", static_cast<std::int64_t>(options.max_batch)},
                            {"max_learner_lag", static_cast<std::int64_t>(options.max_learner_lag)},
                            {"max_session_mb", static_cast<std::int64_t>(options.max_session_mb)},
                            {"max_total_mb", static_cast<std::int64_t>(options.max_total_mb)},
                            {"max_abs_value", proto::kMaxMagnitude}}}};
}

OpResult stats(OpContext& context, Request& request) {
  const std::shared_ptr<Session>& session = request.session;
  const Value& body = request.body;
  const Value* last = body.find("last_episodes");
  const Value* since = body.find("since_episode");
  if (last != nullptr && since != nullptr) {
    throw proto::ProtocolError(proto::code::kBadField, "give last_episodes or since_episode, not both");
  }
  const std::int64_t last_n = last != nullptr ? proto::integer_field(body, "last_episodes", 0, INT64_MAX) : 0;
  const std::int64_t since_k = since != nullptr ? proto::integer_field(body, "since_episode", 0, INT64_MAX) : 0;
  const SessionStatus status = session->status();
  Map stats = stats_fields(status.learner);
  Array returns;
  Array entries;
  std::int64_t episodes = 0;
  session->book().read_history([&](std::int64_t counted, const std::deque<EpisodeRecord>& history) {
    episodes = counted;
    const std::int64_t first_kept = counted - static_cast<std::int64_t>(history.size());
    std::size_t from = 0;  // into history
    if (last != nullptr) {
      from = history.size() - std::min(static_cast<std::size_t>(last_n), history.size());
    } else if (since != nullptr) {
      from = static_cast<std::size_t>(std::clamp<std::int64_t>(since_k - first_kept, 0, static_cast<std::int64_t>(history.size())));
    }
    for (std::size_t i = from; i < history.size(); ++i) {
      returns.emplace_back(history[i].episode_return);
      if (last != nullptr || since != nullptr) entries.push_back(episode_value(first_kept + static_cast<std::int64_t>(i), history[i]));
    }
  });
  const EpisodeSummary& summary = status.episodes;
  stats.emplace_back("env_steps", status.env_steps);
  stats.emplace_back("episodes", episodes);
  stats.emplace_back("returns", std::move(returns));
  if (last != nullptr || since != nullptr) stats.emplace_back("history", std::move(entries));
  stats.emplace_back("summary", Map{{"episodes", summary.episodes},
                                    {"last_return", summary.last_return ? Value(*summary.last_return) : Value()},
                                    {"mean_return_100", summary.mean_return_100 ? Value(*summary.mean_return_100) : Value()},
                                    {"td_loss", status.learner.smoothed_td_loss},
                                    {"tc_loss", status.learner.smoothed_tc_loss},
                                    {"env_steps_per_s", status.env_steps_per_second},
                                    {"gradient_steps_per_s", status.gradient_steps_per_second}});
  stats.emplace_back("actors", static_cast<std::int64_t>(status.actors));
  stats.emplace_back("applied_actions", Map{{"steps", status.counters.applied_actions.steps},
                                            {"agreed", status.counters.applied_actions.agreed}});
  const GuardCounts& guarded = status.counters.guards;
  stats.emplace_back("guards", Map{{"config", proto::from_json(guards_json(session->guards()))},
                                   {"clipped", guarded.clipped},
                                   {"held", guarded.held},
                                   {"fallback_steps", guarded.fallback_steps},
                                   {"fallbacks", guarded.fallbacks}});
  stats.emplace_back("evaluation", evaluation_value(status.counters.evaluation, status.kept_best));
  stats.emplace_back("pending_transitions", static_cast<std::int64_t>(status.pending));
  stats.emplace_back("act_ms", Map{{"median", status.act_times.median_ms}, {"p99", status.act_times.p99_ms},
                                   {"acts", status.act_times.acts}});
  if (const auto sources = session->book().import_sources(); !sources.empty()) {
    Array listed;
    for (const auto& [name, s] : sources) {
      listed.emplace_back(Map{{"name", name}, {"rows", s.rows}, {"verified_rows", s.verified_rows},
                              {"digest", s.digest}, {"import", s.import_id}, {"last_at", s.last_at}});
    }
    stats.emplace_back("import_sources", std::move(listed));
  }
  add_description(stats, *session);
  if (context.access.curve()) stats.emplace_back("owner", context.access.name_of(session->info().owner));
  stats.emplace_back("inputs", inputs_value(session->input_scaler(), session->held_transitions()));
  if (!session->input_warning().empty()) stats.emplace_back("input_warning", session->input_warning());
  if (context.durability.on_disk()) stats.emplace_back("checkpoint", checkpoint_value(status.checkpoint, session->changed_since_checkpoint()));
  Array configured;
  for (const ConfigChange& change : session->book().config_changes()) configured.emplace_back(config_change_fields(change));
  stats.emplace_back("configured", std::move(configured));
  return Map{{"stats", std::move(stats)}};
}

}  // namespace tcrl::service::ops
