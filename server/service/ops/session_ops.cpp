#include "service/ops/session_ops.h"

#include <spdlog/spdlog.h>

#include "agents/agent_factory.h"
#include "agents/session_presets.h"
#include "agents/settings.h"
#include "proto/error.h"
#include "proto/fields.h"
#include "proto/value_json.h"
#include "service/policy_export.h"
#include "service/wire_views.h"

namespace tcrl::service::ops {

using proto::Array;
using proto::Map;
using proto::Value;

namespace {

// The most gradient steps one train_offline asks for.
constexpr std::int64_t kMaxOfflineGradientSteps = 100'000'000;

// A request's guards map, read and checked against the session's shapes.
GuardConfig guards_field(const Value& v, const agents::AgentSpec& spec) {
  if (v.get_if<Map>() == nullptr) throw proto::ProtocolError(proto::code::kBadField, "guards must be a map");
  try {
    return parse_guards(proto::to_json(v), spec.obs_dim, spec.action);
  } catch (const std::invalid_argument& e) {
    throw proto::ProtocolError(proto::code::kBadField, e.what());
  }
}

// The reply of a configure-like change: the session, what changed (config_change_fields)
// and whether it learns.
Map change_reply(const Session& session, const ConfigChange& change) {
  Map fields = config_change_fields(change);
  fields.insert(fields.begin(), {"session", session.info().id});
  fields.emplace_back("learning", session.published_stats().agent.learning);
  return fields;
}

}  // namespace

OpResult create(OpContext& context, Request& request) {
  const Value& body = request.body;
  const std::optional<std::string> token = proto::optional_string(body, "token", 64);
  if (token) {  // a create sent again: its first made the session (if that is still open)
    if (const auto made = context.create_tokens.session_of(request.client, *token)) {
      if (context.registry.find_if_open(*made)) return Map{{"session", *made}, {"repeated", true}};
    }
  }
  agents::AgentSpec spec;
  spec.algo = proto::string_field(body, "algo", 32);
  spec.obs_dim = static_cast<int>(proto::integer_field(body, "obs_dim", 1, 65536));
  const proto::ActionSpec action = proto::action_spec(proto::required(body, "action"), 4096);
  spec.action = {action.n, action.low, action.high};
  if (const Value* seed = body.find("seed"); seed && !seed->is_null()) {
    spec.seed = static_cast<std::uint64_t>(proto::integer_field(body, "seed", 0, INT64_MAX));
  }
  if (const Value* preset = body.find("preset"); preset && !preset->is_null()) {
    agents::find_algorithm(spec.algo);  // an unknown algo is named as such, not as a preset's fault
    spec.settings = agents::session_preset(proto::string_field(body, "preset", 64), spec.algo);
  }
  if (const Value* config = body.find("config")) {  // on top of the preset
    for (auto& [key, value] : proto::config_map(*config)) spec.settings[key] = value;
  }
  const std::string name = proto::optional_string(body, "name").value_or("");
  std::optional<GuardConfig> guards;
  if (const Value* g = body.find("guards"); g && !g->is_null()) {
    agents::validate(spec.action);  // the guards are checked against a valid space
    guards = guards_field(*g, spec);
  }
  const auto session = context.registry.create(name, std::move(spec), context.parked.bytes(), request.client);
  if (guards) session->set_guards(std::move(*guards));
  if (token) context.create_tokens.remember(request.client, *token, session->info().id);
  spdlog::info("session {} created: {} {}{}", session->info().id, session->info().spec.algo, name,
               context.access.curve() ? " for client " + context.access.name_of(request.client) : "");
  return Map{{"session", session->info().id}};
}

OpResult list(OpContext& context, Request& request) {
  const Access& access = context.access;
  Array sessions;
  for (const auto& s : context.registry.snapshot()) {
    if (!access.may_reach(request.client, s->info().owner)) continue;  // with CURVE, a client sees its own
    Map entry = {{"session", s->info().id}, {"env_steps", s->env_steps()}, {"episodes", s->book().episode_summary().episodes}};
    add_description(entry, *s);
    if (access.curve()) entry.emplace_back("owner", access.name_of(s->info().owner));
    sessions.emplace_back(std::move(entry));
  }
  // Still being read from their checkpoints: their requests are answered unavailable, with a
  // retry hint. Shown to the owner their checkpoint names (and to admins).
  for (const auto& [id, owner] : context.registry.restoring()) {
    if (access.may_reach(request.client, owner)) sessions.emplace_back(Map{{"session", id}, {"restoring", true}});
  }
  return Map{{"sessions", std::move(sessions)}};
}

OpResult configure(OpContext& context, Request& request) {
  const Value* settings = request.body.find("settings");
  const Value* guards_value = request.body.find("guards");
  const Value* rollback = request.body.find("rollback");
  if ((settings != nullptr) + (guards_value != nullptr) + (rollback != nullptr) != 1) {
    throw proto::ProtocolError(proto::code::kBadField,
                               "configure needs settings (a map of live settings, e.g. {\"lr\": 0.0005, \"learning\": "
                               "false}), guards (the guard rails) or rollback (to the kept best policy), one per request");
  }
  const std::shared_ptr<Session> session = request.session;
  const std::string client = context.access.name_of(request.client);
  if (guards_value != nullptr) {
    GuardConfig guards = guards_field(*guards_value, session->info().spec);
    return context.durability.change(
        request, [session, guards, client]() { return change_reply(*session, session->configure_guards(guards, client)); });
  }
  if (rollback != nullptr) {
    const std::string to = proto::string_field(request.body, "rollback", 16);
    session->check_rollback(to);  // told at once, not after the writer's queue
    return context.durability.change(
        request, [session, to, client]() { return change_reply(*session, session->rollback(to, client)); });
  }
  agents::Settings changes;
  for (auto& [key, value] : proto::config_map(*settings, "settings")) changes[key] = value;
  session->check_configure(changes);  // a bad one is told at once, not after the writer's queue
  return context.durability.change(
      request, [session, changes, client]() { return change_reply(*session, session->configure(changes, client)); });
}

OpResult train_offline(OpContext& context, Request& request) {
  const std::shared_ptr<Session> session = request.session;
  const std::int64_t steps = proto::integer_field(request.body, "gradient_steps", 1, kMaxOfflineGradientSteps);
  session->check_train_offline();  // told at once, not after the writer's queue
  auto apply = [session, steps, learner = context.learner, client = context.access.name_of(request.client)]() {
    Map fields = change_reply(*session, session->train_offline(steps, client));
    if (learner != nullptr) learner->notify();
    fields.emplace_back("gradient_steps_owed", session->published_stats().agent.gradient_steps_owed);
    return fields;
  };
  return context.durability.change(request, std::move(apply));
}

OpResult save(OpContext& context, Request& request) {
  return context.durability.save(request);
}

OpResult export_policy(OpContext&, Request& request) {
  const std::optional<std::string> which = proto::optional_string(request.body, "policy", 16);
  if (which && *which != "acting" && *which != "best") {
    throw proto::ProtocolError(proto::code::kBadField, "policy is \"acting\" (the default) or \"best\" (the kept best)");
  }
  return Map{{"policy", service::export_policy(*request.session, which == "best")}};
}

OpResult end_stream(OpContext& context, Request& request) {
  const std::string actor = proto::string_field(request.body, "actor", 128);
  const std::string& id = request.session->info().id;
  if (context.parked.has(id)) {  // a waiting step of this stream must not lose its stream
    throw proto::ProtocolError(proto::code::kLimit,
                               "session " + id + " has requests waiting for its learner; end the stream once they are answered",
                               100);
  }
  const bool ended = request.session->streams().end(actor);
  return Map{{"session", id}, {"actor", actor}, {"ended", ended}};
}

OpResult close(OpContext& context, Request& request) {
  return context.durability.close(request, proto::bool_field(request.body, "discard", false));
}

}  // namespace tcrl::service::ops
