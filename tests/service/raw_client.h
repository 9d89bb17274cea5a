// A DEALER or REQ test client speaking the wire format directly: call() sends one body
// and returns the decoded reply; a DEALER can also send() several and receive() them.
// With CURVE keys it is a CURVE client, and refusal() reports a refused handshake.
#pragma once

#include <catch2/catch.hpp>

#include <array>
#include <chrono>
#include <memory>
#include <optional>

#include <zmq_addon.hpp>

#include "clients/net/handshake_monitor.h"
#include "proto/codec.h"
#include "proto/curve_certificate.h"
#include "proto/value.h"

namespace tcrl::testing {

class RawClient {
 public:
  RawClient(const std::string& endpoint, zmq::socket_type type = zmq::socket_type::dealer, int timeout_ms = 5000,
            const std::optional<proto::CurveClientKeys>& curve = std::nullopt, const std::string& routing_id = {})
      : socket_(context_, type), type_(type) {
    socket_.set(zmq::sockopt::rcvtimeo, timeout_ms);
    socket_.set(zmq::sockopt::linger, 0);
    if (!routing_id.empty()) socket_.set(zmq::sockopt::routing_id, routing_id);
    if (curve) proto::use_curve_client(socket_, *curve);
    monitor_ = std::make_unique<clients::HandshakeMonitor>(context_, socket_);
    socket_.connect(endpoint);
  }

  // Waits up to timeout_ms for the server to refuse the handshake; the explanation, or none.
  std::optional<std::string> refusal(int timeout_ms = 5000) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (std::chrono::steady_clock::now() < deadline) {
      zmq::pollitem_t items[] = {{monitor_->handle(), 0, ZMQ_POLLIN, 0}};
      zmq::poll(items, 1, std::chrono::milliseconds(50));
      if (auto refused = monitor_->refusal()) return refused;
    }
    return std::nullopt;
  }

  // Whether a message waits, without waiting for one.
  bool has_message() {
    zmq::pollitem_t items[] = {{socket_.handle(), 0, ZMQ_POLLIN, 0}};
    zmq::poll(items, 1, std::chrono::milliseconds(0));
    return (items[0].revents & ZMQ_POLLIN) != 0;
  }

  void send(proto::Map body) {
    body.insert(body.begin(), {"v", 1});
    send_frames({"", proto::encode(proto::Value(std::move(body)))});
  }

  // Frames as given (a DEALER): for testing the framing itself.
  void send_frames(const std::vector<std::string>& frames) {
    if (type_ == zmq::socket_type::req) {
      socket_.send(zmq::buffer(frames.back()), zmq::send_flags::none);  // REQ adds the empty frame
      return;
    }
    std::vector<zmq::const_buffer> buffers;
    for (const auto& f : frames) buffers.push_back(zmq::buffer(f));
    zmq::send_multipart(socket_, buffers);
  }

  // The next reply; fails the test when none comes within the timeout.
  proto::Value receive() {
    std::vector<zmq::message_t> reply;
    INFO("no reply within the timeout");
    REQUIRE(zmq::recv_multipart(socket_, std::back_inserter(reply)));
    return proto::decode(reply.back().to_string_view(), 1 << 20);
  }

  proto::Value call(proto::Map body) {
    send(std::move(body));
    return receive();
  }

 private:
  zmq::context_t context_{1};
  zmq::socket_t socket_;
  zmq::socket_type type_;
  std::unique_ptr<clients::HandshakeMonitor> monitor_;  // of socket_
};

// One request and its reply on a DEALER socket, without Catch (whose assertions are not
// thread-safe, so this is what client threads use): none when no reply came within the
// socket's receive timeout.
inline std::optional<proto::Value> call_quietly(zmq::socket_t& socket, proto::Map body) {
  body.insert(body.begin(), {"v", 1});
  const std::string bytes = proto::encode(proto::Value(std::move(body)));
  std::array<zmq::const_buffer, 2> frames = {zmq::const_buffer(), zmq::buffer(bytes)};
  zmq::send_multipart(socket, frames);
  std::vector<zmq::message_t> reply;
  if (!zmq::recv_multipart(socket, std::back_inserter(reply))) return std::nullopt;
  return proto::decode(reply.back().to_string_view(), 1 << 20);
}

// The reply's code ("ok" for success), or what was wrong with it.
inline std::string code_of(const std::optional<proto::Value>& reply) {
  if (!reply) return "no reply";
  const proto::Value* ok = reply->find("ok");
  if (ok == nullptr) return "no ok field";
  if (*ok == proto::Value(true)) return "ok";
  const proto::Value* error = reply->find("error");
  const proto::Value* code = error ? error->find("code") : nullptr;
  return code && code->get_if<std::string>() ? *code->get_if<std::string>() : "malformed error";
}

}  // namespace tcrl::testing
