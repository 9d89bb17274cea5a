// What save, close and configure do to a session's checkpoints, with a state dir or
// without one. With one (on_disk), the checkpoint writer does the work and the reply comes
// through the mailbox once the file is on disk; without (in_memory), save is refused,
// close forgets the session at once, and configure applies at once. The ops call these
// and never ask which it is.
#pragma once

#include <functional>
#include <memory>
#include <optional>

#include "proto/value.h"
#include "service/checkpoint_writer.h"
#include "service/learner.h"
#include "service/parked_requests.h"
#include "service/request.h"
#include "service/session_registry.h"

namespace tcrl::service {

class Durability {
 public:
  virtual ~Durability() = default;
  // Whether sessions have checkpoints (then stats show their status).
  virtual bool on_disk() const = 0;
  // The save op on request.session: none when the reply comes later. Throws unavailable
  // without a state dir.
  virtual std::optional<proto::Map> save(const Request& request) = 0;
  // The close op: the session leaves the registry (on disk: its final state kept aside,
  // or with discard deleted, first).
  virtual std::optional<proto::Map> close(Request& request, bool discard) = 0;
  // A configure: change runs (on the writer's thread when there is one) and its fields
  // are the reply; on disk, the session is saved before the client hears of it.
  virtual std::optional<proto::Map> change(const Request& request, std::function<proto::Map()> change) = 0;
};

// The writer does the work; registry is told when a close begins.
std::unique_ptr<Durability> on_disk(CheckpointWriter& writer, SessionRegistry& registry);
// Nothing is written. A closed session's parked requests are answered at once; the
// learner (null with the sync one) is woken after a change, which it skipped meanwhile.
std::unique_ptr<Durability> in_memory(SessionRegistry& registry, ParkedRequests& parked, Learner* learner);

}  // namespace tcrl::service
