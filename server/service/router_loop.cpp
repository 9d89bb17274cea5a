#include "service/router_loop.h"

#include <cerrno>

#include <spdlog/spdlog.h>
#include <zmq_addon.hpp>

#include "proto/error.h"
#include "service/connection_identity.h"
#include "service/reply.h"

namespace tcrl::service {
namespace {

// The address a message's connection came from, for log lines; "an unknown address" for inproc.
std::string peer_address(const zmq::message_t& frame) {
  const char* address = zmq_msg_gets(frame.handle(), "Peer-Address");
  return address != nullptr ? address : "an unknown address";
}

}  // namespace

bool reachable_from_other_hosts(const std::string& endpoint) {
  const std::string tcp = "tcp://";
  if (endpoint.compare(0, tcp.size(), tcp) != 0) return false;  // ipc, inproc
  std::string host = endpoint.substr(tcp.size(), endpoint.rfind(':') - tcp.size());
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  return !(host.compare(0, 4, "127.") == 0 || host == "::1" || host == "localhost" || host == "lo");
}

RouterLoop::RouterLoop(zmq::context_t& context, const ServerOptions& options, RequestHandler& handler,
                       Mailbox& mailbox, const std::string& curve_secret_key, Metrics* metrics)
    : socket_(context, zmq::socket_type::router),
      handler_(handler),
      mailbox_(mailbox),
      metrics_(metrics),
      curve_(!curve_secret_key.empty()),
      waiting_(static_cast<std::size_t>(options.max_unread_replies)),
      decoder_(options.max_message_bytes) {
  // Up to twice the limit a message is read and refused with a `limit` reply by the decoder;
  // beyond that ZeroMQ drops the connection without reading it.
  socket_.set(zmq::sockopt::maxmsgsize, static_cast<std::int64_t>(2 * options.max_message_bytes));
  socket_.set(zmq::sockopt::sndhwm, options.max_unread_replies);
  // A reply to a peer at its high-water mark (or gone) fails instead of vanishing, so it is counted.
  socket_.set(zmq::sockopt::router_mandatory, true);
  socket_.set(zmq::sockopt::linger, 1000);
  if (curve_) {
    socket_.set(zmq::sockopt::curve_server, true);
    socket_.set(zmq::sockopt::curve_secretkey, curve_secret_key);
    socket_.set(zmq::sockopt::zap_domain, "tcrl");
  }
  socket_.bind(options.endpoint);
}

std::string RouterLoop::endpoint() const { return socket_.get(zmq::sockopt::last_endpoint); }

void RouterLoop::send(const std::string& peer, const std::string& body, bool delimited) {
  std::array<zmq::const_buffer, 3> frames = {zmq::buffer(peer), zmq::const_buffer(), zmq::buffer(body)};
  try {
    const auto sent = delimited ? zmq::send_multipart(socket_, frames, zmq::send_flags::dontwait)
                                : zmq::send_multipart(socket_, std::array{frames[0], frames[2]}, zmq::send_flags::dontwait);
    if (sent) return;
  } catch (const zmq::error_t& e) {
    if (e.num() != EHOSTUNREACH && e.num() != EAGAIN) throw;
  }
  count_dropped("unread");
  if (warned_peers_.insert(peer).second) {
    spdlog::warn("a client is not reading its replies (or is gone): reply dropped; {} dropped so far", dropped_.load());
  }
}

void RouterLoop::count_dropped(const std::string& reason) {
  ++dropped_;
  if (metrics_ != nullptr) metrics_->count_dropped_reply(reason);
}

void RouterLoop::serve_one(std::vector<zmq::message_t>& frames) {
  const std::string peer = frames[0].to_string();
  if (waiting_.held(peer)) {  // its request before this one is still being decoded
    enqueue(std::move(frames));
    return;
  }
  if (!stopping_ && frames.size() == 3 && frames[1].size() == 0 && frames[2].size() >= RequestDecoder::kLargeBodyBytes) {
    waiting_.hold(peer);
    decoder_.submit(std::move(frames));
    return;
  }
  answer(frames, nullptr);
}

void RouterLoop::answer_decoded() {
  for (DecodedRequest& decoded : decoder_.take()) {
    waiting_.release(decoded.frames[0].to_string());
    answer(decoded.frames, &decoded);
  }
}

void RouterLoop::answer(std::vector<zmq::message_t>& frames, DecodedRequest* decoded) {
  // frames[0] is the peer's routing id, added by ROUTER.
  const std::string peer = frames[0].to_string();
  if (frames.size() == 3 && frames[1].size() == 0) {
    std::string client;
    bool chose_routing_id = false;
    if (curve_) {
      // Set by the ZAP handler at the handshake; a message without it cannot have passed it.
      const char* user_id = zmq_msg_gets(frames[2].handle(), "User-Id");
      if (user_id == nullptr || *user_id == '\0') return;
      client = user_id;
      chose_routing_id = routing_id_origin(peer, frames[2]) == RoutingIdOrigin::declared;
    }
    if (auto reply = handler_.handle(peer, frames[2].to_string_view(), std::move(client), chose_routing_id,
                                     connection_of(frames[2]), decoded)) {
      send(peer, *reply);
    }
    // A close answers the session's waiting requests through the mailbox.
    if (mailbox_.has_replies()) send_mailbox();
    return;
  }
  std::string fault;
  if (frames.size() == 2) {
    fault = "got one frame";
  } else if (frames.size() == 3) {
    fault = "got a first frame of " + std::to_string(frames[1].size()) + " bytes where the empty delimiter belongs";
  } else {
    fault = "got " + std::to_string(frames.size() - 1) + " frames";
  }
  send(peer,
       error_reply(proto::Value(), proto::code::kBadMessage,
                   "expected frames [\"\", body] (an empty delimiter, then one msgpack body), " + fault),
       frames.size() != 2);
}

void RouterLoop::send_mailbox() {
  for (const auto& reply : mailbox_.take()) {
    // The request's connection is gone: its routing id may be another connection's now.
    if (!still_open(reply.to.connection)) {
      count_dropped("connection_changed");
      spdlog::debug("a reply that came later was dropped: the connection its request came on has closed");
      continue;
    }
    send(reply.to.peer, reply.body);
  }
}

namespace {

// Messages read from the socket before a turn is served: bounds how long a turn waits for
// a flood to be read, and what is read ahead of the turns.
constexpr int kReadBudget = 256;
// What a connection with too many requests waiting is told to wait before sending more.
constexpr std::int64_t kBusyRetryAfterMs = 50;

}  // namespace

bool RouterLoop::receive(std::vector<zmq::message_t>& frames) {
  for (;;) {
    frames.clear();
    try {
      if (!zmq::recv_multipart(socket_, std::back_inserter(frames), zmq::recv_flags::dontwait)) return false;
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) return false;
      throw;
    }
    // frames[0] is the routing id ROUTER adds; the peer sent at least one frame after it.
    if (routing_id_origin(frames[0].to_string_view(), frames.back()) != RoutingIdOrigin::reserved) return true;
    // A claim on the ids libzmq numbers connections with: no reply of any kind, so it learns
    // nothing, not even whether the id it claimed was taken.
    ++unanswered_reserved_;
    if (metrics_ != nullptr) metrics_->count_unanswered("reserved_routing_id");
    const auto now = std::chrono::steady_clock::now();
    if (unanswered_reserved_ == 1 || now - reserved_logged_at_ >= std::chrono::minutes(1)) {
      reserved_logged_at_ = now;
      spdlog::warn("a client from {} declared a routing id that starts with a zero byte, the form libzmq numbers "
                   "connections with: its requests get no reply ({} so far; docs/OPERATIONS.md, \"Routing ids\")",
                   peer_address(frames.back()), unanswered_reserved_.load());
    }
  }
}

void RouterLoop::enqueue(std::vector<zmq::message_t>&& frames) {
  std::string peer = frames[0].to_string();
  if (!waiting_.full(peer)) {
    waiting_.push(peer, std::move(frames));
    return;
  }
  // The connection sends without waiting for its replies: refused, not queued.
  if (frames.size() == 3) {
    send(peer, handler_.refuse(frames[2].to_string_view(),
                               "this connection has " + std::to_string(waiting_.waiting(peer)) +
                                   " requests waiting to be served (the limit is --max-unread-replies): wait for "
                                   "replies before sending more",
                               kBusyRetryAfterMs));
  }
}

void RouterLoop::read_waiting() {
  if (waiting_.empty()) {
    if (!receive(first_)) return;
    if (backlog_) {
      enqueue(std::move(first_));
    } else {
      // Quiet (the last read found none behind its first): served at once, so a lone
      // request's reply does not wait for a read that finds nothing, nor for the queue.
      serve_one(first_);
    }
  }
  std::vector<zmq::message_t> frames;
  int read = 0;
  for (; read < kReadBudget && receive(frames); ++read) enqueue(std::move(frames));
  backlog_ = read > 0;
}

void RouterLoop::run(const std::atomic<bool>& stop, const std::function<bool()>& periodic) {
  while (!stop.load()) {
    const bool busy = periodic && periodic();
    zmq::pollitem_t items[] = {{socket_.handle(), 0, ZMQ_POLLIN, 0},
                               {nullptr, mailbox_.fd(), ZMQ_POLLIN, 0},
                               {nullptr, decoder_.fd(), ZMQ_POLLIN, 0}};
    try {
      zmq::poll(items, 3, !waiting_.servable() && !busy ? std::chrono::milliseconds(100) : std::chrono::milliseconds(0));
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      throw;
    }
    const bool woken = (items[1].revents & ZMQ_POLLIN) != 0;
    const bool readable = (items[0].revents & ZMQ_POLLIN) != 0;
    if ((items[2].revents & ZMQ_POLLIN) != 0) answer_decoded();
    const auto now = std::chrono::steady_clock::now();
    // A wake-up, or the periodic check (at least every 100 ms, even while requests keep coming).
    if (woken || (!readable && waiting_.empty()) || now >= next_resume_) {
      next_resume_ = now + std::chrono::milliseconds(100);
      mailbox_.clear();   // first: a wake-up that comes from here on is seen at the next poll
      send_mailbox();     // replies first: a wake-up may also have been a posted reply
      handler_.resume();  // a learner's queue may have room
      send_mailbox();
    }
    if (readable) read_waiting();
    // One turn: each connection with a request waiting is served its oldest one.
    for (std::size_t turn = waiting_.connections(); turn > 0; --turn) {
      auto next = waiting_.pop();
      if (!next) break;  // the rest wait for their decoded requests
      serve_one(next->second);
    }
  }
  // Requests already read are answered first, every body decoded here from now on.
  stopping_ = true;
  decoder_.drain();
  answer_decoded();
  while (auto next = waiting_.pop()) serve_one(next->second);
  handler_.abandon_parked();
  send_mailbox();
}

}  // namespace tcrl::service
