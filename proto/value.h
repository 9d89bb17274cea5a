// A decoded msgpack value: the dynamic tree the codec reads requests into and writes
// replies from. Maps keep their key order; keys are strings.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace tcrl::proto {

struct Value;
using Array = std::vector<Value>;
using Map = std::vector<std::pair<std::string, Value>>;

// msgpack bin: raw bytes (float arrays travel as little-endian float32).
struct Bin {
  std::string bytes;
  bool operator==(const Bin&) const = default;
};

struct Value {
  std::variant<std::monostate, bool, std::int64_t, double, std::string, Bin, Array, Map> data;

  Value() = default;
  Value(std::nullptr_t) {}
  Value(bool b) : data(b) {}
  Value(int i) : data(std::int64_t{i}) {}
  Value(std::int64_t i) : data(i) {}
  Value(double d) : data(d) {}
  Value(const char* s) : data(std::string(s)) {}
  Value(std::string s) : data(std::move(s)) {}
  Value(Bin b) : data(std::move(b)) {}
  Value(Array a) : data(std::move(a)) {}
  Value(Map m) : data(std::move(m)) {}

  bool is_null() const { return std::holds_alternative<std::monostate>(data); }
  bool is_number() const {
    return std::holds_alternative<std::int64_t>(data) || std::holds_alternative<double>(data);
  }
  template <class T>
  const T* get_if() const { return std::get_if<T>(&data); }
  // The value under key in a map, or nullptr (also when this is not a map).
  const Value* find(const std::string& key) const;
  // A number as double; throws std::bad_variant_access when it is not a number.
  double number() const;

  bool operator==(const Value&) const = default;
};

// A float32 array as bin bytes (little-endian), the compact form of float arrays.
Bin float32_bin(std::span<const float> values);
inline Bin float32_bin(const std::vector<float>& values) { return float32_bin(std::span<const float>(values)); }
// Numbers as an array of msgpack floats.
Array number_array(std::span<const double> values);

// The name of a value's type, for error messages ("a string", "a map", ...).
std::string type_name(const Value& value);

}  // namespace tcrl::proto
