// What other threads hand the network thread: replies to send (a checkpoint on disk, a
// close done) and wake-ups (a learner's queue has room for a waiting request). The network
// thread polls fd() beside its socket, so it sleeps until there is something to do.
#pragma once

#include <atomic>
#include <mutex>
#include <string>
#include <vector>

#include "service/connection_identity.h"

namespace tcrl::service {

struct OutgoingReply {
  ReplyAddress to;  // the routing id, and the connection the request came on
  std::string body;
};

class Mailbox {
 public:
  Mailbox();  // throws std::system_error when no eventfd can be made
  ~Mailbox();
  Mailbox(const Mailbox&) = delete;
  Mailbox& operator=(const Mailbox&) = delete;

  // Any thread; never blocks.
  void post(ReplyAddress to, std::string body);
  void wake();

  // Network thread: readable after a post() or wake() until clear(), which the network
  // thread calls before it acts on a wake-up (so one that comes meanwhile makes it readable
  // again and is not lost); take() returns the replies posted so far, oldest first.
  int fd() const { return fd_; }
  void clear();
  std::vector<OutgoingReply> take();
  // Cheap check between requests: replies were posted since the last take().
  bool has_replies() const { return has_replies_.load(); }

 private:
  int fd_;
  std::mutex mutex_;
  std::vector<OutgoingReply> replies_;
  std::atomic<bool> has_replies_{false};
};

}  // namespace tcrl::service
