// Mutation fuzzing of the request handler: valid requests, corrupted byte by byte and field
// by field, must each get a well-formed reply with a known error code (never "internal"),
// and the sessions they hit must go on working.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <set>

#include "proto/codec.h"
#include "proto/error.h"
#include "service/request_handler.h"

using namespace tcrl;
using proto::Array;
using proto::Map;
using proto::Value;

namespace {

class Fuzzer {
 public:
  explicit Fuzzer(std::uint64_t seed) : rng_(seed) {}

  std::size_t below(std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_); }

  // A value of a random type, often one a field does not expect.
  Value any_value(int depth = 0) {
    switch (below(depth > 2 ? 12 : 15)) {
      case 0: return Value();
      case 1: return Value(below(2) == 0);
      case 2: return Value(std::numeric_limits<std::int64_t>::max());
      case 3: return Value(std::int64_t{-1} - static_cast<std::int64_t>(below(1000)));
      case 4: return Value(std::numeric_limits<double>::quiet_NaN());
      case 5: return Value(-std::numeric_limits<double>::infinity());
      case 6: return Value(1e300);
      case 7: return Value(static_cast<std::int64_t>(below(10)));
      case 8: return below(2) == 0 ? Value(std::string()) : Value(std::string(5000, 'x'));
      case 9: return Value(proto::Bin{std::string(below(40), '\x7f')});  // bin of random length
      case 10: return Value(proto::float32_bin({1.0f, std::numeric_limits<float>::infinity(), 0.0f, 2.0f}));
      case 11: return Value(0.5);
      case 12: {
        Array a;
        for (std::size_t i = 0, n = below(6); i < n; ++i) a.push_back(any_value(depth + 1));
        return Value(std::move(a));
      }
      case 13: return Value(Array(below(5000), Value(0.25)));
      default: {
        Map m;
        for (std::size_t i = 0, n = below(4); i < n; ++i) m.emplace_back(std::to_string(i).insert(0, 1, 'k'), any_value(depth + 1));
        return Value(std::move(m));
      }
    }
  }

  // One field of the request (at any depth) replaced, dropped or added.
  Value mutate_fields(Value body) {
    Map* m = std::get_if<Map>(&body.data);
    if (m == nullptr || m->empty()) return body;
    const std::size_t k = below(m->size());
    switch (below(4)) {
      case 0: (*m)[k].second = any_value(); break;
      case 1: m->erase(m->begin() + static_cast<std::ptrdiff_t>(k)); break;
      case 2: m->emplace_back(below(2) == 0 ? "unknown_field" : (*m)[k].first + "_", any_value()); break;
      default:
        if (std::get_if<Map>(&(*m)[k].second.data) != nullptr) {
          (*m)[k].second = mutate_fields((*m)[k].second);
        } else if (auto* a = std::get_if<Array>(&(*m)[k].second.data); a && !a->empty()) {
          (*a)[below(a->size())] = any_value();
        } else {
          (*m)[k].second = any_value();
        }
    }
    return body;
  }

  // The encoded request with bytes flipped, overwritten, cut, repeated or inserted.
  std::string mutate_bytes(std::string bytes) {
    static const char special[] = {'\xc1', '\xff', '\xdf', '\xdd', '\xc6', '\xcb', '\x00', '\x7f', '\xd4'};
    for (std::size_t i = 0, n = 1 + below(4); i < n && !bytes.empty(); ++i) {
      const std::size_t at = below(bytes.size());
      switch (below(5)) {
        case 0: bytes[at] = static_cast<char>(bytes[at] ^ (1 << below(8))); break;
        case 1: bytes[at] = special[below(sizeof special)]; break;
        case 2: bytes.resize(at); break;
        case 3: bytes = bytes.substr(0, at) + bytes.substr(at, below(16)) + bytes.substr(at); break;
        default: bytes.insert(at, 1, special[below(sizeof special)]);
      }
    }
    return bytes;
  }

 private:
  std::mt19937_64 rng_;
};

const std::set<std::string> kCodes = {proto::code::kBadMessage, proto::code::kBadVersion, proto::code::kUnknownOp,
                                      proto::code::kBadField,   proto::code::kUnknownSession, proto::code::kLimit,
                                      proto::code::kUnavailable};

// A sync handler without a state dir answers every request at once.
Value call(service::RequestHandler& handler, const Value& body) {
  const auto reply = handler.handle("peer", proto::encode(body));
  REQUIRE(reply.has_value());
  return proto::decode(*reply, 1 << 20);
}

std::string session_of(const Value& created) {
  const Value* id = created.find("session");
  INFO(proto::type_name(created) << " reply, error: " << (created.find("error") ? *created.find("error")->find("message")->get_if<std::string>() : ""));
  REQUIRE(id != nullptr);
  return *id->get_if<std::string>();
}

}  // namespace

TEST_CASE("corrupted requests each get a clear error and leave the server working", "[hostile]") {
  service::ServerOptions options;
  options.sync_learner = true;
  options.max_message_bytes = 64 * 1024;
  options.max_total_mb = 256;
  options.max_sessions = 8;
  service::SessionRegistry registry(options);
  service::Mailbox mailbox;
  service::RequestHandler handler(options, registry, nullptr, nullptr, mailbox);

  const std::string dqn = session_of(call(handler, Value(Map{{"v", 1}, {"op", "create"}, {"algo", "tc-dqn"},
                                                            {"obs_dim", 4}, {"action", Map{{"n", 2}}}, {"seed", 3},
                                                            {"config", Map{{"learning_starts", 50.0}}}})));
  const std::string ddpg = session_of(call(
      handler, Value(Map{{"v", 1}, {"op", "create"}, {"algo", "tc-ddpg"}, {"obs_dim", 3},
                         {"action", Map{{"low", Array{-2.0}}, {"high", Array{2.0}}}}, {"seed", 4},
                         {"config", Map{{"learning_starts", 50.0}, {"batch", 16.0}}}})));
  const Array obs4 = {0.1, -0.2, 0.03, 0.4};
  const Array obs3 = {1.0, 0.0, -0.5};
  const std::vector<Value> valid = {
      Value(Map{{"v", 1}, {"op", "hello"}, {"id", 1}}),
      Value(Map{{"v", 1}, {"op", "list"}, {"id", 2}}),
      Value(Map{{"v", 1}, {"op", "stats"}, {"id", 3}, {"session", dqn}}),
      Value(Map{{"v", 1}, {"op", "save"}, {"id", 4}, {"session", ddpg}}),
      Value(Map{{"v", 1}, {"op", "act"}, {"id", 5}, {"session", dqn}, {"obs", obs4}, {"explore", true}}),
      Value(Map{{"v", 1}, {"op", "act"}, {"id", 6}, {"session", ddpg}, {"obs", Array{Value(obs3), Value(obs3)}}}),
      Value(Map{{"v", 1}, {"op", "act"}, {"id", 7}, {"session", dqn}, {"obs", proto::float32_bin({0, 1, 2, 3, 4, 5, 6, 7})}}),
      Value(Map{{"v", 1}, {"op", "step"}, {"id", 8}, {"session", dqn}, {"actor", "a"}, {"obs", obs4}, {"reset", true}}),
      Value(Map{{"v", 1}, {"op", "step"}, {"id", 9}, {"session", dqn}, {"actor", "a"}, {"obs", obs4},
                {"reward", 1.0}, {"terminated", false}, {"truncated", false}, {"seq", 9}}),
      Value(Map{{"v", 1}, {"op", "step"}, {"id", 10}, {"session", ddpg}, {"actor", "b"}, {"obs", obs3}, {"reward", -3.0}}),
      Value(Map{{"v", 1}, {"op", "observe"}, {"id", 11}, {"session", ddpg},
                {"transitions", Array{Map{{"obs", obs3}, {"action", Array{0.5}}, {"reward", -1.0},
                                          {"next_obs", obs3}, {"terminated", false}, {"truncated", true}}}}}),
      Value(Map{{"v", 1}, {"op", "create"}, {"id", 12}, {"algo", "dqn"}, {"obs_dim", 2}, {"action", Map{{"n", 3}}},
                {"config", Map{{"hidden", Array{8.0}}, {"replay_capacity", 1000.0}}}}),
      Value(Map{{"v", 1}, {"op", "close"}, {"id", 13}, {"session", "0000000000000000"}}),
  };

  Fuzzer fuzz(20261213);
  std::map<std::string, int> seen_codes;
  int ok_replies = 0;
  for (int i = 0; i < 20000; ++i) {
    const Value& seed = valid[fuzz.below(valid.size())];
    std::string bytes;
    switch (fuzz.below(3)) {
      case 0: bytes = fuzz.mutate_bytes(proto::encode(seed)); break;
      case 1: bytes = proto::encode(fuzz.mutate_fields(seed)); break;
      default: bytes = fuzz.mutate_bytes(proto::encode(fuzz.mutate_fields(seed)));
    }
    std::optional<std::string> reply_bytes;
    REQUIRE_NOTHROW(reply_bytes = handler.handle("peer", bytes));
    REQUIRE(reply_bytes.has_value());
    const Value reply = proto::decode(*reply_bytes, 1 << 20);
    const Value* ok = reply.find("ok");
    REQUIRE(ok != nullptr);
    REQUIRE(ok->get_if<bool>() != nullptr);
    if (*ok->get_if<bool>()) {
      ++ok_replies;
      continue;
    }
    const Value* error = reply.find("error");
    REQUIRE(error != nullptr);
    const std::string code = *error->find("code")->get_if<std::string>();
    INFO("request " << i << ": " << code << ": " << *error->find("message")->get_if<std::string>());
    CHECK(kCodes.count(code) == 1);
    CHECK(!error->find("message")->get_if<std::string>()->empty());
    ++seen_codes[code];
  }
  // The corpus reaches every kind of failure a request can have, and some survive as valid.
  for (const char* code : {"bad_message", "bad_version", "unknown_op", "bad_field", "unknown_session", "limit", "unavailable"}) {
    INFO(code);
    CHECK(seen_codes[code] > 0);
  }
  CHECK(ok_replies > 100);

  // Both sessions still learn and act: finite, in-range actions and steps that count.
  const Value before = *call(handler, Value(Map{{"v", 1}, {"op", "stats"}, {"session", ddpg}})).find("stats");
  for (int t = 0; t < 100; ++t) {
    Map step = {{"v", 1}, {"op", "step"}, {"session", ddpg}, {"actor", "after"}, {"obs", obs3}};
    if (t == 0) step.emplace_back("reset", true); else step.emplace_back("reward", -1.0);
    const Value reply = call(handler, Value(std::move(step)));
    REQUIRE(*reply.find("ok") == Value(true));
    const double a = (*reply.find("action")->get_if<Array>())[0].number();
    CHECK(std::isfinite(a));
    CHECK(std::abs(a) <= 2.0);
  }
  const Value after = *call(handler, Value(Map{{"v", 1}, {"op", "stats"}, {"session", ddpg}})).find("stats");
  CHECK(after.find("env_steps")->number() == before.find("env_steps")->number() + 99);
  CHECK(after.find("nonfinite_steps")->number() == 0);
  const Value act = call(handler, Value(Map{{"v", 1}, {"op", "act"}, {"session", dqn}, {"obs", obs4}, {"explore", false}}));
  const std::int64_t action = *act.find("action")->get_if<std::int64_t>();
  CHECK((action == 0 || action == 1));
}
