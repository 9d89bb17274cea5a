// The steps and observes that wait for their session's learner. A step or observe whose
// transitions do not fit in its session's learner queue (--max-learner-lag) is parked and
// answered once the learner has taken enough of the queue; later steps and observes for
// that session park behind it, so each session's order holds while every other session is
// answered at once. What waits counts against the memory limits.
#pragma once

#include <cstddef>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "service/mailbox.h"
#include "service/planned_step.h"
#include "service/request.h"
#include "service/server_options.h"
#include "service/session_registry.h"

namespace tcrl::service {

// An import's batch (observe's source field): rows [first, first + n) of a source.
struct SourceBatch {
  std::string name;
  std::int64_t first = 0;
  std::string digest;       // the importer's, of the source's rows up to this batch's end
  std::string import_id;    // the import run that sends it
  bool take_over = false;   // from another import run of the source that may still be running
  bool checked = false;     // against what the session holds, when its first row was queued
};

// A parked step (kept as its bytes, decoded and re-run when there is room), a step or an
// act whose plan a learner thread computes (planned, planned_act), or an observe (its validated transitions queued
// as room opens, answered when the last one is).
struct ParkedRequest {
  Request request;  // a step's body is decoded from raw_step when it is re-run
  std::string raw_step;
  std::vector<RawTransition> transitions;
  std::size_t queued = 0;
  std::string input_warning;  // what the session said of the inputs queued so far
  std::optional<SourceBatch> source;
  std::shared_ptr<PlannedStep> planned;  // shared with the job that computes its action
  std::shared_ptr<PlannedAct> planned_act;  // an act's, likewise
  // What it holds, counted against the memory limits while it waits.
  std::size_t bytes(const agents::AgentSpec& spec) const;
};

class ParkedRequests {
 public:
  // rerun answers a parked request again: its reply, or none when there is still no room.
  using Rerun = std::function<std::optional<std::string>(ParkedRequest&, const std::shared_ptr<Session>&)>;
  ParkedRequests(const ServerOptions& options, SessionRegistry& registry, Mailbox& mailbox, Rerun rerun);

  bool has(const std::string& session_id) const { return waiting_.count(session_id) > 0; }
  // Throws limit when the session already has max_actors_per_session requests waiting, or
  // when what waits would pass the memory limits.
  void park(ParkedRequest parked, const Session& session);
  // Keeps the step as its bytes: a decoded body of numbers takes several times more.
  void park_step(const Request& request, const Session& session);
  // What park() refuses, checked before a planned step begins (it cannot be undone).
  void check_room(const ParkedRequest& parked, const Session& session) const;
  // Wakes the network thread to resume(): a planned step's job is done. Any thread.
  void wake() { mailbox_.wake(); }
  std::size_t bytes() const;  // all sessions'

  // Reruns each open session's requests in order until one finds no room (the ones behind
  // it wait too). Replies go out through the mailbox. A closed session's requests are
  // answered unknown_session; a closing one's wait until its close has succeeded or failed.
  void resume();
  // At shutdown: every parked request is answered `unavailable`.
  void abandon();

 private:
  const ServerOptions& options_;
  SessionRegistry& registry_;
  Mailbox& mailbox_;
  Rerun rerun_;
  std::map<std::string, std::deque<ParkedRequest>> waiting_;  // by session id, oldest first
};

}  // namespace tcrl::service
