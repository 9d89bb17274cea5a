#include "proto/value_json.h"

#include <cstring>

namespace tcrl::proto {

nlohmann::json to_json(const Value& v) {
  if (v.is_null()) return nullptr;
  if (const auto* b = v.get_if<bool>()) return *b;
  if (const auto* i = v.get_if<std::int64_t>()) return *i;
  if (const auto* d = v.get_if<double>()) return *d;
  if (const auto* s = v.get_if<std::string>()) return *s;
  if (const auto* bin = v.get_if<Bin>()) {
    std::vector<float> floats(bin->bytes.size() / sizeof(float));
    if (!floats.empty()) std::memcpy(floats.data(), bin->bytes.data(), floats.size() * sizeof(float));
    return {{"$bin_f32", std::vector<double>(floats.begin(), floats.end())}};
  }
  if (const auto* a = v.get_if<Array>()) {
    nlohmann::json out = nlohmann::json::array();
    for (const Value& x : *a) out.push_back(to_json(x));
    return out;
  }
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [k, x] : *v.get_if<Map>()) out[k] = to_json(x);
  return out;
}

Value from_json(const nlohmann::json& json) {
  if (json.is_null()) return Value();
  if (json.is_boolean()) return Value(json.get<bool>());
  if (json.is_number_integer()) return Value(json.get<std::int64_t>());
  if (json.is_number()) return Value(json.get<double>());
  if (json.is_string()) return Value(json.get<std::string>());
  if (json.is_array()) {
    Array out;
    for (const auto& x : json) out.push_back(from_json(x));
    return Value(std::move(out));
  }
  Map out;
  for (const auto& [k, x] : json.items()) out.emplace_back(k, from_json(x));
  return Value(std::move(out));
}

}  // namespace tcrl::proto
