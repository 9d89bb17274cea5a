#include "clients/net/lazy_pirate_client.h"

#include <algorithm>
#include <chrono>
#include <iostream>
#include <thread>

#include <zmq_addon.hpp>

#include "proto/codec.h"
#include "proto/fields.h"

namespace tcrl::clients {

LazyPirateClient::LazyPirateClient(std::string endpoint, int timeout_ms, int retries,
                                   std::optional<proto::CurveClientKeys> curve)
    : endpoint_(std::move(endpoint)), timeout_ms_(timeout_ms), retries_(retries), curve_(std::move(curve)) {
  connect();
}

void LazyPirateClient::connect() {
  monitor_.reset();
  socket_ = std::make_unique<zmq::socket_t>(context_, zmq::socket_type::dealer);
  socket_->set(zmq::sockopt::linger, 0);
  if (curve_) proto::use_curve_client(*socket_, *curve_);
  monitor_ = std::make_unique<HandshakeMonitor>(context_, *socket_);  // before the first handshake can end
  socket_->connect(endpoint_);
}

proto::Value LazyPirateClient::call(proto::Map request) {
  const std::int64_t id = next_id_++;
  proto::Map body = {{"v", proto::kProtocolVersion}, {"id", id}};
  for (auto& field : request) body.push_back(std::move(field));
  const std::string bytes = proto::encode(proto::Value(std::move(body)));
  const auto give_up = std::chrono::steady_clock::now() + kMaxUnavailableWait;
  for (;;) {
    proto::Value reply = exchange(bytes, id);
    const proto::Value* ok = reply.find("ok");
    if (ok != nullptr && *ok == proto::Value(true)) return reply;
    const proto::Value* error = reply.find("error");
    const proto::Value* code = error ? error->find("code") : nullptr;
    const proto::Value* message = error ? error->find("message") : nullptr;
    const proto::Value* retry = error ? error->find("retry_after_ms") : nullptr;
    const std::string code_text = code && code->get_if<std::string>() ? *code->get_if<std::string>() : "internal";
    // Not applied, and the server says when to ask again (a session still being restored).
    if (code_text == "unavailable" && retry && retry->get_if<std::int64_t>() && std::chrono::steady_clock::now() < give_up) {
      std::this_thread::sleep_for(std::chrono::milliseconds(std::clamp<std::int64_t>(*retry->get_if<std::int64_t>(), 1, 5000)));
      continue;
    }
    throw ServerError(code_text, message && message->get_if<std::string>() ? *message->get_if<std::string>()
                                                                           : "error reply without a message");
  }
}

proto::Value LazyPirateClient::exchange(const std::string& bytes, std::int64_t id) {
  for (int attempt = 0; attempt <= retries_; ++attempt) {
    if (attempt > 0) {
      ++retries_used_;
      std::cerr << "no reply from " << endpoint_ << " in " << timeout_ms_ << " ms; reconnecting (retry "
                << attempt << " of " << retries_ << ")\n";
      connect();
    }
    std::array<zmq::const_buffer, 2> frames = {zmq::const_buffer(), zmq::buffer(bytes)};
    zmq::send_multipart(*socket_, frames);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms_);
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) break;
      zmq::pollitem_t items[] = {{socket_->handle(), 0, ZMQ_POLLIN, 0}, {monitor_->handle(), 0, ZMQ_POLLIN, 0}};
      zmq::poll(items, 2, left);
      if ((items[1].revents & ZMQ_POLLIN) != 0) {
        if (auto refusal = monitor_->refusal()) throw ConnectionRefused(*refusal);
      }
      if ((items[0].revents & ZMQ_POLLIN) == 0) continue;
      std::vector<zmq::message_t> reply_frames;
      if (!zmq::recv_multipart(*socket_, std::back_inserter(reply_frames))) continue;
      if (reply_frames.empty()) continue;
      proto::Value reply = proto::decode(reply_frames.back().to_string_view(), std::size_t{1} << 30);
      const proto::Value* reply_id = reply.find("id");
      if (reply_id != nullptr && !reply_id->is_null() && !(*reply_id == proto::Value(id))) continue;  // stale
      return reply;
    }
  }
  throw ServerUnavailable("no reply from " + endpoint_ + " after " + std::to_string(retries_ + 1) +
                          " attempts of " + std::to_string(timeout_ms_) + " ms");
}

}  // namespace tcrl::clients
