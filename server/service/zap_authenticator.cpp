#include "service/zap_authenticator.h"

#include <array>

#include <spdlog/spdlog.h>
#include <zmq_addon.hpp>

namespace tcrl::service {
namespace {

constexpr std::size_t kMaxWarnedKeys = 1000;  // beyond it, refusals are logged at debug only

std::string z85_of(const zmq::message_t& key) {
  char text[41];
  if (key.size() != 32 || zmq_z85_encode(text, static_cast<const std::uint8_t*>(key.data()), 32) == nullptr) return {};
  return text;
}

}  // namespace

ZapAuthenticator::ZapAuthenticator(zmq::context_t& context, const ClientKeys& keys)
    : keys_(keys), socket_(context, zmq::socket_type::rep) {
  socket_.set(zmq::sockopt::linger, 0);
  socket_.bind("inproc://zeromq.zap.01");
  thread_ = std::thread([this] { run(); });
}

ZapAuthenticator::~ZapAuthenticator() {
  stop_ = true;
  thread_.join();
}

void ZapAuthenticator::run() {
  std::vector<zmq::message_t> request;
  while (!stop_) {
    zmq::pollitem_t items[] = {{socket_.handle(), 0, ZMQ_POLLIN, 0}};
    try {
      zmq::poll(items, 1, std::chrono::milliseconds(100));
      if ((items[0].revents & ZMQ_POLLIN) == 0) continue;
      request.clear();
      if (!zmq::recv_multipart(socket_, std::back_inserter(request), zmq::recv_flags::dontwait)) continue;
      answer(request);
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      if (e.num() == ETERM) return;
      spdlog::error("the CURVE authenticator failed: {}", e.what());
      return;
    }
  }
}

void ZapAuthenticator::answer(std::vector<zmq::message_t>& request) {
  // [version, request id, domain, address, routing id, mechanism, credentials...]
  if (request.size() < 6) {  // libzmq always sends the whole request; a REP must still answer
    std::array<zmq::const_buffer, 6> reply = {zmq::str_buffer("1.0"), zmq::const_buffer(), zmq::str_buffer("500"),
                                              zmq::str_buffer("malformed ZAP request"), zmq::const_buffer(),
                                              zmq::const_buffer()};
    zmq::send_multipart(socket_, reply);
    return;
  }
  const std::string address = request[3].to_string();
  const std::string mechanism = request[5].to_string();
  std::string key;
  std::string refusal;
  if (mechanism != "CURVE" || request.size() != 7) {
    refusal = "only CURVE clients are admitted (got " + mechanism.substr(0, 16) + ")";
  } else {
    key = z85_of(request[6]);
    if (key.empty() || !keys_.authorized(key)) refusal = "its key is not in --authorized-keys";
  }
  const bool admit = refusal.empty();
  if (admit) {
    spdlog::debug("admitted client {} ({}) from {}", keys_.name_of(key), key, address);
  } else {
    const bool first = warned_.size() < kMaxWarnedKeys && warned_.insert(key + "|" + mechanism).second;
    const auto level = first ? spdlog::level::warn : spdlog::level::debug;
    spdlog::log(level, "refused a client from {} with key {}: {}", address, key.empty() ? "(none)" : key, refusal);
  }
  const std::string status = admit ? "200" : "400";
  const std::string text = admit ? "OK" : refusal;
  const std::string user_id = admit ? key : std::string();  // each message's User-Id
  std::array<zmq::const_buffer, 6> reply = {zmq::buffer(request[0].data(), request[0].size()),
                                            zmq::buffer(request[1].data(), request[1].size()),
                                            zmq::buffer(status),
                                            zmq::buffer(text),
                                            zmq::buffer(user_id),
                                            zmq::const_buffer()};
  zmq::send_multipart(socket_, reply);
}

}  // namespace tcrl::service
