#include "clients/net/handshake_monitor.h"

#include <atomic>
#include <cstring>

#include <zmq_addon.hpp>

namespace tcrl::clients {
namespace {

std::string next_monitor_endpoint() {
  static std::atomic<int> count{0};
  return "inproc://tcrl-handshake-monitor-" + std::to_string(count++);
}

}  // namespace

HandshakeMonitor::HandshakeMonitor(zmq::context_t& context, zmq::socket_t& socket)
    : events_(context, zmq::socket_type::pair) {
  const std::string endpoint = next_monitor_endpoint();
  const int events = ZMQ_EVENT_HANDSHAKE_FAILED_AUTH | ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL |
                     ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL | ZMQ_EVENT_HANDSHAKE_SUCCEEDED;
  if (zmq_socket_monitor(socket.handle(), endpoint.c_str(), events) != 0) throw zmq::error_t();
  events_.set(zmq::sockopt::linger, 0);
  events_.connect(endpoint);
}

std::optional<std::string> HandshakeMonitor::refusal() {
  for (;;) {
    std::vector<zmq::message_t> frames;
    if (!zmq::recv_multipart(events_, std::back_inserter(frames), zmq::recv_flags::dontwait)) return std::nullopt;
    // [event (uint16) + value (uint32), the endpoint]
    if (frames.size() != 2 || frames[0].size() != 6) continue;
    std::uint16_t event = 0;
    std::uint32_t value = 0;
    std::memcpy(&event, frames[0].data(), 2);
    std::memcpy(&value, static_cast<const char*>(frames[0].data()) + 2, 4);
    const std::string endpoint = frames[1].to_string();
    if (event == ZMQ_EVENT_HANDSHAKE_SUCCEEDED) {
      closed_in_handshake_ = 0;
    } else if (event == ZMQ_EVENT_HANDSHAKE_FAILED_AUTH) {
      return "the server at " + endpoint + " refused this client's CURVE key (ZAP status " + std::to_string(value) +
             "): its public certificate (NAME.key) must be in the server's --authorized-keys directory";
    } else if (event == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL) {
      return "the server at " + endpoint + " does not speak this client's security mechanism (ZeroMQ protocol error " +
             std::to_string(value) + "): " + kMismatchAdvice;
    } else if (++closed_in_handshake_ >= kClosedHandshakesToGiveUp) {
      return "the server at " + endpoint + " closed the connection in each of " + std::to_string(closed_in_handshake_) +
             " handshakes: --server-key may not be this server's key; " + kMismatchAdvice;
    }
  }
}

}  // namespace tcrl::clients
