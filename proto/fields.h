// Reading request fields with validation. Every function throws ProtocolError with the
// code and a message naming the field, what was expected and what came.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "proto/value.h"

namespace tcrl::proto {

inline constexpr int kProtocolVersion = 1;

// The largest magnitude accepted for a learning signal (observations, rewards, actions,
// action bounds). The learning core computes in float32: squared errors and Adam's second
// moments of larger inputs overflow, and one such transition in the replay buffer would
// spoil every batch that samples it. Users scale their signals into this range.
inline constexpr double kMaxMagnitude = 1e6;

// What every request carries: the op and the id to echo (any scalar, absent allowed).
struct Envelope {
  std::string op;
  Value id;
};

// Checks that body is a map with v == 1 (bad_version otherwise; v may be absent) and a
// string op; returns them. An id found before the failure is kept in id_out for the reply.
Envelope parse_envelope(const Value& body, Value& id_out);

// The value of a required field; bad_field when absent.
const Value& required(const Value& body, const std::string& key);

std::string string_field(const Value& body, const std::string& key, std::size_t max_length = 256);
std::optional<std::string> optional_string(const Value& body, const std::string& key,
                                           std::size_t max_length = 256);
bool bool_field(const Value& body, const std::string& key, bool default_value);
// A finite number of magnitude at most max_magnitude (rewards).
double signal_field(const Value& body, const std::string& key, double max_magnitude = kMaxMagnitude);
// An integer in [lo, hi].
std::int64_t integer_field(const Value& body, const std::string& key, std::int64_t lo, std::int64_t hi);

// A float array given as msgpack numbers or as bin of little-endian float32; every value
// finite and of magnitude at most kMaxMagnitude; expected_size when given must match.
std::vector<float> float_array(const Value& v, const std::string& field,
                               std::optional<std::size_t> expected_size = std::nullopt);
// The same in double, with values up to max_magnitude: raw signals a session scales itself.
std::vector<double> signal_array(const Value& v, const std::string& field,
                                 std::optional<std::size_t> expected_size = std::nullopt,
                                 double max_magnitude = kMaxMagnitude);

// Observations: one (an array of obs_dim numbers, or bin of obs_dim floats) or a batch
// (an array of such observations, or bin of k * obs_dim floats with k > 1). Rows are
// stored one after another in values.
struct Observations {
  std::vector<double> values;
  std::size_t rows = 0;
  bool batch = false;
};
Observations observations(const Value& v, const std::string& field, std::size_t obs_dim,
                          std::size_t max_rows, double max_magnitude = kMaxMagnitude);

// {"n": N}, {"low": [...], "high": [...]}, or all three: a hybrid space (a discrete choice
// and a box).
struct ActionSpec {
  int n = 0;
  std::vector<float> low;
  std::vector<float> high;
};
ActionSpec action_spec(const Value& v, std::size_t max_dim);

// A config map: values are booleans, numbers, strings or lists of numbers. field names the
// map in messages ("config", or configure's "settings").
using ConfigValue = std::variant<bool, double, std::string, std::vector<double>>;
std::map<std::string, ConfigValue> config_map(const Value& v, const std::string& field = "config");

}  // namespace tcrl::proto
