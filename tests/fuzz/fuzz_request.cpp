// libFuzzer target: any bytes as a request body to the request handler of a server that
// holds a DQN, a DDPG and a hybrid session. Every input must get a reply that decodes to
// {ok: true} or an error whose code is not `internal` (a network input is validated before
// it reaches anything that could fail on the server's side), and nothing may crash or leak.
// A "session" field that names no session is pointed at one of the three by its last
// character, so the fuzzer reaches the session ops from the protocol's vectors.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "proto/codec.h"
#include "proto/error.h"
#include "service/request_handler.h"

using namespace tcrl;

namespace {

struct Fixture {
  service::ServerOptions options;
  std::unique_ptr<service::SessionRegistry> registry;
  service::Mailbox mailbox;
  std::unique_ptr<service::RequestHandler> handler;
  std::vector<std::string> sessions;

  Fixture() {
    spdlog::set_level(spdlog::level::off);
    options.sync_learner = true;
    options.max_sessions = 16;
    options.max_session_mb = 64;
    options.max_total_mb = 512;
    options.max_message_bytes = 1 << 20;
    registry = std::make_unique<service::SessionRegistry>(options);
    handler = std::make_unique<service::RequestHandler>(options, *registry, nullptr, nullptr, mailbox);
  }

  // The three sessions, made again when a close took one.
  void ensure_sessions() {
    const agents::Settings small = {{"learning_starts", 8.0}, {"batch", 4.0}, {"replay_capacity", 64.0}};
    const std::vector<agents::AgentSpec> specs = {
        {"tc-dqn", 4, agents::ActionSpace::discrete(2), small, 1},
        {"ddpg", 3, agents::ActionSpace::box({-2.0f}, {2.0f}), small, 2},
        {"tc-hybrid", 2, {3, {-1.0f}, {1.0f}},
         {{"dqn_learning_starts", 8.0}, {"ddpg_learning_starts", 8.0}, {"dqn_batch", 4.0}, {"ddpg_batch", 4.0}}, 3}};
    sessions.resize(specs.size());
    for (std::size_t i = 0; i < specs.size(); ++i) {
      if (!sessions[i].empty() && registry->find_if_open(sessions[i])) continue;
      sessions[i] = registry->create("fuzz", specs[i])->info().id;
    }
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

// The body with its session field pointed at a live session, or none when it is no map.
std::optional<std::string> retargeted(const std::string& body, const std::vector<std::string>& sessions) {
  proto::Value value;
  try {
    value = proto::decode(body, 1 << 20);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  auto* map = std::get_if<proto::Map>(&value.data);
  if (map == nullptr) return std::nullopt;
  for (auto& [key, field] : *map) {
    const auto* name = field.get_if<std::string>();
    if (key != "session" || name == nullptr || name->empty()) continue;
    field = proto::Value(sessions[static_cast<unsigned char>(name->back()) % sessions.size()]);
  }
  return proto::encode(value);
}

[[noreturn]] void fail(const std::string& why, const std::string& reply) {
  std::fprintf(stderr, "fuzz_request: %s\nreply: %s\n", why.c_str(), reply.c_str());
  std::abort();
}

void check_reply(const std::optional<std::string>& reply) {
  if (!reply) return;  // a deferred reply (none with the sync learner and no state dir)
  const proto::Value decoded = proto::decode(*reply, std::size_t{1} << 30);
  const proto::Value* ok = decoded.find("ok");
  if (ok == nullptr || ok->get_if<bool>() == nullptr) fail("a reply without ok", *reply);
  if (*ok->get_if<bool>()) return;
  const proto::Value* error = decoded.find("error");
  const proto::Value* code = error ? error->find("code") : nullptr;
  if (code == nullptr || code->get_if<std::string>() == nullptr) fail("an error without a code", *reply);
  if (*code->get_if<std::string>() == proto::code::kInternal) {
    const proto::Value* message = error->find("message");
    fail("an internal error from a network input: " +
             (message && message->get_if<std::string>() ? *message->get_if<std::string>() : std::string()),
         *reply);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Fixture& f = fixture();
  f.ensure_sessions();
  const std::string body(reinterpret_cast<const char*>(data), size);
  check_reply(f.handler->handle("fuzzer", body));
  if (const auto pointed = retargeted(body, f.sessions)) check_reply(f.handler->handle("fuzzer", *pointed));
  return 0;
}
