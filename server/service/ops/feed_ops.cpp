#include "service/ops/feed_ops.h"

#include <algorithm>
#include <chrono>

#include <spdlog/spdlog.h>

#include "agents/signal_bounds.h"
#include "proto/error.h"
#include "proto/fields.h"
#include "proto/utf8.h"
#include "service/wire_views.h"

namespace tcrl::service::ops {
namespace {

using proto::Array;
using proto::Map;
using proto::Value;

// An import run that sent a source's last batch this recently still holds it.
constexpr double kSourceLeaseSeconds = 30.0;
// A raw reward may be as large as a raw signal; after reward_scale it must be within the core's bound.
constexpr double kMaxRawReward = agents::kMaxRawSignal;
// The most episodes an evaluation round may have.
constexpr std::int64_t kMaxEvaluationRound = 1000;
static_assert(agents::kMaxCoreSignal == proto::kMaxMagnitude, "the wire's bound on learning signals is the core's");

// observe's source field: {name, first, digest, import, take_over}.
SourceBatch source_batch(const Value& v) {
  if (v.get_if<Map>() == nullptr) throw proto::ProtocolError(proto::code::kBadField, "source must be a map");
  SourceBatch batch;
  batch.name = proto::string_field(v, "name", 256);
  if (batch.name.empty()) throw proto::ProtocolError(proto::code::kBadField, "source.name must not be empty");
  batch.first = proto::integer_field(v, "first", 0, INT64_MAX);
  batch.digest = proto::string_field(v, "digest", 128);
  batch.import_id = proto::optional_string(v, "import", 64).value_or("");
  batch.take_over = proto::bool_field(v, "take_over", false);
  return batch;
}

// What the session holds of a source, for a reply: {name, rows, verified_rows, digest}.
Value source_value(const Session& session, const std::string& name) {
  const ImportSource held = session.book().import_source(name).value_or(ImportSource{});
  return Map{{"name", name}, {"rows", held.rows}, {"verified_rows", held.verified_rows}, {"digest", held.digest}};
}

enum class SourceVerdict { append, duplicate };

// A batch of an import goes on from the rows the session holds of its source (append), or
// is the last batch again (duplicate: a retry, or a rerun of a finished import). Anything
// else is refused, saying where to go on from: a gap (rows lost in a restart from an older
// checkpoint), an overlap, or a second import of the source while another runs.
SourceVerdict check_source(const Session& session, const SourceBatch& batch, std::size_t n) {
  const auto held = session.book().import_source(batch.name);
  const ImportSource source = held.value_or(ImportSource{});
  if (!held && session.book().import_sources().size() >= kMaxImportSources) {
    throw proto::ProtocolError(proto::code::kLimit, "the session holds rows of " + std::to_string(kMaxImportSources) +
                                                        " import sources, the most it keeps: import into another session");
  }
  const std::int64_t end = batch.first + static_cast<std::int64_t>(n);
  if (source.rows > 0 && end == source.rows && source.verified_rows == source.rows && batch.digest == source.digest) {
    return SourceVerdict::duplicate;
  }
  const double idle = unix_now() - source.last_at;
  if (source.rows > 0 && !batch.import_id.empty() && batch.import_id != source.import_id && !batch.take_over &&
      idle < kSourceLeaseSeconds) {
    throw proto::ProtocolError(
        proto::code::kBadField,
        "source \"" + proto::clip(batch.name, 64) + "\" is being imported by another import (its last batch " +
            std::to_string(static_cast<int>(idle)) + " s ago): run one import of a source at a time. A stopped "
            "import's source is free " + std::to_string(static_cast<int>(kSourceLeaseSeconds)) +
            " s after its last batch, or take it over (source.take_over, tcrl import --take-over)");
  }
  if (batch.first != source.rows) {
    throw proto::ProtocolError(
        proto::code::kBadField,
        "source \"" + proto::clip(batch.name, 64) + "\": the session holds its first " + std::to_string(source.rows) +
            " rows (" + std::to_string(source.verified_rows) + " of them digested), and this batch is rows " +
            std::to_string(batch.first) + " to " + std::to_string(end - 1) + ": send from row " +
            std::to_string(source.rows) + " on (stats' import_sources says what the session holds)");
  }
  return SourceVerdict::append;
}

// A step's or act's steps_left: the actions its episode has left, this one included; 0 when
// the field is absent (not known).
std::int64_t parse_steps_left(const Value& body) {
  const Value* v = body.find("steps_left");
  if (v == nullptr || v->is_null()) return 0;
  return proto::integer_field(body, "steps_left", 1, INT64_MAX);
}

// A step's forecast: rows of the session's exogenous signals, k + 1 steps ahead in row k,
// each value a raw signal as obs's are. It reaches as far as the plan does: the horizon, or
// the episode's end when steps_left is sooner.
std::vector<double> parse_forecast(const Value& v, const Session& session, std::int64_t steps_left) {
  const agents::Policy::ForecastShape shape = session.forecast_shape();
  if (shape.width() == 0) {
    throw proto::ProtocolError(proto::code::kBadField,
                               "forecast: session " + session.info().id + " reads no forecast (only an mpc session "
                               "that declares exogenous observations does): leave the field out");
  }
  const proto::Array* rows = v.get_if<proto::Array>();
  if (rows == nullptr) {
    throw proto::ProtocolError(proto::code::kBadField, "forecast must be an array of rows, each of the " +
                                                           std::to_string(shape.width()) + " exogenous values");
  }
  // Row k is k + 1 steps ahead; the plan's last step needs no forecast beyond it.
  const auto planned = static_cast<std::size_t>(agents::plan_steps(static_cast<int>(shape.rows), steps_left));
  const std::size_t needed = planned - 1;
  if (rows->size() < needed || rows->size() > shape.rows) {
    const std::string reach = planned < shape.rows
                                  ? " steps ahead, " + std::to_string(planned) + " of them before the episode's end "
                                    "(steps_left), and needs "
                                  : " steps ahead and needs ";
    throw proto::ProtocolError(proto::code::kBadField,
                               "forecast has " + std::to_string(rows->size()) + " rows; the plan looks " +
                                   std::to_string(shape.rows) + reach + std::to_string(needed) + " (" +
                                   std::to_string(shape.rows) + " are taken): near a forecast's end, repeat its last "
                                   "row, or say when the episode ends (steps_left)");
  }
  std::vector<double> values;
  values.reserve(rows->size() * shape.width());
  for (std::size_t k = 0; k < rows->size(); ++k) {
    const std::vector<double> row = proto::signal_array((*rows)[k], "forecast[" + std::to_string(k) + "]", shape.width(),
                                                        session.max_raw_obs());
    values.insert(values.end(), row.begin(), row.end());
  }
  return values;
}

// A step's or an act's incumbent_action: an action of the session's space, for a session that plans.
agents::Action parse_incumbent_action(const Value& v, const Session& session) {
  if (!session.plans()) {
    throw proto::ProtocolError(proto::code::kBadField, "incumbent_action: session " + session.info().id +
                                                           " does not plan (only an mpc session weighs the "
                                                           "incumbent's action): leave the field out");
  }
  return parse_action(v, session.info().spec.action, "incumbent_action");
}

// What a step answers once its action is chosen, with the log lines of a stream that
// joined or was taken over.
Map step_outcome_reply(OpContext& context, Session& session, const StepOutcome& outcome,
                       const ActorStreams::Plan& plan, const std::string& actor, int warnings_before) {
  const std::string& session_id = session.info().id;
  session.book().mark_active();
  if (plan.new_stream) {
    spdlog::info("session {}: actor stream \"{}\" joined ({} streams)", session_id, proto::clip(actor, 128),
                 session.streams().size());
  }
  if (plan.takes_over) {
    spdlog::warn("session {}: actor stream \"{}\" was taken over by another connection with a reset; two "
                 "processes may share the actor name",
                 session_id, proto::clip(actor, 128));
  }
  if (!plan.starts_episode) context.wake_learner();
  Map reply = step_reply(outcome, false);
  // The first step of a connection on a stream the session learned from (a restored or
  // expired stream, or one another connection stepped first since the restart): the client
  // compares with what it sent and says what was lost. Each connection is told once, so the
  // stream's owner hears it even when another connection stepped it first.
  if (outcome.first_from_connection) {
    if (const auto held = session.book().stream_steps(actor)) reply.emplace_back("stream_env_steps", *held);
  }
  // What the session just said of its inputs reaches the client that brought them.
  if (session.input_warnings() != warnings_before) reply.emplace_back("input_warning", session.input_warning());
  return reply;
}

// A planning session's step with the async learner: begun here, its action planned by a
// learner thread (service/planned_step.h), answered by finish_planned_step.
OpResult begin_planned_step(OpContext& context, Request& request, ParkedRequest* resumed, StepRequest step,
                            const ActorStreams::Plan& plan, Clock::time_point now) {
  const std::shared_ptr<Session>& session = request.session;
  ParkedRequest fresh{request.envelope(), {}, {}, 0, {}, {}, nullptr, nullptr};
  if (resumed == nullptr) context.parked.check_room(fresh, *session);  // before anything changes
  auto planned = std::make_shared<PlannedStep>();
  planned->stream_plan = plan;
  planned->input_warnings = session->input_warnings();
  planned->started = session->begin_step(std::move(step), now);
  if (!planned->started.advanced.needs_action()) {  // the episode ended: nothing to plan
    const std::string actor = planned->started.step.actor;
    const StepOutcome outcome = session->finish_step(std::move(planned->started), std::nullopt, now);
    return step_outcome_reply(context, *session, outcome, plan, actor, planned->input_warnings);
  }
  if (resumed != nullptr) {
    resumed->planned = planned;  // it stays at the front of the session's waiting requests
  } else {
    fresh.planned = planned;
    context.parked.park(std::move(fresh), *session);
  }
  ParkedRequests& parked = context.parked;
  context.learner->run_soon([session, planned, &parked] {
    try {
      planned->action = session->step_action(planned->started);
    } catch (...) {
      planned->error = std::current_exception();
    }
    planned->done = true;
    parked.wake();
  });
  return std::nullopt;
}

OpResult run_step(OpContext& context, Request& request, ParkedRequest* resumed) {
  const bool resuming = resumed != nullptr;
  const ServerOptions& options = context.options;
  const Value& body = request.body;
  const std::shared_ptr<Session>& session = request.session;
  const std::string& session_id = session->info().id;
  StepRequest step;
  step.connection = request.peer;
  step.actor = proto::optional_string(body, "actor", 128).value_or("default");
  step.obs = proto::signal_array(proto::required(body, "obs"), "obs", session->info().spec.obs_dim, session->max_raw_obs());
  step.reset = proto::bool_field(body, "reset", false);
  step.explore = proto::bool_field(body, "explore", true);
  if (const Value* v = body.find("seq"); v && !v->is_null()) step.seq = proto::integer_field(body, "seq", 0, INT64_MAX);
  if (const Value* v = body.find("reward"); v && !v->is_null()) {
    step.reward = proto::signal_field(body, "reward", kMaxRawReward);
    session->check_reward(*step.reward, "reward");  // refused now if scaling leaves it out of range
  }
  step.terminated = proto::bool_field(body, "terminated", false);
  step.truncated = proto::bool_field(body, "truncated", false);
  if (const Value* v = body.find("applied_action"); v && !v->is_null()) {
    step.applied_action = parse_action(*v, session->info().spec.action, "applied_action");
  }
  step.steps_left = parse_steps_left(body);
  if (const Value* v = body.find("forecast"); v && !v->is_null()) {
    step.forecast = parse_forecast(*v, *session, step.steps_left);
  }
  if (const Value* v = body.find("incumbent_action"); v && !v->is_null()) {
    step.incumbent_action = parse_incumbent_action(*v, *session);
  }
  if (const Value* v = body.find("evaluation"); v && !v->is_null()) {
    if (const bool* flag = v->get_if<bool>()) {
      if (*flag) step.evaluation = 1;
    } else {
      step.evaluation = static_cast<int>(proto::integer_field(body, "evaluation", 1, kMaxEvaluationRound));
    }
  }
  if (!resuming && context.parked.has(session_id)) {  // keep this session's order
    context.parked.park_step(request, *session);
    return std::nullopt;
  }

  ActorStreams& streams = session->streams();
  const auto now = Clock::now();
  const ActorStreams::Plan plan = streams.plan(step, now);
  if (plan.repeated) return step_reply(*plan.repeated, true);
  if (plan.new_stream) {
    const auto idle = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.actor_idle_seconds));
    for (const std::string& actor : streams.expire_idle(idle, now)) {
      spdlog::info("session {}: actor stream \"{}\" expired after {} s without a step", session_id,
                   proto::clip(actor, 128), options.actor_idle_seconds);
    }
    if (streams.size() >= options.max_actors_per_session) {
      throw proto::ProtocolError(proto::code::kLimit,
                                 "session has " + std::to_string(streams.size()) +
                                     " actor streams, the --max-actors-per-session limit: end finished streams "
                                     "with end_stream, or wait for idle ones to expire (--actor-idle-seconds)");
    }
    context.check_memory(session.get(), session->actor_stream_bytes(), "a new actor stream");
  }
  if (plan.starts_episode && step.evaluation) {  // a round may begin: it holds a copy of the policy
    context.check_memory(session.get(), session->policy_copy_bytes(), "an evaluation round's frozen policy");
  }
  if (!plan.starts_episode && session->queue_room(options.max_learner_lag) == 0) {
    if (!resuming) context.parked.park_step(request, *session);
    return std::nullopt;  // answered when the learner has taken a transition
  }
  if (context.learner != nullptr && session->plans()) {
    return begin_planned_step(context, request, resumed, std::move(step), plan, now);
  }
  const int warnings = session->input_warnings();
  const std::string actor = step.actor;  // step goes to the session
  const StepOutcome outcome = session->step(std::move(step), now);
  return step_outcome_reply(context, *session, outcome, plan, actor, warnings);
}

// An act's actions: one observation is a batch of one (row 0's noise).
std::vector<agents::Action> act_actions(Session& session, const PlannedAct& act) {
  const std::size_t rows = act.rows.size() / static_cast<std::size_t>(session.info().spec.obs_dim);
  return session.act_batch(act.rows, rows, act.explore, act.restart_noise, act.forecast, act.steps_left,
                           act.incumbent ? &*act.incumbent : nullptr);
}

// An act's reply: its actions after the guard rails that need no stream (the bounds, and
// the safe ranges' fallback).
Map act_reply(Session& session, PlannedAct& act) {
  session.book().mark_active();
  std::vector<agents::Action>& actions = act.actions;
  std::vector<bool> fallback(actions.size(), false), guarded(actions.size(), false);
  const GuardConfig guards = act.unguarded ? GuardConfig{} : session.guards();
  if (!guards.empty()) {
    const auto dim = static_cast<std::size_t>(session.info().spec.obs_dim);
    for (std::size_t i = 0; i < actions.size(); ++i) {
      const std::vector<double> row(act.rows.begin() + static_cast<std::ptrdiff_t>(i * dim),
                                    act.rows.begin() + static_cast<std::ptrdiff_t>((i + 1) * dim));
      GuardDecision decision = guard_without_stream(guards, row, std::move(actions[i]));
      fallback[i] = decision.fallback;
      guarded[i] = decision.clipped || decision.limited;
      actions[i] = std::move(decision.action);
    }
  }
  const bool any_fallback = std::find(fallback.begin(), fallback.end(), true) != fallback.end();
  const bool any_guarded = std::find(guarded.begin(), guarded.end(), true) != guarded.end();
  if (!act.batch) {
    Map reply{{"action", action_value(actions.front())}};
    if (any_fallback) reply.emplace_back("fallback", true);
    if (any_guarded) reply.emplace_back("guarded", true);
    return reply;
  }
  Array values;
  for (const auto& a : actions) values.push_back(action_value(a));
  Map reply{{"action", std::move(values)}};
  const auto flags = [](const std::vector<bool>& v) {
    Array out;
    for (bool b : v) out.emplace_back(b);
    return out;
  };
  if (any_fallback) reply.emplace_back("fallback", flags(fallback));
  if (any_guarded) reply.emplace_back("guarded", flags(guarded));
  return reply;
}

// Hands an act's plan to a learner thread, which wakes the network thread when it is done.
void start_planned_act(OpContext& context, const std::shared_ptr<Session>& session, std::shared_ptr<PlannedAct> act) {
  act->started = true;
  ParkedRequests& parked = context.parked;
  context.learner->run_soon([session, act = std::move(act), &parked] {
    try {
      act->actions = act_actions(*session, *act);
    } catch (...) {
      act->error = std::current_exception();
    }
    act->done = true;
    parked.wake();
  });
}

}  // namespace

OpResult act(OpContext& context, Request& request) {
  const ServerOptions& options = context.options;
  const Value& body = request.body;
  const std::shared_ptr<Session>& session = request.session;
  const auto& spec = session->info().spec;
  proto::Observations obs =
      proto::observations(proto::required(body, "obs"), "obs", spec.obs_dim, options.max_batch, session->max_raw_obs());
  auto act = std::make_shared<PlannedAct>();
  act->explore = proto::bool_field(body, "explore", true);
  act->restart_noise = proto::bool_field(body, "reset", false);
  act->batch = obs.batch;
  // Refused before any action is computed: the reply's size follows from the request's.
  if (const std::size_t bytes = act_reply_bytes(obs.rows, spec.action); bytes > options.max_reply_bytes) {
    throw proto::ProtocolError(proto::code::kLimit,
                               "the reply to " + std::to_string(obs.rows) + " observations would take about " +
                                   std::to_string(bytes) + " bytes, the limit is " +
                                   std::to_string(options.max_reply_bytes) +
                                   " (--max-reply-bytes): send fewer observations per request");
  }
  if (const std::size_t rows = session->act_row_noises(); obs.rows > rows) {
    context.check_memory(session.get(), (obs.rows - rows) * session->act_row_noise_bytes(),
                         "exploration streams for " + std::to_string(obs.rows) + " act rows");
  }
  act->unguarded = proto::bool_field(body, "unguarded", false);
  // What a plan reads goes with one observation.
  const auto one_observation = [&](const std::string& field) {
    if (obs.batch) {
      throw proto::ProtocolError(proto::code::kBadField, field + " goes with one observation, not a batch of " +
                                                             std::to_string(obs.rows));
    }
  };
  act->steps_left = parse_steps_left(body);
  if (act->steps_left > 0) one_observation("steps_left");
  if (const Value* v = body.find("forecast"); v && !v->is_null()) {
    one_observation("forecast");
    act->forecast = parse_forecast(*v, *session, act->steps_left);
  }
  if (const Value* v = body.find("incumbent_action"); v && !v->is_null()) {
    one_observation("incumbent_action");
    act->incumbent = parse_incumbent_action(*v, *session);
  }
  act->rows = std::move(obs.values);
  if (context.learner != nullptr && session->plans()) {
    // Planned by a learner thread, after what the session already has waiting.
    const bool first = !context.parked.has(session->info().id);
    context.parked.park(ParkedRequest{request.envelope(), {}, {}, 0, {}, {}, nullptr, act}, *session);
    if (first) start_planned_act(context, session, act);
    return std::nullopt;
  }
  act->actions = act_actions(*session, *act);
  return act_reply(*session, *act);
}

OpResult resume_planned_act(OpContext& context, ParkedRequest& parked) {
  PlannedAct& act = *parked.planned_act;
  const std::shared_ptr<Session>& session = parked.request.session;
  if (!act.started) {  // it has reached the front
    start_planned_act(context, session, parked.planned_act);
    return std::nullopt;
  }
  if (!act.done.load()) return std::nullopt;
  if (act.error) std::rethrow_exception(act.error);
  return act_reply(*session, act);
}

OpResult step(OpContext& context, Request& request) { return run_step(context, request, nullptr); }

OpResult resume_step(OpContext& context, ParkedRequest& parked) { return run_step(context, parked.request, &parked); }

OpResult finish_planned_step(OpContext& context, ParkedRequest& parked) {
  PlannedStep& planned = *parked.planned;
  if (!planned.done.load()) return std::nullopt;
  Session& session = *parked.request.session;
  const std::string actor = planned.started.step.actor;
  if (planned.error) std::rethrow_exception(planned.error);  // as a failed act inline: the stream is not finished
  const StepOutcome outcome = session.finish_step(std::move(planned.started), std::move(planned.action), Clock::now());
  return step_outcome_reply(context, session, outcome, planned.stream_plan, actor, planned.input_warnings);
}

OpResult observe(OpContext& context, Request& request) {
  const Value& body = request.body;
  const std::shared_ptr<Session>& session = request.session;
  const auto& spec = session->info().spec;
  const auto* list = proto::required(body, "transitions").get_if<Array>();
  if (list == nullptr) throw proto::ProtocolError(proto::code::kBadField, "transitions must be an array");
  if (list->size() > context.options.max_batch) {
    throw proto::ProtocolError(proto::code::kLimit, "transitions has " + std::to_string(list->size()) +
                                                        " entries, the limit is " +
                                                        std::to_string(context.options.max_batch));
  }
  // All are validated before any is learned.
  ParkedRequest parked{request.envelope(), {}, {}, 0, {}, {}, nullptr, nullptr};  // validated: no body kept
  if (const Value* source = body.find("source"); source && !source->is_null()) {
    parked.source = source_batch(*source);
  }
  for (std::size_t i = 0; i < list->size(); ++i) {
    const Value& t = (*list)[i];
    const std::string at = "transitions[" + std::to_string(i) + "].";
    if (t.get_if<Map>() == nullptr) throw proto::ProtocolError(proto::code::kBadField, at + " must be a map");
    RawTransition p;
    p.obs = proto::signal_array(proto::required(t, "obs"), at + "obs", spec.obs_dim, session->max_raw_obs());
    p.action = parse_action(proto::required(t, "action"), spec.action, at + "action");
    p.reward = proto::signal_field(t, "reward", kMaxRawReward);
    session->check_reward(p.reward, at + "reward");
    p.next_obs = proto::signal_array(proto::required(t, "next_obs"), at + "next_obs", spec.obs_dim, session->max_raw_obs());
    p.terminated = proto::bool_field(t, "terminated", false);
    p.truncated = proto::bool_field(t, "truncated", false);
    parked.transitions.push_back(std::move(p));
  }
  if (!context.parked.has(session->info().id)) {
    if (auto reply = queue_transitions(context, *session, parked)) return reply;
  }
  context.parked.park(std::move(parked), *session);
  return std::nullopt;
}

OpResult queue_transitions(OpContext& context, Session& session, ParkedRequest& parked) {
  const ServerOptions& options = context.options;
  SourceBatch* source = parked.source ? &*parked.source : nullptr;
  // Checked when its first row is queued, after every batch before it in the session's order.
  if (source != nullptr && !source->checked) {
    if (check_source(session, *source, parked.transitions.size()) == SourceVerdict::duplicate) {
      return Map{{"observed", std::int64_t{0}}, {"duplicates", static_cast<std::int64_t>(parked.transitions.size())},
                 {"source", source_value(session, source->name)}};
    }
    source->checked = true;
  }
  // Transitions the session holds in its input warm-up take no room in the queue: ask again.
  std::size_t n = 0;
  const int warnings = session.input_warnings();
  for (;;) {
    const std::size_t remaining = parked.transitions.size() - parked.queued;
    const std::size_t room = std::min(session.queue_room(options.max_learner_lag, remaining), remaining);
    if (room == 0) break;
    for (std::size_t k = 0; k < room; ++k) {
      const RawTransition& t = parked.transitions[parked.queued++];
      if (source != nullptr) {
        session.learn_imported(t, source->name, source->import_id);
      } else {
        session.learn(t);
      }
    }
    n += room;
  }
  if (n > 0) context.wake_learner();
  if (n > 0) session.book().mark_active();
  if (session.input_warnings() != warnings) parked.input_warning = session.input_warning();
  if (parked.queued < parked.transitions.size()) return std::nullopt;
  Map reply{{"observed", static_cast<std::int64_t>(parked.transitions.size())}};
  if (source != nullptr) {
    session.book().verify_source(source->name, source->first + static_cast<std::int64_t>(parked.transitions.size()),
                                 source->digest);
    reply.emplace_back("source", source_value(session, source->name));
  }
  if (!parked.input_warning.empty()) reply.emplace_back("input_warning", parked.input_warning);
  return reply;
}

}  // namespace tcrl::service::ops
