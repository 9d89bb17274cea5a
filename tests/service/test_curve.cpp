// A CURVE server through real sockets: only authorized keys get a connection, each
// session belongs to the key that created it (admins apart), and that survives a restart.
#include <catch2/catch.hpp>

#include <chrono>
#include <fstream>
#include <thread>

#include <sys/stat.h>

#include "proto/curve_certificate.h"
#include "raw_client.h"
#include "reply_fields.h"
#include "service/client_keys.h"
#include "service/request_handler.h"
#include "service/router_loop.h"
#include "test_server.h"

using namespace tcrl;
using proto::Array;
using proto::Map;
using proto::Value;
using testing::array;
using testing::at;
using testing::integer;
using testing::RawClient;
using testing::text;
namespace fs = std::filesystem;

namespace {

// A server pair, authorized clients alice, bob and root (root an admin), and carol, whose
// key the server does not know.
struct Keys {
  explicit Keys(const fs::path& root_dir) : dir(root_dir) {
    fs::remove_all(dir);
    proto::write_certificate_pair(dir / "server", "server", proto::generate_certificate());
    for (const char* name : {"alice", "bob", "root"}) {
      proto::write_certificate_pair(dir / "authorized", name, proto::generate_certificate());
    }
    proto::write_certificate_pair(dir / "unknown", "carol", proto::generate_certificate());
  }
  ~Keys() { fs::remove_all(dir); }

  proto::CurveClientKeys client(const std::string& name, const std::string& where = "authorized") const {
    return proto::read_client_keys(dir / "server" / "server.key", dir / where / (name + ".key_secret"));
  }

  service::ServerOptions options(const fs::path& state_dir) const {
    auto options = testing::test_options(/*sync_learner=*/true, state_dir.string());
    options.curve_secret_key_file = (dir / "server" / "server.key_secret").string();
    options.authorized_keys_dir = (dir / "authorized").string();
    fs::create_directories(state_dir);
    std::ofstream(state_dir / "admin-keys") << "# admins see every session\nroot\n";
    return options;
  }

  fs::path dir;
};

std::unique_ptr<RawClient> client_of(const testing::TestServer& server, const proto::CurveClientKeys& keys) {
  return std::make_unique<RawClient>(server.endpoint(), zmq::socket_type::dealer, 5000, keys);
}

std::string create_dqn(RawClient& client) {
  const Value created = client.call({{"op", "create"}, {"algo", "dqn"}, {"obs_dim", 2}, {"action", Map{{"n", 2}}},
                                     {"config", Map{{"learning_starts", 8.0}, {"batch", 4.0}}}});
  return text(created, "session");
}

// n steps of a new episode, numbered from first_seq; the stats after them.
Value train(RawClient& client, const std::string& session, int n, int first_seq = 0) {
  for (int i = 0; i < n; ++i) {
    Map step = {{"op", "step"}, {"session", session}, {"obs", Array{0.01 * i, -0.02 * i}}, {"seq", first_seq + i}};
    if (i == 0) step.emplace_back("reset", true);
    if (i > 0) step.emplace_back("reward", 1.0);
    REQUIRE(at(client.call(std::move(step)), "ok") == Value(true));
  }
  return at(client.call({{"op", "stats"}, {"session", session}}), "stats");
}

std::vector<std::string> listed(RawClient& client) {
  std::vector<std::string> ids;
  const Value reply = client.call({{"op", "list"}});
  for (const Value& s : testing::array(reply, "sessions")) ids.push_back(text(s, "session"));
  return ids;
}

std::string error_code(const Value& reply) {
  REQUIRE(at(reply, "ok") == Value(false));
  return text(at(reply, "error"), "code");
}

}  // namespace

TEST_CASE("endpoints only this machine reaches are told from the others", "[curve]") {
  CHECK_FALSE(service::reachable_from_other_hosts("tcp://127.0.0.1:5555"));
  CHECK_FALSE(service::reachable_from_other_hosts("tcp://127.0.0.2:*"));
  CHECK_FALSE(service::reachable_from_other_hosts("tcp://localhost:5555"));
  CHECK_FALSE(service::reachable_from_other_hosts("tcp://[::1]:5555"));
  CHECK_FALSE(service::reachable_from_other_hosts("ipc:///tmp/tcrl.sock"));
  CHECK(service::reachable_from_other_hosts("tcp://*:5555"));
  CHECK(service::reachable_from_other_hosts("tcp://0.0.0.0:5555"));
  CHECK(service::reachable_from_other_hosts("tcp://10.1.2.3:5555"));
  CHECK(service::reachable_from_other_hosts("tcp://eth0:5555"));
}

TEST_CASE("with CURVE, an unknown key and a plaintext client get no connection and no reply", "[integration][curve]") {
  const Keys keys(testing::fresh_state_dir("curve-keys-refused"));
  const auto state = testing::fresh_state_dir("curve-refused");
  testing::TestServer server(keys.options(state));

  RawClient carol(server.endpoint(), zmq::socket_type::dealer, 5000, keys.client("carol", "unknown"));
  carol.send({{"op", "hello"}});
  const auto carol_refused = carol.refusal();
  REQUIRE(carol_refused);
  CHECK_THAT(*carol_refused, Catch::Contains("refused this client's CURVE key"));

  RawClient plaintext(server.endpoint());
  plaintext.send({{"op", "hello"}});
  const auto plaintext_refused = plaintext.refusal();
  REQUIRE(plaintext_refused);

  // The refusals came after the requests were sent: nothing was answered.
  CHECK_FALSE(carol.has_message());
  CHECK_FALSE(plaintext.has_message());

  // A client the server knows is served meanwhile.
  const auto alice = client_of(server, keys.client("alice"));
  const Value hello = alice->call({{"op", "hello"}});
  CHECK(at(hello, "curve") == Value(true));
  CHECK(text(at(hello, "client"), "name") == "alice");
  CHECK(at(at(hello, "client"), "admin") == Value(false));
  CHECK(text(at(hello, "client"), "key") == keys.client("alice").client.public_key);
  fs::remove_all(state);
}

TEST_CASE("with CURVE, a session belongs to the key that created it", "[integration][curve]") {
  const Keys keys(testing::fresh_state_dir("curve-keys-owner"));
  const auto state = testing::fresh_state_dir("curve-owner");
  testing::TestServer server(keys.options(state));
  const auto alice = client_of(server, keys.client("alice"));
  const auto bob = client_of(server, keys.client("bob"));

  const std::string session = create_dqn(*alice);
  const Value trained = train(*alice, session, 40);
  CHECK(integer(trained, "env_steps") == 39);
  CHECK(integer(trained, "gradient_steps") > 0);  // an authorized key trains
  CHECK(text(trained, "owner") == "alice");
  const std::string bobs = create_dqn(*bob);

  // Every op on alice's session is refused to bob, and list does not show it to him.
  const std::vector<Map> ops = {
      {{"op", "stats"}, {"session", session}},
      {{"op", "act"}, {"session", session}, {"obs", Array{0.0, 0.0}}},
      {{"op", "step"}, {"session", session}, {"obs", Array{0.0, 0.0}}, {"reset", true}},
      {{"op", "observe"},
       {"session", session},
       {"transitions", Array{Map{{"obs", Array{0.0, 0.0}}, {"action", 0}, {"reward", 1.0}, {"next_obs", Array{0.0, 0.0}}}}}},
      {{"op", "end_stream"}, {"session", session}, {"actor", "default"}},
      {{"op", "export"}, {"session", session}},
      {{"op", "save"}, {"session", session}},
      {{"op", "close"}, {"session", session}},
      {{"op", "configure"}, {"session", session}, {"settings", Map{{"learning", false}}}},
  };
  for (const Map& op : ops) {
    const Value reply = bob->call(op);
    INFO(text(Value(op), "op"));
    CHECK(error_code(reply) == "unauthorized");
    CHECK_THAT(text(at(reply, "error"), "message"), Catch::Contains("belongs to another client key"));
  }
  CHECK(listed(*bob) == std::vector<std::string>{bobs});
  CHECK(listed(*alice) == std::vector<std::string>{session});

  // Alice's session is as she left it, and learns on.
  const Value after = at(alice->call({{"op", "stats"}, {"session", session}}), "stats");
  CHECK(integer(after, "env_steps") == integer(trained, "env_steps"));
  CHECK(integer(after, "gradient_steps") == integer(trained, "gradient_steps"));
  CHECK(integer(after, "actors") == 1);
  CHECK(at(after, "learning") == Value(true));  // bob's configure changed nothing
  CHECK(array(after, "configured").empty());
  CHECK(integer(train(*alice, session, 5, 40), "env_steps") == 39 + 4);
  // Her own configure is recorded under her certificate's name.
  const Value configured = alice->call({{"op", "configure"}, {"session", session}, {"settings", Map{{"lr", 0.001}}}});
  CHECK(text(configured, "client") == "alice");
  CHECK(text(array(at(alice->call({{"op", "stats"}, {"session", session}}), "stats"), "configured").at(0), "client") ==
        "alice");

  // An admin sees and reaches both.
  const auto root = client_of(server, keys.client("root"));
  const Value root_hello = root->call({{"op", "hello"}});
  CHECK(at(at(root_hello, "client"), "admin") == Value(true));
  auto all = listed(*root);
  std::sort(all.begin(), all.end());
  auto both = std::vector<std::string>{session, bobs};
  std::sort(both.begin(), both.end());
  CHECK(all == both);
  const Value root_stats = root->call({{"op", "stats"}, {"session", session}});
  CHECK(text(at(root_stats, "stats"), "owner") == "alice");
  fs::remove_all(state);
}

TEST_CASE("with CURVE, ownership survives a restart, and reloaded keys admit a new client", "[integration][curve]") {
  const Keys keys(testing::fresh_state_dir("curve-keys-restart"));
  const auto state = testing::fresh_state_dir("curve-restart");
  std::string session;
  {
    testing::TestServer server(keys.options(state));
    session = create_dqn(*client_of(server, keys.client("alice")));
  }  // saved at shutdown
  testing::TestServer server(keys.options(state));
  REQUIRE(server.restored() == 1);
  const auto alice = client_of(server, keys.client("alice"));
  const auto bob = client_of(server, keys.client("bob"));
  CHECK(listed(*alice) == std::vector<std::string>{session});
  CHECK(listed(*bob).empty());
  CHECK(error_code(bob->call({{"op", "stats"}, {"session", session}})) == "unauthorized");
  CHECK(integer(train(*alice, session, 3), "env_steps") == 2);

  // carol's certificate added, then the keys re-read (what SIGHUP does): she is admitted.
  fs::copy_file(keys.dir / "unknown" / "carol.key", keys.dir / "authorized" / "carol.key");
  server.server().client_keys()->reload();
  const auto carol = client_of(server, keys.client("carol", "unknown"));
  const Value carol_hello = carol->call({{"op", "hello"}});
  CHECK(text(at(carol_hello, "client"), "name") == "carol");
  CHECK(listed(*carol).empty());
  fs::remove_all(state);
}

TEST_CASE("with CURVE, a key removed at a reload loses its open connection, and its sessions stay", "[integration][curve]") {
  const Keys keys(testing::fresh_state_dir("curve-keys-revoke"));
  const auto state = testing::fresh_state_dir("curve-revoke");
  testing::TestServer server(keys.options(state));
  const auto alice = client_of(server, keys.client("alice"));
  const auto bob = client_of(server, keys.client("bob"));
  const std::string session = create_dqn(*alice);
  const Value trained = train(*alice, session, 20);

  // alice's certificate removed, then the keys re-read (what SIGHUP does), her socket still open.
  fs::rename(keys.dir / "authorized" / "alice.key", keys.dir / "alice.key");
  server.server().client_keys()->reload();
  const std::vector<Map> ops = {
      {{"op", "hello"}},
      {{"op", "list"}},
      {{"op", "create"}, {"algo", "dqn"}, {"obs_dim", 2}, {"action", Map{{"n", 2}}}},
      {{"op", "stats"}, {"session", session}},
      {{"op", "step"}, {"session", session}, {"obs", Array{0.0, 0.0}}, {"reward", 1.0}, {"seq", 20}},
      {{"op", "configure"}, {"session", session}, {"settings", Map{{"learning", false}}}},
  };
  for (const Map& op : ops) {
    const Value reply = alice->call(op);
    INFO(text(Value(op), "op"));
    CHECK(error_code(reply) == "unauthorized");
    CHECK_THAT(text(at(reply, "error"), "message"), Catch::Contains("no longer in the server's --authorized-keys"));
  }
  CHECK(integer(at(bob->call({{"op", "hello"}}), "limits"), "max_sessions") > 0);  // other keys are served as before

  // Her session is as she left it: nothing she sent after the reload reached it.
  const auto root = client_of(server, keys.client("root"));
  CHECK(listed(*root) == std::vector<std::string>{session});
  const Value kept = at(root->call({{"op", "stats"}, {"session", session}}), "stats");
  CHECK(integer(kept, "env_steps") == integer(trained, "env_steps"));
  CHECK(at(kept, "learning") == Value(true));
  CHECK(array(kept, "configured").empty());

  // Given back her key, the same connection is served again.
  fs::rename(keys.dir / "alice.key", keys.dir / "authorized" / "alice.key");
  server.server().client_keys()->reload();
  CHECK(listed(*alice) == std::vector<std::string>{session});
  fs::remove_all(state);
}

TEST_CASE("with CURVE, a connection that chose its own routing id is refused, so no later reply can reach another key", "[integration][curve]") {
  const Keys keys(testing::fresh_state_dir("curve-keys-routing-id"));
  const auto state = testing::fresh_state_dir("curve-routing-id");
  testing::TestServer server(keys.options(state));
  RawClient chosen(server.endpoint(), zmq::socket_type::dealer, 5000, keys.client("alice"), "plant-7");
  for (const Map& op : std::vector<Map>{{{"op", "hello"}}, {{"op", "list"}}}) {
    const Value reply = chosen.call(op);
    CHECK(error_code(reply) == "unauthorized");
    CHECK_THAT(text(at(reply, "error"), "message"), Catch::Contains("Leave ZMQ_ROUTING_ID unset"));
  }
  const Value refused = chosen.call({{"op", "create"}, {"algo", "dqn"}, {"obs_dim", 2}, {"action", Map{{"n", 2}}}});
  CHECK(error_code(refused) == "unauthorized");

  // The same key without a routing id of its own is served, and sees that nothing was created.
  const auto alice = client_of(server, keys.client("alice"));
  CHECK(listed(*alice).empty());
  CHECK(!create_dqn(*alice).empty());
  fs::remove_all(state);
}

TEST_CASE("with CURVE, a routing id of libzmq's own form (a zero byte, then 4) gets no reply at all", "[integration][curve]") {
  const Keys keys(testing::fresh_state_dir("curve-keys-reserved-id"));
  const auto state = testing::fresh_state_dir("curve-reserved-id");
  testing::TestServer server(keys.options(state));
  // Its leading zero byte once hid the declared id, and such a connection was served.
  RawClient claimant(server.endpoint(), zmq::socket_type::dealer, 5000, keys.client("alice"), std::string("\0abcd", 5));
  claimant.send({{"op", "hello"}, {"id", 1}});
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (server.server().unanswered_reserved_ids() == 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  CHECK(server.server().unanswered_reserved_ids() == 1);
  // Counted, not answered: by the time a later client is served, nothing has come back.
  const auto alice = client_of(server, keys.client("alice"));
  CHECK(at(alice->call({{"op", "hello"}}), "ok") == Value(true));
  CHECK_FALSE(claimant.has_message());
  fs::remove_all(state);
}

TEST_CASE("without CURVE, a client may choose its routing id", "[integration]") {
  testing::TestServer server(testing::test_options(/*sync_learner=*/true));
  RawClient chosen(server.endpoint(), zmq::socket_type::dealer, 5000, std::nullopt, "plant-7");
  CHECK(at(chosen.call({{"op", "hello"}}), "ok") == Value(true));
}

TEST_CASE("with CURVE, a FIFO or an oversized file among the keys is refused, not waited on", "[integration][curve]") {
  const Keys keys(testing::fresh_state_dir("curve-keys-fifo"));
  const auto state = testing::fresh_state_dir("curve-fifo");
  auto options = keys.options(state);
  fs::remove(state / "admin-keys");
  REQUIRE(mkfifo((state / "admin-keys").c_str(), 0600) == 0);            // no writer: a blocking read waits forever
  REQUIRE(mkfifo((keys.dir / "authorized" / "mallory.key").c_str(), 0600) == 0);
  testing::TestServer server(options);  // reads both at start
  const auto root = client_of(server, keys.client("root"));
  const Value hello = root->call({{"op", "hello"}});
  CHECK(at(at(hello, "client"), "admin") == Value(false));  // the FIFO named no admin
  CHECK(text(at(hello, "client"), "name") == "root");

  // A reload (what SIGHUP does) returns, with the FIFO still there; then an endless file.
  server.server().client_keys()->reload();
  fs::remove(state / "admin-keys");
  {
    std::ofstream big(state / "admin-keys");
    big << "root\n" << std::string(2 << 20, '#') << "\n";
  }
  server.server().client_keys()->reload();
  CHECK(at(at(root->call({{"op", "hello"}}), "client"), "admin") == Value(false));
  std::ofstream(state / "admin-keys") << "root\n";
  server.server().client_keys()->reload();
  CHECK(at(at(root->call({{"op", "hello"}}), "client"), "admin") == Value(true));
  CHECK(server.server().client_keys()->size() == 3);  // alice, bob, root: not the FIFO
  fs::remove_all(state);
}

TEST_CASE("with CURVE, a session being restored answers unavailable to its owner and admins only", "[curve]") {
  const Keys keys(testing::fresh_state_dir("curve-keys-restoring"));
  const auto state = testing::fresh_state_dir("curve-restoring");
  const service::ServerOptions options = keys.options(state);
  const service::ClientKeys client_keys(keys.dir / "authorized", state / "admin-keys");
  service::SessionRegistry registry(options);
  service::Mailbox mailbox;
  service::RequestHandler handler(options, registry, nullptr, nullptr, mailbox, &client_keys);
  auto call = [&](const std::string& who, Map body) {
    body.insert(body.begin(), {"v", 1});
    const auto reply = handler.handle("peer", proto::encode(Value(std::move(body))), keys.client(who).client.public_key);
    REQUIRE(reply.has_value());
    return text(at(proto::decode(*reply, 1 << 20), "error"), "code");
  };
  const std::string id = "0123456789abcdef";
  registry.expect_restore({{id, keys.client("alice").client.public_key}});
  CHECK(call("alice", {{"op", "stats"}, {"session", id}}) == "unavailable");
  CHECK(call("root", {{"op", "stats"}, {"session", id}}) == "unavailable");
  CHECK(call("bob", {{"op", "stats"}, {"session", id}}) == "unauthorized");
  CHECK(call("bob", {{"op", "close"}, {"session", id}}) == "unauthorized");
  fs::remove_all(state);
}

TEST_CASE("a session made without CURVE is reachable by admins only once CURVE is on", "[integration][curve]") {
  const Keys keys(testing::fresh_state_dir("curve-keys-legacy"));
  const auto state = testing::fresh_state_dir("curve-legacy");
  std::string session;
  {
    testing::TestServer plain(testing::test_options(true, state.string()));
    RawClient client(plain.endpoint());
    session = create_dqn(client);
  }
  testing::TestServer server(keys.options(state));
  const Value refused = client_of(server, keys.client("alice"))->call({{"op", "stats"}, {"session", session}});
  CHECK(error_code(refused) == "unauthorized");
  CHECK_THAT(text(at(refused, "error"), "message"), Catch::Contains("only an admin key"));
  const Value admin_stats = client_of(server, keys.client("root"))->call({{"op", "stats"}, {"session", session}});
  CHECK(at(admin_stats, "ok") == Value(true));
  fs::remove_all(state);
}

TEST_CASE("a CURVE server refuses to start with a bad key file or keys directory", "[curve]") {
  const Keys keys(testing::fresh_state_dir("curve-keys-start"));
  auto options = keys.options(testing::fresh_state_dir("curve-start"));
  options.state_dir.clear();
  auto public_only = options;
  public_only.curve_secret_key_file = (keys.dir / "server" / "server.key").string();
  CHECK_THROWS_WITH(service::Server(public_only), Catch::Contains("holds no secret-key"));
  auto no_dir = options;
  no_dir.authorized_keys_dir = (keys.dir / "nowhere").string();
  CHECK_THROWS_WITH(service::Server(no_dir), Catch::Contains("not a directory"));
  auto half = options;
  half.authorized_keys_dir.clear();
  CHECK_THROWS_WITH(service::Server(half), Catch::Contains("needs both"));
}
