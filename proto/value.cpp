#include "proto/value.h"

#include <bit>
#include <cstring>

namespace tcrl::proto {

static_assert(std::endian::native == std::endian::little, "float32 bin assumes a little-endian host");

const Value* Value::find(const std::string& key) const {
  const Map* map = get_if<Map>();
  if (map == nullptr) return nullptr;
  for (const auto& [k, v] : *map) {
    if (k == key) return &v;
  }
  return nullptr;
}

double Value::number() const {
  if (const auto* i = get_if<std::int64_t>()) return static_cast<double>(*i);
  return std::get<double>(data);
}

Bin float32_bin(std::span<const float> values) {
  Bin bin;
  bin.bytes.resize(values.size() * sizeof(float));
  if (!values.empty()) std::memcpy(bin.bytes.data(), values.data(), bin.bytes.size());
  return bin;
}

Array number_array(std::span<const double> values) {
  Array out;
  out.reserve(values.size());
  for (double v : values) out.emplace_back(v);
  return out;
}

std::string type_name(const Value& value) {
  switch (value.data.index()) {
    case 0: return "nil";
    case 1: return "a boolean";
    case 2: return "an integer";
    case 3: return "a float";
    case 4: return "a string";
    case 5: return "bin";
    case 6: return "an array";
    default: return "a map";
  }
}

}  // namespace tcrl::proto
