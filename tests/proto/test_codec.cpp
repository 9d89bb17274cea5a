#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include <nlohmann/json.hpp>

#include "proto/codec.h"
#include "proto/error.h"
#include "proto/fields.h"
#include "proto/utf8.h"
#include "proto/value_json.h"

using namespace tcrl;
using proto::Array;
using proto::Map;
using proto::Value;

namespace {

std::string read(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string code_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const proto::ProtocolError& e) {
    return e.code();
  }
  return "none";
}

Value decode(const std::string& bytes) { return proto::decode(bytes, 1 << 20); }

}  // namespace

TEST_CASE("every test vector decodes to its JSON and re-encodes to the same bytes", "[proto]") {
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(TCRL_VECTOR_DIR)) {
    if (entry.path().extension() != ".msgpack") continue;
    ++n;
    const std::string bytes = read(entry.path());
    auto json_path = entry.path();
    json_path.replace_extension(".json");
    INFO(entry.path().filename().string());
    const Value value = decode(bytes);
    CHECK(proto::to_json(value) == nlohmann::json::parse(read(json_path)));
    CHECK(proto::encode(value) == bytes);
  }
  CHECK(n >= 20);
}

TEST_CASE("values round-trip through msgpack", "[proto]") {
  const Value v(Map{{"v", 1},
                    {"op", "step"},
                    {"neg", std::int64_t{-123456789012}},
                    {"f", 0.1},
                    {"nil", nullptr},
                    {"bin", proto::float32_bin({1.5f, -2.0f})},
                    {"nested", Array{Value(Array{1, 2}), Value(Map{{"k", true}})}}});
  CHECK(decode(proto::encode(v)) == v);
}

TEST_CASE("malformed msgpack is bad_message", "[proto]") {
  CHECK(code_of([] { decode(std::string("\xc1", 1)); }) == "bad_message");              // reserved byte
  CHECK(code_of([] { decode(std::string("\x92\x01", 2)); }) == "bad_message");           // truncated array
  CHECK(code_of([] { decode(std::string("\x01\x02", 2)); }) == "bad_message");           // trailing bytes
  CHECK(code_of([] { decode(""); }) == "bad_message");
  CHECK(code_of([] { decode(std::string("\x81\x01\x02", 3)); }) == "bad_message");       // integer key
  CHECK(code_of([] { decode(std::string("\xd4\x01\x00", 3)); }) == "bad_message");       // ext
  CHECK(code_of([] { decode(std::string("\xcf\xff\xff\xff\xff\xff\xff\xff\xff", 9)); }) == "bad_message");  // > int64
  CHECK(code_of([] { decode(std::string(100, '\x91') + "\x01"); }) == "bad_message");    // 100 levels deep
  CHECK(code_of([] { decode(std::string("\xdd\xff\xff\xff\xff", 5)); }) == "bad_message");  // array of 4G, 5 bytes
  CHECK(code_of([] { decode(proto::encode(Value(Map{{"a", 1}, {"a", 2}}))); }) == "bad_message");
  CHECK(code_of([] { proto::decode(std::string(2000, 'x'), 1000); }) == "limit");
}

TEST_CASE("the envelope checks the map, the version and the op", "[proto]") {
  Value id;
  CHECK(code_of([&] { proto::parse_envelope(Value(Array{}), id); }) == "bad_message");
  CHECK(code_of([&] { proto::parse_envelope(Value(Map{{"v", 2}, {"op", "hello"}, {"id", 5}}), id); }) == "bad_version");
  CHECK(id == Value(5));  // the id is known for the error reply
  // PROTOCOL.md: any v other than the integer 1 is bad_version, 1.0 and "1" included.
  CHECK(code_of([&] { proto::parse_envelope(Value(Map{{"v", "1"}, {"op", "hello"}}), id); }) == "bad_version");
  CHECK(code_of([&] { proto::parse_envelope(Value(Map{{"v", 1.0}, {"op", "hello"}}), id); }) == "bad_version");
  CHECK(code_of([&] { proto::parse_envelope(Value(Map{{"v", 1}}), id); }) == "bad_field");
  CHECK(code_of([&] { proto::parse_envelope(Value(Map{{"v", 1}, {"op", 3}}), id); }) == "bad_field");
  CHECK(code_of([&] { proto::parse_envelope(Value(Map{{"op", "x"}, {"id", Array{}}}), id); }) == "bad_field");
  CHECK(proto::parse_envelope(Value(Map{{"op", "list"}, {"extra", "ignored"}}), id).op == "list");
}

TEST_CASE("float arrays come as numbers or float32 bin, finite and of the right size", "[proto]") {
  CHECK(proto::float_array(Value(Array{1, 2.5}), "obs") == std::vector<float>{1.0f, 2.5f});
  CHECK(proto::float_array(Value(proto::float32_bin({0.5f, -1.0f})), "obs", 2) == std::vector<float>{0.5f, -1.0f});
  CHECK(code_of([] { proto::float_array(Value(Array{1, 2}), "obs", 3); }) == "bad_field");
  CHECK(code_of([] { proto::float_array(Value(Array{1, "x"}), "obs"); }) == "bad_field");
  CHECK(code_of([] { proto::float_array(Value(Array{1.0, INFINITY}), "obs"); }) == "bad_field");
  CHECK(code_of([] { proto::float_array(Value(Array{1e39}), "obs"); }) == "bad_field");  // beyond float32
  CHECK(code_of([] { proto::float_array(Value(proto::Bin{"abc"}), "obs"); }) == "bad_field");
  CHECK(code_of([] { proto::float_array(Value(proto::float32_bin({NAN})), "obs"); }) == "bad_field");
  CHECK(code_of([] { proto::float_array(Value("1,2"), "obs"); }) == "bad_field");
  try {
    proto::float_array(Value(Array{1, 2, 3}), "obs", 4);
  } catch (const proto::ProtocolError& e) {
    CHECK(std::string(e.what()) == "obs has 3 values, expected 4");
  }
}

TEST_CASE("learning signals must be finite and within the magnitude bound", "[proto]") {
  CHECK(proto::signal_field(Value(Map{{"reward", -1.5}}), "reward") == -1.5f);
  CHECK(proto::signal_field(Value(Map{{"reward", -proto::kMaxMagnitude}}), "reward") == -1e6f);
  CHECK(code_of([] { proto::signal_field(Value(Map{{"reward", 1e300}}), "reward"); }) == "bad_field");
  CHECK(code_of([] { proto::signal_field(Value(Map{{"reward", NAN}}), "reward"); }) == "bad_field");
  CHECK(code_of([] { proto::signal_field(Value(Map{{"reward", "1"}}), "reward"); }) == "bad_field");
  CHECK(code_of([] { proto::signal_field(Value(Map{}), "reward"); }) == "bad_field");
  // Finite float32 values that would overflow the learning core's squared errors.
  const std::int64_t huge = std::numeric_limits<std::int64_t>::max();
  CHECK(code_of([&] { proto::signal_field(Value(Map{{"reward", huge}}), "reward"); }) == "bad_field");
  CHECK(code_of([] { proto::float_array(Value(Array{0.0, 2e6}), "obs"); }) == "bad_field");
  CHECK(code_of([] { proto::float_array(proto::float32_bin({0.0f, -3e7f}), "obs"); }) == "bad_field");
  try {
    proto::float_array(Value(Array{0.0, 2.5e6}), "obs");
    FAIL("2.5e6 was accepted");
  } catch (const proto::ProtocolError& e) {
    CHECK(std::string(e.what()).rfind("obs[1] = 2.5e+06 is outside ±1e+06", 0) == 0);
  }
}

TEST_CASE("observations are one row or a batch, within the batch limit", "[proto]") {
  const auto one = proto::observations(Value(Array{1, 2}), "obs", 2, 8);
  CHECK_FALSE(one.batch);
  CHECK(one.rows == 1);
  const auto rows = proto::observations(Value(Array{Value(Array{1, 2}), Value(proto::float32_bin({3, 4}))}), "obs", 2, 8);
  CHECK(rows.batch);
  CHECK(rows.values == std::vector<double>{1, 2, 3, 4});
  const auto packed = proto::observations(Value(proto::float32_bin({1, 2, 3, 4, 5, 6})), "obs", 2, 8);
  CHECK(packed.rows == 3);
  CHECK(code_of([] { proto::observations(Value(proto::float32_bin({1, 2, 3})), "obs", 2, 8); }) == "bad_field");
  CHECK(code_of([] { proto::observations(Value(Array(9, Value(Array{1, 2}))), "obs", 2, 8); }) == "limit");
  CHECK(code_of([] { proto::observations(Value(Array{Value(Array{1, 2}), Value(Array{1})}), "obs", 2, 8); }) == "bad_field");
}

TEST_CASE("raw signals keep double precision and take a larger bound only where asked", "[proto]") {
  // 1e7 W plus a third of a watt: float32 would round it to the watt.
  const Value raw(Array{1e7 + 1.0 / 3, -2.5e9});
  CHECK(code_of([&] { proto::signal_array(raw, "obs", 2); }) == "bad_field");  // the core's ±1e6
  CHECK(proto::signal_array(raw, "obs", 2, 1e30) == std::vector<double>{1e7 + 1.0 / 3, -2.5e9});
  CHECK(proto::observations(raw, "obs", 2, 8, 1e30).values[0] == 1e7 + 1.0 / 3);
  CHECK(code_of([] { proto::signal_array(Value(Array{1e31}), "obs", 1, 1e30); }) == "bad_field");
  CHECK(code_of([] { proto::signal_array(Value(Array{NAN}), "obs", 1, 1e30); }) == "bad_field");
  CHECK(proto::signal_field(Value(Map{{"reward", -3e8}}), "reward", 1e30) == -3e8);
}

TEST_CASE("action spaces are {n}, {low, high}, or all three (hybrid)", "[proto]") {
  CHECK(proto::action_spec(Value(Map{{"n", 3}}), 8).n == 3);
  const auto box = proto::action_spec(Value(Map{{"low", Array{-1.0, 0}}, {"high", Array{1.0, 5}}}), 8);
  CHECK(box.high == std::vector<float>{1.0f, 5.0f});
  CHECK(code_of([] { proto::action_spec(Value(Map{{"n", 1}}), 8); }) == "bad_field");
  CHECK(code_of([] { proto::action_spec(Value(Map{{"low", Array{1.0}}, {"high", Array{-1.0}}}), 8); }) == "bad_field");
  CHECK(code_of([] { proto::action_spec(Value(Map{{"low", Array{1.0}}}), 8); }) == "bad_field");
  const auto hybrid = proto::action_spec(Value(Map{{"n", 5}, {"low", Array{1.0}}, {"high", Array{2.0}}}), 8);
  CHECK(hybrid.n == 5);
  CHECK(hybrid.low == std::vector<float>{1.0f});
  CHECK(code_of([] { proto::action_spec(Value(Map{{"n", 2}, {"low", Array{1.0}}}), 8); }) == "bad_field");
  CHECK(code_of([] { proto::action_spec(Value(Map{{"n", 1}, {"low", Array{1.0}}, {"high", Array{2.0}}}), 8); }) == "bad_field");
  CHECK(code_of([] { proto::action_spec(Value(Map{{"low", Array(9, Value(0.0))}, {"high", Array(9, Value(1.0))}}), 8); }) == "bad_field");
  CHECK(code_of([] { proto::action_spec(Value(3), 8); }) == "bad_field");
}

TEST_CASE("config maps hold booleans, numbers, strings and number lists", "[proto]") {
  const auto config = proto::config_map(Value(Map{{"lr", 0.001}, {"hidden", Array{64, 64}}, {"loss", "mse"}, {"double_dqn", true}}));
  CHECK(std::get<double>(config.at("lr")) == 0.001);
  CHECK(std::get<std::vector<double>>(config.at("hidden")) == std::vector<double>{64, 64});
  CHECK(code_of([] { proto::config_map(Value(Map{{"x", Map{}}})); }) == "bad_field");
  CHECK(code_of([] { proto::config_map(Value(Array{})); }) == "bad_field");
}

TEST_CASE("UTF-8 is checked byte by byte and strings are cut between characters", "[proto][utf8]") {
  CHECK_FALSE(proto::invalid_utf8_at("plain ascii").has_value());
  CHECK_FALSE(proto::invalid_utf8_at("\xc3\xa9t\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80").has_value());  // été € 😀
  CHECK(proto::invalid_utf8_at("ab\xff") == 2u);
  CHECK(proto::invalid_utf8_at("\xc0\x80") == 0u);          // overlong NUL
  CHECK(proto::invalid_utf8_at("\xe0\x80\xaf") == 0u);      // overlong '/'
  CHECK(proto::invalid_utf8_at("\xed\xa0\x80") == 0u);      // a UTF-16 surrogate
  CHECK(proto::invalid_utf8_at("\xf4\x90\x80\x80") == 0u);  // past U+10FFFF
  CHECK(proto::invalid_utf8_at("x\xe2\x82") == 1u);         // truncated
  CHECK(proto::invalid_utf8_at("\x80") == 0u);              // a lone continuation byte

  CHECK(proto::clip("short", 10) == "short");
  CHECK(proto::clip("\xc3\xa9\xc3\xa9\xc3\xa9", 3) == "\xc3\xa9...");  // not half of the second é
  CHECK(proto::clip("abcdef", 3) == "abc...");

  // The decoder refuses a string value or key that is not UTF-8, naming where it is.
  const std::string bad_value = proto::encode(Value(Map{{"op", "create"}, {"name", std::string("\xff")}}));
  CHECK_THROWS_WITH(proto::decode(bad_value, 1 << 20), Catch::Matchers::Contains("name is not valid UTF-8"));
  const std::string nested =
      proto::encode(Value(Map{{"config", Map{{"noise", Array{Value(std::string("ok")), Value(std::string("\xfe"))}}}}}));
  CHECK_THROWS_WITH(proto::decode(nested, 1 << 20), Catch::Matchers::Contains("config.noise[1] is not valid UTF-8"));
}
