#include "service/request_handler.h"

#include <chrono>

#include <spdlog/spdlog.h>

#include "agents/settings.h"
#include "proto/codec.h"
#include "proto/error.h"
#include "proto/fields.h"
#include "proto/utf8.h"
#include "service/ops/feed_ops.h"
#include "service/ops/session_ops.h"
#include "service/ops/status_ops.h"
#include "service/reply.h"

namespace tcrl::service {

using proto::Map;
using proto::Value;

RequestHandler::RequestHandler(const ServerOptions& options, SessionRegistry& registry, Learner* learner,
                               CheckpointWriter* writer, Mailbox& mailbox, const ClientKeys* keys, Metrics* metrics)
    : options_(options),
      registry_(registry),
      metrics_(metrics),
      access_(keys != nullptr ? key_access(*keys) : open_access()),
      parked_(options, registry, mailbox,
              [this](ParkedRequest& parked, const std::shared_ptr<Session>& session) { return rerun(parked, session); }),
      durability_(writer != nullptr ? on_disk(*writer, registry) : in_memory(registry, parked_, learner)),
      context_{options, registry, learner, *durability_, *access_, parked_, {}, {}} {
  for (const Route& r : routes()) context_.op_names.emplace_back(r.name);
}

const std::vector<RequestHandler::Route>& RequestHandler::routes() {
  static const std::vector<Route> table = {
      {"hello", &ops::hello, false},     {"create", &ops::create, false},
      {"act", &ops::act, true},          {"step", &ops::step, true},
      {"observe", &ops::observe, true},  {"stats", &ops::stats, true},
      {"save", &ops::save, true},        {"list", &ops::list, false},
      {"close", &ops::close, true},      {"end_stream", &ops::end_stream, true},
      {"export", &ops::export_policy, true}, {"configure", &ops::configure, true},
      {"train_offline", &ops::train_offline, true},
  };
  return table;
}

const RequestHandler::Route* RequestHandler::find_route(const std::string& op) {
  for (const Route& r : routes()) {
    if (op == r.name) return &r;
  }
  return nullptr;
}

const RequestHandler::Route& RequestHandler::route(const std::string& op) {
  if (const Route* found = find_route(op)) return *found;
  std::vector<std::string> names;
  for (const Route& r : routes()) names.emplace_back(r.name);
  const std::string last = names.back();
  names.pop_back();
  throw proto::ProtocolError(proto::code::kUnknownOp, "op \"" + proto::clip(op, 64) + "\" is unknown: expected " +
                                                          agents::join(names, ", ") + " or " + last);
}

std::optional<std::string> RequestHandler::answer(const Value& id, const std::function<ops::OpResult()>& run,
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

std::optional<std::string> RequestHandler::handle(std::string peer, std::string_view body, std::string client,
                                                  bool chose_routing_id, Connection connection,
                                                  DecodedRequest* decoded) {
  const auto started = std::chrono::steady_clock::now();
  Request request(std::move(peer), std::move(client), chose_routing_id, connection);
  const Route* routed = nullptr;
  Outcome outcome;
  // request.id is filled as soon as the envelope is read, so even a failure echoes it.
  auto reply = answer(
      request.id,
      [&]() -> ops::OpResult {
        request.raw = body;
        if (decoded == nullptr) {
          request.body = proto::decode(body, options_.max_message_bytes);
        } else if (decoded->error) {
          std::rethrow_exception(decoded->error);
        } else {
          request.body = std::move(decoded->body);
        }
        request.op = proto::parse_envelope(request.body, request.id).op;
        routed = &route(request.op);
        return run(*routed, request);
      },
      &outcome);
  const std::string op = routed != nullptr ? routed->name : "invalid";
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

std::string RequestHandler::refuse(std::string_view body, const std::string& message, std::int64_t retry_after_ms) {
  Value id;
  std::string op = "invalid";
  Outcome outcome;
  auto reply = answer(
      id,
      [&]() -> ops::OpResult {
        const Value decoded = proto::decode(body, options_.max_message_bytes);
        if (const Route* found = find_route(proto::parse_envelope(decoded, id).op)) op = found->name;
        throw proto::ProtocolError(proto::code::kLimit, message, retry_after_ms);
      },
      &outcome);
  if (metrics_ != nullptr) metrics_->count_request(op, outcome.code, 0.0);
  return *reply;
}

ops::OpResult RequestHandler::run(const Route& route, Request& request) {
  access_->check_client(request.client, request.chose_routing_id);
  if (route.needs_session) {
    const std::string id = proto::string_field(request.body, "session");
    try {
      request.session = registry_.find(id);
    } catch (const proto::ProtocolError& e) {
      // A session being restored answers unavailable, but only to a client that may reach it.
      if (e.code() != proto::code::kUnavailable) throw;
      if (const auto owner = registry_.restoring_owner(id)) access_->check_owner(request.client, request.op, id, *owner);
      throw;
    }
    const SessionInfo& info = request.session->info();
    access_->check_owner(request.client, request.op, info.id, info.owner);
  }
  return route.run(context_, request);
}

std::optional<std::string> RequestHandler::rerun(ParkedRequest& parked, const std::shared_ptr<Session>& session) {
  return answer(parked.request.id, [&]() -> ops::OpResult {
    if (parked.request.op == "observe") return ops::queue_transitions(context_, *session, parked);
    parked.request.session = session;
    if (parked.planned) return ops::finish_planned_step(context_, parked);
    if (parked.planned_act) return ops::resume_planned_act(context_, parked);
    if (parked.request.body.is_null()) parked.request.body = proto::decode(parked.raw_step, options_.max_message_bytes);
    return ops::resume_step(context_, parked);
  });
}

}  // namespace tcrl::service
