// The ZeroMQ side of tcrl-server: a ROUTER socket bound to the endpoint, frames checked,
// requests handed to the RequestHandler, and every reply sent, the ones that come later
// through the mailbox included. Connections take turns (FairQueue): each connection's
// requests in arrival order, one per connection per turn, so a client that sends bursts or
// heavy requests delays the others by one request, not by all it sent. A connection may
// have --max-unread-replies requests waiting (more are refused `limit`) and as many
// replies unread (ZMQ_SNDHWM; more are dropped and logged).
// With a CURVE secret key the socket is a CURVE server: only clients the context's ZAP
// handler admits connect, and each request is handed on with its client's key.
// A connection that declared a routing id of libzmq's own form gets no reply at all, and a
// reply that comes later reaches only the connection its request came on
// (service/connection_identity.h). A large body is decoded on a thread of its own
// (service/request_decoder.h) while the others are served; its connection's later requests
// wait for it.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <set>
#include <string>

#include <zmq.hpp>

#include "service/fair_queue.h"
#include "service/mailbox.h"
#include "service/metrics.h"
#include "service/request_decoder.h"
#include "service/request_handler.h"

namespace tcrl::service {

// False for endpoints only this machine can reach: ipc://, inproc://, and tcp:// on a
// loopback address (127.x.x.x, ::1, localhost). A wildcard or any other address is reachable.
bool reachable_from_other_hosts(const std::string& endpoint);

class RouterLoop {
 public:
  // Binds now; throws zmq::error_t when the endpoint cannot be bound. curve_secret_key
  // (Z85) makes it a CURVE server; empty: plaintext. metrics may be null.
  RouterLoop(zmq::context_t& context, const ServerOptions& options, RequestHandler& handler, Mailbox& mailbox,
             const std::string& curve_secret_key = {}, Metrics* metrics = nullptr);

  // The endpoint actually bound (a wildcard port resolved).
  std::string endpoint() const;

  // Serves until stop becomes true (checked, and periodic called, at least every 100 ms, and
  // between requests while periodic returns true: work of its own waits); requests already
  // received are answered first, parked ones answered `unavailable`.
  void run(const std::atomic<bool>& stop, const std::function<bool()>& periodic = {});

  // Replies dropped so far because their peer had --max-unread-replies unread, or was gone,
  // or (a reply that came later) its routing id was on another connection by then.
  std::size_t dropped_replies() const { return dropped_.load(); }
  // Requests answered with nothing because their connection declared a routing id of
  // libzmq's own form.
  std::size_t unanswered_reserved_ids() const { return unanswered_reserved_.load(); }

 private:
  // Reads what the socket holds (up to a budget) into the queue; a request that waits
  // alone is served at once.
  void read_waiting();
  // The next message worth an answer, without waiting; false when there is none. A message
  // from a connection that declared a reserved routing id is counted and passed over.
  bool receive(std::vector<zmq::message_t>& frames);
  // Queues a request for its connection's turn, or refuses it when the connection is full.
  void enqueue(std::vector<zmq::message_t>&& frames);
  // Answers one message in its connection's turn (or hands a large body to the decoder
  // first, holding the connection's later ones back), then sends what its handling posted
  // to the mailbox.
  void serve_one(std::vector<zmq::message_t>& frames);
  // Answers a message whose body may be decoded already.
  void answer(std::vector<zmq::message_t>& frames, DecodedRequest* decoded);
  // Answers the requests the decoder has finished, releasing their connections.
  void answer_decoded();
  void send(const std::string& peer, const std::string& body, bool delimited = true);
  void send_mailbox();
  void count_dropped(const std::string& reason);

  zmq::socket_t socket_;
  RequestHandler& handler_;
  Mailbox& mailbox_;
  Metrics* metrics_;
  const bool curve_;
  FairQueue<std::vector<zmq::message_t>> waiting_;
  RequestDecoder decoder_;
  bool stopping_ = false;  // every body decoded here, to answer what was read before the end
  std::vector<zmq::message_t> first_;  // the one read when none waits
  bool backlog_ = false;  // the last read found requests behind its first: they all take turns
  std::chrono::steady_clock::time_point next_resume_{};  // when the periodic check of parked requests is due
  std::atomic<std::size_t> dropped_{0};  // read by any thread
  std::set<std::string> warned_peers_;  // each peer's first dropped reply is logged
  std::atomic<std::size_t> unanswered_reserved_{0};
  std::chrono::steady_clock::time_point reserved_logged_at_{};  // logged at most once a minute
};

}  // namespace tcrl::service
