// Who a message came from: the routing id a connection declared (read with its length, so
// a leading zero byte does not hide it), the connection itself, and a reply that comes
// later reaching only the connection its request came on.
#include <catch2/catch.hpp>

#include <chrono>
#include <optional>
#include <thread>

#include <zmq_addon.hpp>

#include "raw_client.h"
#include "reply_fields.h"
#include "service/connection_identity.h"
#include "test_server.h"

using namespace tcrl;
using proto::Array;
using proto::Map;
using proto::Value;
using service::RoutingIdOrigin;
using testing::at;
using testing::RawClient;

namespace {

// A ROUTER on a free loopback port and the clients that connect to it.
struct Router {
  zmq::context_t context{1};
  zmq::socket_t socket{context, zmq::socket_type::router};
  std::string endpoint;
  Router() {
    socket.set(zmq::sockopt::rcvtimeo, 5000);
    socket.bind("tcp://127.0.0.1:*");
    endpoint = socket.get(zmq::sockopt::last_endpoint);
    socket.bind("inproc://connection-identity-test");
  }
  // A client with routing_id (none when empty) sends one message; the frames it arrives as.
  std::vector<zmq::message_t> message_from(zmq::socket_t& client) {
    client.send(zmq::str_buffer("hello"), zmq::send_flags::none);
    std::vector<zmq::message_t> frames;
    REQUIRE(zmq::recv_multipart(socket, std::back_inserter(frames)));
    return frames;
  }
  zmq::socket_t client(const std::string& routing_id, const std::string& where = {}) {
    zmq::socket_t s(context, zmq::socket_type::dealer);
    s.set(zmq::sockopt::linger, 0);
    if (!routing_id.empty()) s.set(zmq::sockopt::routing_id, routing_id);
    s.connect(where.empty() ? endpoint : where);
    return s;
  }
  RoutingIdOrigin origin_of(const std::string& routing_id, const std::string& where = {}) {
    zmq::socket_t s = client(routing_id, where);
    const auto frames = message_from(s);
    return service::routing_id_origin(frames[0].to_string_view(), frames.back());
  }
};

}  // namespace

TEST_CASE("a declared routing id is read with its length, so a leading zero byte cannot pass for none", "[connection]") {
  Router router;
  CHECK(router.origin_of("") == RoutingIdOrigin::assigned);
  CHECK(router.origin_of("plant-7") == RoutingIdOrigin::declared);
  CHECK(router.origin_of(std::string("\0abcd", 5)) == RoutingIdOrigin::reserved);  // libzmq's own form
  CHECK(router.origin_of(std::string("\0", 1)) == RoutingIdOrigin::reserved);
  CHECK(router.origin_of(std::string("\0abcdefghijklmnopqrst", 21)) == RoutingIdOrigin::reserved);
  CHECK(router.origin_of("", "inproc://connection-identity-test") == RoutingIdOrigin::in_process);
}

TEST_CASE("a message's connection stays open while its client is connected, and not after", "[connection]") {
  Router router;
  std::optional<zmq::socket_t> client(router.client(""));
  const auto frames = router.message_from(*client);
  const service::Connection connection = service::connection_of(frames.back());
  REQUIRE(connection.known());
  CHECK(service::still_open(connection));
  client.reset();  // the client goes
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (service::still_open(connection) && std::chrono::steady_clock::now() < deadline) {
    zmq::pollitem_t items[] = {{router.socket.handle(), 0, ZMQ_POLLIN, 0}};
    zmq::poll(items, 1, std::chrono::milliseconds(20));  // lets libzmq see the close
  }
  CHECK_FALSE(service::still_open(connection));
  // An inproc message has no connection to lose.
  zmq::socket_t local = router.client("", "inproc://connection-identity-test");
  CHECK_FALSE(service::connection_of(router.message_from(local).back()).known());
  CHECK(service::still_open(service::Connection{}));
}

TEST_CASE("a reply that comes later never reaches another connection that took its routing id",
          "[connection][integration][heavy]") {  // heavy: its 512-wide learner outlasts the timeouts under ASan
  auto options = testing::test_options(/*sync_learner=*/false);
  options.max_learner_lag = 1;
  options.max_actors_per_session = 16;
  testing::TestServer server(options);
  // A session whose learner takes about half a second per transition: steps wait for it.
  RawClient owner(server.endpoint());
  const Value created = owner.call({{"op", "create"}, {"algo", "tc-dqn"}, {"obs_dim", 4}, {"action", Map{{"n", 2}}},
                                    {"seed", 1},
                                    {"config", Map{{"hidden", Array{512.0, 512.0}}, {"batch", 512.0},
                                                   {"updates_per_step", 16.0}, {"learning_starts", 512.0}}}});
  const std::string session = testing::text(created, "session");
  Array transitions;
  const Array obs = {0.1, -0.2, 0.03, 0.4};
  for (int i = 0; i < 512; ++i) transitions.emplace_back(Map{{"obs", obs}, {"action", i % 2}, {"reward", 1.0}, {"next_obs", obs}});
  REQUIRE(testing::integer(owner.call({{"op", "observe"}, {"session", session}, {"transitions", transitions}}),
                           "observed") == 512);

  // The victim (a plaintext client may choose its routing id) sends steps that wait, and goes.
  constexpr int kSteps = 6;
  {
    RawClient victim(server.endpoint(), zmq::socket_type::dealer, 5000, std::nullopt, "plant-7");
    victim.send({{"op", "step"}, {"id", 0}, {"session", session}, {"actor", "a"}, {"obs", obs}, {"reset", true}});
    REQUIRE(at(victim.receive(), "ok") == Value(true));
    for (int id = 1; id <= kSteps; ++id) {
      victim.send({{"op", "step"}, {"id", id}, {"session", session}, {"actor", "a"}, {"obs", obs}, {"reward", 1.0}});
    }
    REQUIRE(at(victim.receive(), "ok") == Value(true));  // the first learning step; the rest wait
  }
  // Another connection takes its routing id once the server has let the old one go.
  std::optional<RawClient> thief;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (std::chrono::steady_clock::now() < deadline) {
    thief.emplace(server.endpoint(), zmq::socket_type::dealer, 5000, std::nullopt, "plant-7");
    // While the id is still taken, libzmq reads this request's first frame as the id, and
    // the server sees a malformed message.
    const Value reply = thief->call({{"op", "hello"}, {"id", 99}});
    if (at(reply, "ok") == Value(true) && testing::integer(reply, "id") == 99) break;
    thief.reset();
  }
  REQUIRE(thief.has_value());
  // The waiting steps are answered as the learner takes their transitions: every reply goes
  // to the victim's closed connection, so each is dropped and none reaches the thief.
  RawClient watcher(server.endpoint());
  for (;;) {
    const Value stats = at(watcher.call({{"op", "stats"}, {"session", session}}), "stats");
    if (testing::integer(stats, "env_steps") >= 512 + kSteps) break;
    REQUIRE(std::chrono::steady_clock::now() < deadline + std::chrono::seconds(20));
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  CHECK(server.server().dropped_replies() >= kSteps - 3);  // one or two may have gone before the victim did
  CHECK_FALSE(thief->has_message());
}
