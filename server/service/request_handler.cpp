#include "service/request_handler.h"

#include <algorithm>
#include <chrono>

#include <spdlog/spdlog.h>

#include "agents/agent_factory.h"
#include "agents/session_presets.h"
#include "agents/settings.h"
#include "proto/codec.h"
#include "proto/error.h"
#include "proto/fields.h"
#include "service/policy_export.h"
#include "service/reply.h"
#include "proto/utf8.h"

namespace tcrl::service {
namespace {

using proto::Array;
using proto::Map;
using proto::Value;

// An integer (discrete), an array (box), or {"discrete": k, "continuous": [...]} (hybrid).
Value action_value(const agents::Action& a) {
  if (a.continuous.empty()) return Value(a.discrete);
  Array values;
  for (float v : a.continuous) values.emplace_back(static_cast<double>(v));
  if (a.discrete < 0) return Value(std::move(values));
  return Value(Map{{"discrete", a.discrete}, {"continuous", std::move(values)}});
}

// The action a transition carries, checked against the session's space.
agents::Action parse_action(const Value& v, const agents::ActionSpace& space, const std::string& field) {
  agents::Action action;
  if (space.has_discrete() && !space.low.empty()) {
    if (v.get_if<Map>() == nullptr) {
      throw proto::ProtocolError(proto::code::kBadField,
                                 field + " must be a hybrid action {\"discrete\": k, \"continuous\": [...]}");
    }
    agents::ActionSpace discrete = agents::ActionSpace::discrete(space.n);
    agents::ActionSpace box = agents::ActionSpace::box(space.low, space.high);
    action.discrete = parse_action(proto::required(v, "discrete"), discrete, field + ".discrete").discrete;
    action.continuous = parse_action(proto::required(v, "continuous"), box, field + ".continuous").continuous;
    return action;
  }
  if (space.has_discrete()) {
    const auto* i = v.get_if<std::int64_t>();
    if (i == nullptr || *i < 0 || *i >= space.n) {
      throw proto::ProtocolError(proto::code::kBadField, field + " must be an integer action in 0.." +
                                                             std::to_string(space.n - 1));
    }
    action.discrete = static_cast<int>(*i);
    return action;
  }
  action.continuous = proto::float_array(v, field, space.low.size());
  for (std::size_t j = 0; j < action.continuous.size(); ++j) {
    if (action.continuous[j] < space.low[j] || action.continuous[j] > space.high[j]) {
      throw proto::ProtocolError(proto::code::kBadField, field + "[" + std::to_string(j) + "] = " +
                                                             std::to_string(action.continuous[j]) +
                                                             " is outside the action box");
    }
  }
  return action;
}

Value stats_value(const PublishedStats& published) {
  const agents::AgentStats& s = published.agent;
  Map m = {{"gradient_steps", s.gradient_steps},
           {"target_updates", s.target_updates},
           {"skipped_target_updates", s.skipped_target_updates},
           {"nonfinite_steps", s.nonfinite_steps},
           {"last_td_loss", static_cast<double>(s.last_td_loss)},
           {"last_tc_loss", static_cast<double>(s.last_tc_loss)},
           {"td_loss", published.smoothed_td_loss},
           {"tc_loss", published.smoothed_tc_loss},
           {"replay_size", s.replay_size},
           {"nets_finite", published.nets_finite},
           {"learning", s.learning}};
  if (s.epsilon) m.emplace_back("epsilon", static_cast<double>(*s.epsilon));
  if (s.noise_scale) m.emplace_back("noise_scale", static_cast<double>(*s.noise_scale));
  return Value(std::move(m));
}

// How the session scales its inputs (as configured, and what applies now), its warm-up,
// and the running statistics when it keeps them.
Value inputs_value(const agents::InputScaler& scaler, std::size_t held) {
  const agents::InputConfig& c = scaler.config();
  Map m = {{"obs_scaling", agents::obs_scaling_name(c.obs_scaling)},
           {"scaled_as", agents::obs_scaling_name(scaler.mode())},
           {"reward_scale", static_cast<double>(c.reward_scale)},
           {"reward_scaling", agents::reward_scaling_name(c.reward_scaling)},
           {"reward_factor", scaler.reward_factor()},
           {"warming_up", scaler.warming_up()},
           {"warmup_steps", scaler.warmup_steps()},
           {"held_transitions", static_cast<std::int64_t>(held)}};
  if (scaler.mode() == agents::ObsScaling::running) {
    m.emplace_back("obs_count", scaler.count());
    m.emplace_back("obs_frozen", scaler.frozen());
    m.emplace_back("obs_mean", proto::number_array(scaler.mean()));
    m.emplace_back("obs_std", proto::number_array(scaler.std()));
  }
  return Value(std::move(m));
}

// A step's reply: the next action, or the episode's end (its return and length, and no
// action); repeated when it answers a retry again.
Map step_reply(const StepOutcome& outcome, bool repeated) {
  Map reply;
  if (outcome.episode_return) {
    reply.emplace_back("episode_return", *outcome.episode_return);
    reply.emplace_back("episode_length", outcome.episode_length);
  }
  reply.emplace_back("action", outcome.action ? action_value(*outcome.action) : Value());
  if (repeated) reply.emplace_back("repeated", true);
  return reply;
}

double unix_seconds(std::chrono::system_clock::time_point t) {
  return std::chrono::duration<double>(t.time_since_epoch()).count();
}

// When the last good checkpoint was written (Unix seconds) and what it held; the last
// failure's reason and time while no good one has followed it.
Value checkpoint_value(const CheckpointStatus& status) {
  Map m;
  m.reserve(6);  // also keeps GCC 12 from a false -Warray-bounds at -O3
  if (status.written_at) {
    const double age = std::chrono::duration<double>(std::chrono::system_clock::now() - *status.written_at).count();
    m.emplace_back("written_at", unix_seconds(*status.written_at));
    m.emplace_back("age_seconds", std::max(0.0, age));
    m.emplace_back("env_steps", status.env_steps);
    m.emplace_back("path", status.path);
  } else {
    m.emplace_back("written_at", Value());
  }
  if (!status.error.empty() && status.failed_at) {
    m.emplace_back("error", status.error);
    m.emplace_back("failed_at", unix_seconds(*status.failed_at));
  }
  return Value(std::move(m));
}

// The action space as create takes it: {"n": k}, {"low": [...], "high": [...]}, or both.
Value action_space_value(const agents::ActionSpace& space) {
  Map m;
  if (space.has_discrete()) m.emplace_back("n", space.n);
  if (!space.low.empty()) {
    m.emplace_back("low", proto::number_array(std::vector<double>(space.low.begin(), space.low.end())));
    m.emplace_back("high", proto::number_array(std::vector<double>(space.high.begin(), space.high.end())));
  }
  return Value(std::move(m));
}

// What a session is, for stats and list: how it was made and when it was last used.
void add_description(Map& m, const Session& session) {
  const SessionInfo& info = session.info();
  m.emplace_back("algo", info.spec.algo);
  m.emplace_back("name", info.name);
  m.emplace_back("obs_dim", info.spec.obs_dim);
  m.emplace_back("action", action_space_value(info.spec.action));
  m.emplace_back("seed", static_cast<std::int64_t>(info.spec.seed));
  Map config;
  for (const auto& [name, value] : session.effective_config()) config.emplace_back(name, value);
  m.emplace_back("config", std::move(config));
  m.emplace_back("created_at", session.created_at() > 0 ? Value(session.created_at()) : Value());
  m.emplace_back("last_active_at", session.last_active_at() > 0 ? Value(session.last_active_at()) : Value());
}

// One history entry; env_steps and time are null when not known (restored from format < 5).
Value episode_value(std::int64_t episode, const EpisodeRecord& e) {
  return Value(Map{{"episode", episode},
                   {"return", e.episode_return},
                   {"length", e.length},
                   {"env_steps", e.env_steps >= 0 ? Value(e.env_steps) : Value()},
                   {"time", e.time > 0 ? Value(e.time) : Value()},
                   {"actor", e.actor}});
}

// One configure op: when, at which env step, by whom (with CURVE: the key's name), and each
// setting's old and new value.
Map config_change_fields(const ConfigChange& change) {
  Array changes;
  for (const SettingChange& c : change.changes) changes.emplace_back(Map{{"name", c.name}, {"from", c.from}, {"to", c.to}});
  Map m = {{"time", change.time}, {"env_steps", change.env_steps}, {"changes", std::move(changes)}};
  if (!change.client.empty()) m.emplace_back("client", change.client);
  return m;
}

// Bytes of an act reply for rows actions, at most: msgpack float64 is 9 bytes, an int at
// most 9, an array header 5, and the envelope well under 64 plus the id.
std::size_t act_reply_bytes(std::size_t rows, const agents::ActionSpace& space) {
  const std::size_t action = (space.has_discrete() ? 9 : 0) + (space.low.empty() ? 0 : 5 + 9 * space.low.size()) +
                             (space.has_discrete() && !space.low.empty() ? 32 : 0);  // a hybrid map's keys
  return 5 + rows * action + 64 + 256;
}

// A raw reward may be as large as this; after reward_scale it must be within the core's ±1e6.
constexpr double kMaxRawReward = 1e30;

}  // namespace

RequestHandler::RequestHandler(const ServerOptions& options, SessionRegistry& registry, Learner* learner,
                               CheckpointWriter* writer, Mailbox& mailbox, const ClientKeys* keys, Metrics* metrics)
    : options_(options),
      registry_(registry),
      learner_(learner),
      writer_(writer),
      mailbox_(mailbox),
      keys_(keys),
      metrics_(metrics) {}

std::optional<std::string> RequestHandler::answer(const Value& id, const std::function<std::optional<Map>()>& run,
                                                  Outcome* outcome) {
  Outcome ignored;
  Outcome& out = outcome != nullptr ? *outcome : ignored;
  out = Outcome{};
  try {
    std::optional<Map> fields = run();
    if (!fields) return std::nullopt;
    return ok_reply(id, std::move(*fields), options_.max_reply_bytes);
  } catch (const proto::ProtocolError& e) {
    out = {e.code(), e.what()};
    Map extra;
    if (e.retry_after_ms()) extra.emplace_back("retry_after_ms", *e.retry_after_ms());
    return error_reply(id, e.code(), e.what(), std::move(extra));
  } catch (const agents::ConfigError& e) {
    out = {proto::code::kBadField, e.what()};
    return error_reply(id, proto::code::kBadField, e.what());
  } catch (const std::exception& e) {
    out = {proto::code::kInternal, e.what()};
    // Requests are validated before they reach an agent, so anything else (a shape an
    // agent refuses, say) is the server's fault, not the client's.
    spdlog::error("internal error: {}", e.what());
    return error_reply(id, proto::code::kInternal, e.what());
  }
}

std::optional<std::string> RequestHandler::handle(std::string peer, std::string_view body, std::string client) {
  const auto started = std::chrono::steady_clock::now();
  Request request{std::move(peer), std::move(client), {}, {}, {}, {}, {}};
  Outcome outcome;
  // request.id is filled as soon as the envelope is read, so even a failure echoes it.
  auto reply = answer(
      request.id,
      [&]() -> std::optional<Map> {
        request.raw = body;
        request.body = proto::decode(body, options_.max_message_bytes);
        request.op = proto::parse_envelope(request.body, request.id).op;
        return dispatch(request);
      },
      &outcome);
  const bool known = std::any_of(ops().begin(), ops().end(), [&](const Op& op) { return request.op == op.name; });
  const std::string op = known ? request.op : "invalid";
  if (outcome.code != "ok") {
    spdlog::debug("rejected {}{}: {}: {}", op, request.session ? " on session " + request.session->info().id : "",
                  outcome.code, outcome.message);
  }
  if (metrics_ != nullptr) {
    metrics_->count_request(op, reply ? outcome.code : "deferred",
                            std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
  }
  return reply;
}

const std::vector<RequestHandler::Op>& RequestHandler::ops() {
  static const std::vector<Op> table = {
      {"hello", &RequestHandler::hello, false},   {"create", &RequestHandler::create, false},
      {"act", &RequestHandler::act, true},        {"step", &RequestHandler::step, true},
      {"observe", &RequestHandler::observe, true}, {"stats", &RequestHandler::stats, true},
      {"save", &RequestHandler::save, true},      {"list", &RequestHandler::list, false},
      {"close", &RequestHandler::close, true},    {"end_stream", &RequestHandler::end_stream, true},
      {"export", &RequestHandler::export_policy, true}, {"configure", &RequestHandler::configure, true},
  };
  return table;
}

std::optional<Map> RequestHandler::dispatch(Request& request) {
  for (const Op& op : ops()) {
    if (request.op != op.name) continue;
    if (op.needs_session) {
      request.session = registry_.find(proto::string_field(request.body, "session"));
      check_owner(request);
    }
    return (this->*op.run)(request);
  }
  std::vector<std::string> names;
  for (const Op& op : ops()) names.emplace_back(op.name);
  const std::string last = names.back();
  names.pop_back();
  throw proto::ProtocolError(proto::code::kUnknownOp, "op \"" + proto::clip(request.op, 64) +
                                                          "\" is unknown: expected " + agents::join(names, ", ") +
                                                          " or " + last);
}

bool RequestHandler::may_reach(const std::string& client, const std::string& owner) const {
  return keys_ == nullptr || client == owner || keys_->admin(client);
}

void RequestHandler::check_owner(const Request& request) const {
  const std::string& owner = request.session->info().owner;
  if (may_reach(request.client, owner)) return;
  spdlog::warn("client {} was refused {} on session {}, which belongs to {}", keys_->name_of(request.client),
               request.op, request.session->info().id, owner.empty() ? "no key (admins only)" : keys_->name_of(owner));
  throw proto::ProtocolError(proto::code::kUnauthorized,
                             "session " + request.session->info().id +
                                 (owner.empty() ? " was created without CURVE: only an admin key (STATE_DIR/admin-keys) may reach it"
                                                : " belongs to another client key"));
}

void RequestHandler::resume() {
  for (auto it = parked_.begin(); it != parked_.end();) {
    std::deque<Parked>& waiting = it->second;
    if (registry_.closing(it->first)) {  // answered once the close has succeeded or failed
      ++it;
      continue;
    }
    const std::shared_ptr<Session> session = registry_.find_if_open(it->first);
    while (!waiting.empty()) {
      Parked& front = waiting.front();
      const auto reply = answer(front.request.id, [&]() -> std::optional<Map> {
        if (!session) throw proto::ProtocolError(proto::code::kUnknownSession, "session " + it->first + " was closed");
        if (front.request.op == "observe") return queue_transitions(*session, front);
        if (front.request.body.is_null()) front.request.body = proto::decode(front.raw_step, options_.max_message_bytes);
        front.request.session = session;
        return step(front.request, true);
      });
      if (!reply) break;  // still no room: the ones behind it wait too
      mailbox_.post(front.request.peer, *reply);
      waiting.pop_front();
    }
    it = waiting.empty() ? parked_.erase(it) : std::next(it);
  }
}

namespace {
// How long a client whose waiting request a stopping server answered should wait before
// asking again: about what a restart takes.
constexpr std::int64_t kShutdownRetryAfterMs = 500;
}  // namespace

void RequestHandler::abandon_parked() {
  for (auto& [session_id, waiting] : parked_) {
    for (const Parked& p : waiting) {
      std::string message = "the server is shutting down";
      Map extra;
      if (p.transitions.empty() || p.queued == 0) {
        // Nothing of the request was applied, so asking again (a restarted server) is safe.
        message += "; nothing of this request was applied";
        extra.emplace_back("retry_after_ms", kShutdownRetryAfterMs);
      } else {
        message += ": " + std::to_string(p.queued) + " of this observe's " + std::to_string(p.transitions.size()) +
                   " transitions were kept, the rest were not";
      }
      mailbox_.post(p.request.peer, error_reply(p.request.id, proto::code::kUnavailable, message, std::move(extra)));
    }
  }
  parked_.clear();
}

std::size_t RequestHandler::Parked::bytes(const agents::AgentSpec& spec) const {
  const std::size_t transition = 2 * static_cast<std::size_t>(spec.obs_dim) * sizeof(double) +
                                 spec.action.low.size() * sizeof(float) + sizeof(RawTransition);
  return sizeof(Parked) + raw_step.size() + (transitions.size() - queued) * transition;
}

std::size_t RequestHandler::parked_bytes() const {
  std::size_t total = 0;
  for (const auto& [session_id, waiting] : parked_) {
    const auto session = registry_.find_if_open(session_id);
    if (!session) continue;
    for (const Parked& p : waiting) total += p.bytes(session->info().spec);
  }
  return total;
}

void RequestHandler::park(Parked parked, const Session& session) {
  const std::string& session_id = session.info().id;
  const auto found = parked_.find(session_id);
  const std::size_t waiting = found == parked_.end() ? 0 : found->second.size();
  // One waiting request per actor stream is the normal case; beyond that a client is
  // sending without waiting for replies.
  if (waiting >= options_.max_actors_per_session) {
    throw proto::ProtocolError(proto::code::kLimit,
                               std::to_string(waiting) + " requests already wait for session " + session_id +
                                   "'s learner (the limit is --max-actors-per-session); retry when one is answered",
                               100);
  }
  std::size_t session_waiting = parked.bytes(session.info().spec);
  if (found != parked_.end()) {
    for (const Parked& p : found->second) session_waiting += p.bytes(session.info().spec);
  }
  registry_.check_memory(&session, session_waiting, parked_bytes() + parked.bytes(session.info().spec),
                         "the requests waiting for this session's learner");
  parked_[session_id].push_back(std::move(parked));
}

void RequestHandler::park_step(const Request& request, const Session& session) {
  // Kept as its bytes: a decoded body of numbers takes several times more.
  park(Parked{Request{request.peer, request.client, request.id, request.op, Value(), {}, {}}, std::string(request.raw), {}, 0, {}}, session);
}

std::optional<Map> RequestHandler::hello(Request& request) {
  Array algos;
  for (const auto& a : agents::algorithms()) algos.emplace_back(a.name);
  Array names;
  for (const Op& op : ops()) names.emplace_back(op.name);
  return Map{{"server", "tcrl"},
          {"version", TCRL_VERSION},
          {"protocol", proto::kProtocolVersion},
          {"algos", std::move(algos)},
          {"ops", std::move(names)},
          {"learner", options_.sync_learner ? "sync" : "async"},
          {"learner_threads", static_cast<std::int64_t>(learner_ != nullptr ? learner_->threads() : 0)},
          {"curve", keys_ != nullptr},
          {"client", keys_ == nullptr ? Value()
                                      : Value(Map{{"key", request.client},
                                                  {"name", keys_->name_of(request.client)},
                                                  {"admin", keys_->admin(request.client)}})},
          {"limits", Map{{"max_message_bytes", static_cast<std::int64_t>(options_.max_message_bytes)},
                         {"max_reply_bytes", static_cast<std::int64_t>(options_.max_reply_bytes)},
                         {"max_unread_replies", static_cast<std::int64_t>(options_.max_unread_replies)},
                         {"max_sessions", static_cast<std::int64_t>(options_.max_sessions)},
                         {"max_actors_per_session", static_cast<std::int64_t>(options_.max_actors_per_session)},
                         {"max_batch", static_cast<std::int64_t>(options_.max_batch)},
                         {"max_learner_lag", static_cast<std::int64_t>(options_.max_learner_lag)},
                         {"max_session_mb", static_cast<std::int64_t>(options_.max_session_mb)},
                         {"max_total_mb", static_cast<std::int64_t>(options_.max_total_mb)},
                         {"max_abs_value", proto::kMaxMagnitude}}}};
}

void RequestHandler::check_memory(const Session* session, std::size_t extra_bytes, const std::string& what) const {
  registry_.check_memory(session, extra_bytes, parked_bytes() + extra_bytes, what);
}

std::optional<Map> RequestHandler::create(Request& request) {
  const Value& body = request.body;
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
  const auto session = registry_.create(name, std::move(spec), parked_bytes(), request.client);
  spdlog::info("session {} created: {} {}{}", session->info().id, session->info().spec.algo, name,
               keys_ == nullptr ? "" : " for client " + keys_->name_of(request.client));
  return Map{{"session", session->info().id}};
}

std::optional<Map> RequestHandler::act(Request& request) {
  const Value& body = request.body;
  const std::shared_ptr<Session>& session = request.session;
  const auto& spec = session->info().spec;
  const proto::Observations obs =
      proto::observations(proto::required(body, "obs"), "obs", spec.obs_dim, options_.max_batch, session->max_raw_obs());
  const bool explore = proto::bool_field(body, "explore", true);
  const bool restart_noise = proto::bool_field(body, "reset", false);
  // Refused before any action is computed: the reply's size follows from the request's.
  if (const std::size_t bytes = act_reply_bytes(obs.rows, spec.action); bytes > options_.max_reply_bytes) {
    throw proto::ProtocolError(proto::code::kLimit,
                               "the reply to " + std::to_string(obs.rows) + " observations would take about " +
                                   std::to_string(bytes) + " bytes, the limit is " +
                                   std::to_string(options_.max_reply_bytes) +
                                   " (--max-reply-bytes): send fewer observations per request");
  }
  if (const std::size_t rows = session->act_streams(); obs.rows > rows) {
    check_memory(session.get(), (obs.rows - rows) * session->act_stream_bytes(),
                 "exploration streams for " + std::to_string(obs.rows) + " act rows");
  }
  // One observation is a batch of one: row 0's act stream.
  const auto actions = session->act_batch(obs.values, obs.rows, explore, restart_noise);
  session->mark_active();
  if (!obs.batch) return Map{{"action", action_value(actions.front())}};
  Array values;
  for (const auto& a : actions) values.push_back(action_value(a));
  return Map{{"action", std::move(values)}};
}

std::optional<Map> RequestHandler::step(Request& request, bool resuming) {
  const Value& body = request.body;
  const std::shared_ptr<Session>& session = request.session;
  const std::string& session_id = session->info().id;
  StepRequest step;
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
  if (!resuming && has_parked(session_id)) {  // keep this session's order
    park_step(request, *session);
    return std::nullopt;
  }

  ActorStreams& streams = session->streams();
  const ActorStreams::Plan plan = streams.plan(step);
  if (plan.repeated) return step_reply(*plan.repeated, true);
  if (plan.new_stream) {
    const auto now = Clock::now();
    const auto idle = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options_.actor_idle_seconds));
    for (const std::string& actor : streams.expire_idle(idle, now)) {
      spdlog::info("session {}: actor stream \"{}\" expired after {} s without a step", session_id,
                   proto::clip(actor, 128), options_.actor_idle_seconds);
    }
    if (streams.size() >= options_.max_actors_per_session) {
      throw proto::ProtocolError(proto::code::kLimit,
                                 "session has " + std::to_string(streams.size()) +
                                     " actor streams, the --max-actors-per-session limit: end finished streams "
                                     "with end_stream, or wait for idle ones to expire (--actor-idle-seconds)");
    }
    check_memory(session.get(), session->actor_stream_bytes(), "a new actor stream");
  }
  if (!plan.starts_episode && session->room(options_.max_learner_lag, options_.sync_learner) == 0) {
    if (!resuming) park_step(request, *session);
    return std::nullopt;  // answered when the learner has taken a transition
  }
  const std::string actor = plan.new_stream ? step.actor : std::string();
  const int warnings = session->input_warnings();
  const StepOutcome outcome = streams.step(*session, std::move(step), options_.sync_learner, Clock::now());
  session->mark_active();
  if (plan.new_stream) {
    spdlog::info("session {}: actor stream \"{}\" joined ({} streams)", session_id, proto::clip(actor, 128),
                 streams.size());
  }
  if (!plan.starts_episode && learner_ != nullptr) learner_->notify();
  Map reply = step_reply(outcome, false);
  // What the session just said of its inputs reaches the client that brought them.
  if (session->input_warnings() != warnings) reply.emplace_back("input_warning", session->input_warning());
  return reply;
}

std::optional<Map> RequestHandler::observe(Request& request) {
  const Value& body = request.body;
  const std::shared_ptr<Session>& session = request.session;
  const auto& spec = session->info().spec;
  const auto* list = proto::required(body, "transitions").get_if<Array>();
  if (list == nullptr) throw proto::ProtocolError(proto::code::kBadField, "transitions must be an array");
  if (list->size() > options_.max_batch) {
    throw proto::ProtocolError(proto::code::kLimit, "transitions has " + std::to_string(list->size()) +
                                                        " entries, the limit is " + std::to_string(options_.max_batch));
  }
  // All are validated before any is learned.
  Parked parked{Request{request.peer, request.client, request.id, request.op, Value(), {}, {}}, {}, {}, 0, {}};  // validated: no body kept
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
  if (!has_parked(session->info().id)) {
    if (auto reply = queue_transitions(*session, parked)) return reply;
  }
  park(std::move(parked), *session);
  return std::nullopt;
}

// Queues as many of the observe's transitions as there is room for; the reply once all are.
std::optional<Map> RequestHandler::queue_transitions(Session& session, Parked& parked) {
  // Transitions the session holds in its input warm-up take no room in the queue: ask again.
  std::size_t n = 0;
  const int warnings = session.input_warnings();
  for (;;) {
    const std::size_t remaining = parked.transitions.size() - parked.queued;
    const std::size_t room = std::min(session.room(options_.max_learner_lag, options_.sync_learner, remaining), remaining);
    if (room == 0) break;
    for (std::size_t k = 0; k < room; ++k) session.learn(parked.transitions[parked.queued++], options_.sync_learner);
    n += room;
  }
  if (n > 0 && learner_ != nullptr) learner_->notify();
  if (n > 0) session.mark_active();
  if (session.input_warnings() != warnings) parked.input_warning = session.input_warning();
  if (parked.queued < parked.transitions.size()) return std::nullopt;
  Map reply{{"observed", static_cast<std::int64_t>(parked.transitions.size())}};
  if (!parked.input_warning.empty()) reply.emplace_back("input_warning", parked.input_warning);
  return reply;
}

std::optional<Map> RequestHandler::stats(Request& request) {
  const std::shared_ptr<Session>& session = request.session;
  const Value& body = request.body;
  const Value* last = body.find("last_episodes");
  const Value* since = body.find("since_episode");
  if (last != nullptr && since != nullptr) {
    throw proto::ProtocolError(proto::code::kBadField, "give last_episodes or since_episode, not both");
  }
  const std::deque<EpisodeRecord>& history = session->history();
  const std::int64_t first_kept = session->episodes() - static_cast<std::int64_t>(history.size());
  std::size_t from = 0;  // into history
  if (last != nullptr) {
    const auto n = static_cast<std::size_t>(proto::integer_field(body, "last_episodes", 0, INT64_MAX));
    from = history.size() - std::min(n, history.size());
  } else if (since != nullptr) {
    const std::int64_t k = proto::integer_field(body, "since_episode", 0, INT64_MAX);
    from = static_cast<std::size_t>(std::clamp<std::int64_t>(k - first_kept, 0, static_cast<std::int64_t>(history.size())));
  }
  const PublishedStats published = session->published_stats();
  Map stats = std::get<Map>(stats_value(published).data);
  Array returns;
  Array entries;
  for (std::size_t i = from; i < history.size(); ++i) {
    returns.emplace_back(history[i].episode_return);
    if (last != nullptr || since != nullptr) entries.push_back(episode_value(first_kept + static_cast<std::int64_t>(i), history[i]));
  }
  const EpisodeSummary episodes = session->episode_summary();
  stats.emplace_back("env_steps", session->env_steps());
  stats.emplace_back("episodes", session->episodes());
  stats.emplace_back("returns", std::move(returns));
  if (last != nullptr || since != nullptr) stats.emplace_back("history", std::move(entries));
  stats.emplace_back("summary", Map{{"episodes", episodes.episodes},
                                    {"last_return", episodes.last_return ? Value(*episodes.last_return) : Value()},
                                    {"mean_return_100", episodes.mean_return_100 ? Value(*episodes.mean_return_100) : Value()},
                                    {"td_loss", published.smoothed_td_loss},
                                    {"tc_loss", published.smoothed_tc_loss},
                                    {"env_steps_per_s", session->rates().env_steps_per_second()},
                                    {"gradient_steps_per_s", session->rates().gradient_steps_per_second()}});
  stats.emplace_back("actors", static_cast<std::int64_t>(session->streams().size()));
  stats.emplace_back("pending_transitions", static_cast<std::int64_t>(session->pending()));
  add_description(stats, *session);
  if (keys_ != nullptr) stats.emplace_back("owner", keys_->name_of(session->info().owner));
  stats.emplace_back("inputs", inputs_value(session->input_scaler(), session->held_transitions()));
  if (!session->input_warning().empty()) stats.emplace_back("input_warning", session->input_warning());
  if (writer_ != nullptr) stats.emplace_back("checkpoint", checkpoint_value(session->checkpoint_status()));
  Array configured;
  for (const ConfigChange& change : session->config_changes()) {
    configured.emplace_back(config_change_fields(change));
  }
  stats.emplace_back("configured", std::move(configured));
  return Map{{"stats", std::move(stats)}};
}

std::optional<Map> RequestHandler::configure(Request& request) {
  const Value* settings = request.body.find("settings");
  if (settings == nullptr) {
    throw proto::ProtocolError(proto::code::kBadField,
                               "configure needs settings: a map of live settings, e.g. {\"lr\": 0.0005, \"learning\": false}");
  }
  agents::Settings changes;
  for (auto& [key, value] : proto::config_map(*settings, "settings")) changes[key] = value;
  const std::shared_ptr<Session> session = request.session;
  session->check_configure(changes);  // a bad one is told at once, not after the writer's queue
  auto apply = [session, changes, client = keys_ != nullptr ? keys_->name_of(request.client) : std::string()]() {
    const ConfigChange change = session->configure(changes, client);
    Map fields = config_change_fields(change);
    fields.insert(fields.begin(), {"session", session->info().id});
    fields.emplace_back("learning", session->published_stats().agent.learning);
    return fields;
  };
  if (writer_ == nullptr) {  // no checkpoints: applied here, at once
    struct WakeLearner {    // it skipped the session meanwhile, whatever the outcome
      Learner* learner;
      ~WakeLearner() {
        if (learner != nullptr) learner->notify();
      }
    } wake{learner_};
    return apply();
  }
  writer_->change_and_save(session, std::move(apply), request.peer, request.id);  // answered once it is on disk
  return std::nullopt;
}

std::optional<Map> RequestHandler::list(Request& request) {
  Array sessions;
  for (const auto& s : registry_.snapshot()) {
    if (!may_reach(request.client, s->info().owner)) continue;  // with CURVE, a client sees its own
    Map entry = {{"session", s->info().id}, {"env_steps", s->env_steps()}, {"episodes", s->episodes()}};
    add_description(entry, *s);
    if (keys_ != nullptr) entry.emplace_back("owner", keys_->name_of(s->info().owner));
    sessions.emplace_back(std::move(entry));
  }
  // Still being read from their checkpoints: their requests are answered unavailable, with a
  // retry hint. Shown to the owner their checkpoint names (and to admins).
  for (const auto& [id, owner] : registry_.restoring()) {
    if (may_reach(request.client, owner)) sessions.emplace_back(Map{{"session", id}, {"restoring", true}});
  }
  return Map{{"sessions", std::move(sessions)}};
}

std::optional<Map> RequestHandler::save(Request& request) {
  if (writer_ == nullptr) {
    throw proto::ProtocolError(proto::code::kUnavailable,
                               "this server has no --state-dir; start it with one to save sessions");
  }
  writer_->save(request.session, request.peer, request.id);  // answered once the file is on disk
  return std::nullopt;
}

std::optional<Map> RequestHandler::end_stream(Request& request) {
  const std::string actor = proto::string_field(request.body, "actor", 128);
  if (has_parked(request.session->info().id)) {  // a waiting step of this stream must not lose its stream
    throw proto::ProtocolError(proto::code::kLimit,
                               "session " + request.session->info().id +
                                   " has requests waiting for its learner; end the stream once they are answered",
                               100);
  }
  const bool ended = request.session->streams().end(actor);
  return Map{{"session", request.session->info().id}, {"actor", actor}, {"ended", ended}};
}

std::optional<Map> RequestHandler::export_policy(Request& request) {
  return Map{{"policy", service::export_policy(*request.session)}};
}

std::optional<Map> RequestHandler::close(Request& request) {
  const bool discard = proto::bool_field(request.body, "discard", false);
  const std::string id = request.session->info().id;
  if (writer_ == nullptr) {
    registry_.close(id);
    spdlog::info("session {} closed", id);
    resume();  // the session's parked requests are answered unknown_session
    return Map{{"session", id}};
  }
  // Out of reach meanwhile; answered once its final state is kept aside (or, with discard,
  // once it is gone), and back as it was if that fails. Its parked requests wait for that.
  registry_.begin_close(id);
  spdlog::info("session {} closing{}", id, discard ? ", its checkpoints to be discarded" : "");
  writer_->close(std::move(request.session), discard, request.peer, request.id);
  return std::nullopt;
}

}  // namespace tcrl::service
