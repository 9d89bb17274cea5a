// The C++ clients' request loop against a scripted server: a request answered
// `unavailable` with a retry hint (a session being restored) is asked again after the hint;
// one without a hint is the caller's error.
#include <catch2/catch.hpp>

#include <atomic>
#include <thread>

#include <zmq_addon.hpp>

#include "clients/net/lazy_pirate_client.h"
#include "proto/codec.h"

using namespace tcrl;
using proto::Map;
using proto::Value;

TEST_CASE("a request answered unavailable with a retry hint is asked again; without one it fails", "[clients]") {
  zmq::context_t context;
  zmq::socket_t router(context, zmq::socket_type::router);
  router.bind("tcp://127.0.0.1:*");
  const std::string endpoint = router.get(zmq::sockopt::last_endpoint);
  std::atomic<int> asked{0};
  std::thread server([&] {
    for (int n = 0; n < 4; ++n) {
      std::vector<zmq::message_t> frames;
      if (!zmq::recv_multipart(router, std::back_inserter(frames))) return;
      const Value request = proto::decode(frames.back().to_string_view(), 1 << 20);
      const Value id = *request.find("id");
      ++asked;
      Map reply{{"v", 1}, {"id", id}};
      if (n < 2) {  // restoring
        reply.emplace_back("ok", false);
        reply.emplace_back("error", Map{{"code", "unavailable"}, {"message", "restoring"}, {"retry_after_ms", 10}});
      } else if (n == 2) {
        reply.emplace_back("ok", true);
      } else {  // no hint
        reply.emplace_back("ok", false);
        reply.emplace_back("error", Map{{"code", "unavailable"}, {"message", "disk full"}});
      }
      const std::string body = proto::encode(Value(std::move(reply)));
      std::array<zmq::const_buffer, 3> out = {zmq::buffer(frames.front().data(), frames.front().size()),
                                              zmq::const_buffer(), zmq::buffer(body)};
      zmq::send_multipart(router, out);
    }
  });
  clients::LazyPirateClient client(endpoint, 2000, 0);
  CHECK(*client.call({{"op", "stats"}, {"session", "s"}}).find("ok") == Value(true));
  CHECK(asked == 3);
  CHECK_THROWS_WITH(client.call({{"op", "save"}, {"session", "s"}}), Catch::Matchers::Contains("disk full"));
  CHECK(asked == 4);
  server.join();
}
