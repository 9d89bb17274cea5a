#include "service/router_loop.h"

#include <cerrno>

#include <spdlog/spdlog.h>
#include <zmq_addon.hpp>

#include "error.h"

namespace tcrl::service {

RouterLoop::RouterLoop(zmq::context_t& context, const ServerOptions& options, RequestHandler& handler)
    : socket_(context, zmq::socket_type::router), handler_(handler) {
  // Up to twice the limit a message is read and refused with a `limit` reply by the decoder;
  // beyond that ZeroMQ drops the connection without reading it.
  socket_.set(zmq::sockopt::maxmsgsize, static_cast<std::int64_t>(2 * options.max_message_bytes));
  socket_.set(zmq::sockopt::linger, 1000);
  socket_.bind(options.endpoint);
}

std::string RouterLoop::endpoint() const { return socket_.get(zmq::sockopt::last_endpoint); }

void RouterLoop::serve_one(std::vector<zmq::message_t>& frames) {
  // frames[0] is the peer's routing id, added by ROUTER.
  std::string reply;
  bool delimited = true;
  if (frames.size() == 3 && frames[1].size() == 0) {
    reply = handler_.handle(frames[2].to_string_view());
  } else if (frames.size() == 2) {
    delimited = false;
    reply = RequestHandler::error_reply(
        proto::Value(), proto::code::kBadMessage,
        "expected frames [\"\", body] (an empty delimiter, then one msgpack body), got one frame");
  } else {
    reply = RequestHandler::error_reply(
        proto::Value(), proto::code::kBadMessage,
        "expected frames [\"\", body] (an empty delimiter, then one msgpack body), got " +
            std::to_string(frames.size() - 1) + " frames");
  }
  std::array<zmq::const_buffer, 3> out = {zmq::buffer(frames[0].data(), frames[0].size()), zmq::const_buffer(),
                                          zmq::buffer(reply)};
  if (delimited) {
    zmq::send_multipart(socket_, out);
  } else {
    std::array<zmq::const_buffer, 2> bare = {out[0], out[2]};
    zmq::send_multipart(socket_, bare);
  }
}

void RouterLoop::run(const std::atomic<bool>& stop) {
  std::vector<zmq::message_t> frames;
  while (!stop.load()) {
    zmq::pollitem_t items[] = {{socket_.handle(), 0, ZMQ_POLLIN, 0}};
    try {
      zmq::poll(items, 1, std::chrono::milliseconds(100));
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      throw;
    }
    if ((items[0].revents & ZMQ_POLLIN) == 0) continue;
    for (;;) {
      frames.clear();
      std::optional<std::size_t> n;
      try {
        n = zmq::recv_multipart(socket_, std::back_inserter(frames), zmq::recv_flags::dontwait);
      } catch (const zmq::error_t& e) {
        if (e.num() == EINTR) break;
        throw;
      }
      if (!n) break;
      serve_one(frames);
    }
  }
}

}  // namespace tcrl::service
