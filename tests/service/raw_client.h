// A DEALER or REQ test client speaking the wire format directly: call() sends one body
// and returns the decoded reply; a DEALER can also send() several and receive() them.
#pragma once

#include <catch2/catch.hpp>

#include <zmq_addon.hpp>

#include "proto/codec.h"
#include "proto/value.h"

namespace tcrl::testing {

class RawClient {
 public:
  RawClient(const std::string& endpoint, zmq::socket_type type = zmq::socket_type::dealer, int timeout_ms = 5000)
      : socket_(context_, type), type_(type) {
    socket_.set(zmq::sockopt::rcvtimeo, timeout_ms);
    socket_.set(zmq::sockopt::linger, 0);
    socket_.connect(endpoint);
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
};

}  // namespace tcrl::testing
