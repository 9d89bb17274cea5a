#include "service/parked_requests.h"

#include "proto/error.h"
#include "service/reply.h"

namespace tcrl::service {
namespace {

// How long a client whose waiting request a stopping server answered should wait before
// asking again: about what a restart takes.
constexpr std::int64_t kShutdownRetryAfterMs = 500;

}  // namespace

std::size_t ParkedRequest::bytes(const agents::AgentSpec& spec) const {
  const std::size_t transition = 2 * static_cast<std::size_t>(spec.obs_dim) * sizeof(double) +
                                 spec.action.low.size() * sizeof(float) + sizeof(RawTransition);
  std::size_t step = 0;
  if (planned) step = (planned->started.step.obs.size() + planned->started.step.forecast.size()) * sizeof(double);
  if (planned_act) step += (planned_act->rows.size() + planned_act->forecast.size()) * sizeof(double);
  return sizeof(ParkedRequest) + raw_step.size() + step + (transitions.size() - queued) * transition;
}

ParkedRequests::ParkedRequests(const ServerOptions& options, SessionRegistry& registry, Mailbox& mailbox,
                               Rerun rerun)
    : options_(options), registry_(registry), mailbox_(mailbox), rerun_(std::move(rerun)) {}

std::size_t ParkedRequests::bytes() const {
  std::size_t total = 0;
  for (const auto& [session_id, waiting] : waiting_) {
    const auto session = registry_.find_if_open(session_id);
    if (!session) continue;
    for (const ParkedRequest& p : waiting) total += p.bytes(session->info().spec);
  }
  return total;
}

void ParkedRequests::park(ParkedRequest parked, const Session& session) {
  check_room(parked, session);
  waiting_[session.info().id].push_back(std::move(parked));
}

void ParkedRequests::check_room(const ParkedRequest& parked, const Session& session) const {
  const std::string& session_id = session.info().id;
  const auto found = waiting_.find(session_id);
  const std::size_t waiting = found == waiting_.end() ? 0 : found->second.size();
  // One waiting request per actor stream is the normal case; beyond that a client is
  // sending without waiting for replies.
  if (waiting >= options_.max_actors_per_session) {
    throw proto::ProtocolError(proto::code::kLimit,
                               std::to_string(waiting) + " requests already wait for session " + session_id +
                                   "'s learner (the limit is --max-actors-per-session); retry when one is answered",
                               100);
  }
  std::size_t session_waiting = parked.bytes(session.info().spec);
  if (found != waiting_.end()) {
    for (const ParkedRequest& p : found->second) session_waiting += p.bytes(session.info().spec);
  }
  registry_.check_memory(&session, session_waiting, bytes() + parked.bytes(session.info().spec),
                         "the requests waiting for this session's learner");
}

void ParkedRequests::park_step(const Request& request, const Session& session) {
  park(ParkedRequest{request.envelope(), std::string(request.raw), {}, 0, {}, {}, nullptr, nullptr}, session);
}

void ParkedRequests::resume() {
  for (auto it = waiting_.begin(); it != waiting_.end();) {
    std::deque<ParkedRequest>& waiting = it->second;
    if (registry_.closing(it->first)) {  // answered once the close has succeeded or failed
      ++it;
      continue;
    }
    const std::shared_ptr<Session> session = registry_.find_if_open(it->first);
    while (!waiting.empty()) {
      ParkedRequest& front = waiting.front();
      std::optional<std::string> reply;
      if (session) {
        reply = rerun_(front, session);
      } else {
        reply = error_reply(front.request.id, proto::code::kUnknownSession, "session " + it->first + " was closed");
      }
      if (!reply) break;  // still no room: the ones behind it wait too
      mailbox_.post(front.request.reply_address(), *reply);
      waiting.pop_front();
    }
    it = waiting.empty() ? waiting_.erase(it) : std::next(it);
  }
}

void ParkedRequests::abandon() {
  for (auto& [session_id, waiting] : waiting_) {
    for (const ParkedRequest& p : waiting) {
      std::string message = "the server is shutting down";
      proto::Map extra;
      if (p.planned) {
        message += ": this step's transition was learned, its action was not computed";
      } else if (p.transitions.empty() || p.queued == 0) {
        // Nothing of the request was applied, so asking again (a restarted server) is safe.
        message += "; nothing of this request was applied";
        extra.emplace_back("retry_after_ms", kShutdownRetryAfterMs);
      } else {
        message += ": " + std::to_string(p.queued) + " of this observe's " + std::to_string(p.transitions.size()) +
                   " transitions were kept, the rest were not";
      }
      mailbox_.post(p.request.reply_address(), error_reply(p.request.id, proto::code::kUnavailable, message, std::move(extra)));
    }
  }
  waiting_.clear();
}

}  // namespace tcrl::service
