#include "proto/fields.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>

#include "proto/error.h"
#include "proto/utf8.h"

namespace tcrl::proto {
namespace {

[[noreturn]] void bad_field(const std::string& message) { throw ProtocolError(code::kBadField, message); }

std::string describe(const Value& v) {
  if (const auto* s = v.get_if<std::string>()) return "the string \"" + clip(*s, 40) + "\"";
  if (const auto* i = v.get_if<std::int64_t>()) return std::to_string(*i);
  if (const auto* d = v.get_if<double>()) return std::to_string(*d);
  if (const auto* a = v.get_if<Array>()) return "an array of " + std::to_string(a->size());
  if (const auto* b = v.get_if<Bin>()) return "bin of " + std::to_string(b->bytes.size()) + " bytes";
  return type_name(v);
}

std::string short_number(double d) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", d);
  return text;
}

// A learning signal: finite and within ±max_magnitude.
double checked_signal(double d, const std::string& name, double max_magnitude) {
  if (!std::isfinite(d)) bad_field(name + " must be finite, got " + short_number(d));
  if (std::abs(d) > max_magnitude) {
    bad_field(name + " = " + short_number(d) + " is outside ±" + short_number(max_magnitude) +
              (max_magnitude <= kMaxMagnitude
                   ? ": the learning core computes in float32; create the session with obs_scaling running or "
                     "range (and reward_scale) to send raw plant values, or scale them into that range"
                   : ""));
  }
  return d;
}

// A learning signal given as a msgpack number.
double signal_value(const Value& v, const std::string& name, double max_magnitude) {
  if (!v.is_number()) bad_field(name + " must be a number, got " + describe(v));
  return checked_signal(v.number(), name, max_magnitude);
}

// The name of an array's field, and of its elements: "obs", "obs[3]", "obs[2][3]". Made
// only for an error message, so a valid request builds no strings.
struct FieldName {
  const std::string& base;
  std::optional<std::size_t> row;  // an element of a batch

  std::string text() const { return row ? base + "[" + std::to_string(*row) + "]" : base; }
  std::string element(std::size_t i) const { return text() + "[" + std::to_string(i) + "]"; }
};

bool valid_signal(double d, double max_magnitude) { return std::isfinite(d) && std::abs(d) <= max_magnitude; }

std::vector<double> doubles_from_bin(const Bin& bin, const FieldName& name, double max_magnitude) {
  if (bin.bytes.size() % sizeof(float) != 0) {
    bad_field(name.text() + " bin has " + std::to_string(bin.bytes.size()) +
              " bytes, expected a multiple of 4 (little-endian float32)");
  }
  std::vector<float> floats(bin.bytes.size() / sizeof(float));
  if (!floats.empty()) std::memcpy(floats.data(), bin.bytes.data(), bin.bytes.size());
  std::vector<double> values(floats.begin(), floats.end());
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!valid_signal(values[i], max_magnitude)) checked_signal(values[i], name.element(i), max_magnitude);
  }
  return values;
}

std::vector<double> signal_values(const Value& v, const FieldName& name, std::optional<std::size_t> expected_size,
                                  double max_magnitude) {
  std::vector<double> values;
  if (const auto* bin = v.get_if<Bin>()) {
    values = doubles_from_bin(*bin, name, max_magnitude);
  } else if (const auto* array = v.get_if<Array>()) {
    values.reserve(array->size());
    for (std::size_t i = 0; i < array->size(); ++i) {
      const Value& element = (*array)[i];
      if (element.is_number() && valid_signal(element.number(), max_magnitude)) {
        values.push_back(element.number());
      } else {
        values.push_back(signal_value(element, name.element(i), max_magnitude));  // throws
      }
    }
  } else {
    bad_field(name.text() + " must be an array of numbers or float32 bin, got " + describe(v));
  }
  if (expected_size && values.size() != *expected_size) {
    bad_field(name.text() + " has " + std::to_string(values.size()) + " values, expected " +
              std::to_string(*expected_size));
  }
  return values;
}

}  // namespace

Envelope parse_envelope(const Value& body, Value& id_out) {
  if (body.get_if<Map>() == nullptr) {
    throw ProtocolError(code::kBadMessage, "message body must be a msgpack map, got " + type_name(body));
  }
  if (const Value* id = body.find("id")) {
    if (id->get_if<Array>() || id->get_if<Map>() || id->get_if<Bin>()) {
      bad_field("id must be a number, string or nil, got " + type_name(*id));
    }
    if (const auto* s = id->get_if<std::string>(); s && s->size() > 256) bad_field("id is longer than 256 bytes");
    id_out = *id;
  }
  if (const Value* v = body.find("v")) {
    // PROTOCOL.md: any v other than the integer 1 (1.0 and "1" included) is bad_version.
    const auto* version = v->get_if<std::int64_t>();
    if (version == nullptr || *version != kProtocolVersion) {
      throw ProtocolError(code::kBadVersion, "protocol version " + describe(*v) +
                                                 " is not supported: this server speaks 1 (the integer)");
    }
  }
  const Value* op = body.find("op");
  if (op == nullptr) bad_field("op is missing");
  const auto* name = op->get_if<std::string>();
  if (name == nullptr) bad_field("op must be a string, got " + describe(*op));
  return {*name, id_out};
}

const Value& required(const Value& body, const std::string& key) {
  const Value* v = body.find(key);
  if (v == nullptr) bad_field(key + " is missing");
  return *v;
}

std::string string_field(const Value& body, const std::string& key, std::size_t max_length) {
  const Value& v = required(body, key);
  const auto* s = v.get_if<std::string>();
  if (s == nullptr) bad_field(key + " must be a string, got " + describe(v));
  if (s->empty() || s->size() > max_length) {
    bad_field(key + " must have 1 to " + std::to_string(max_length) + " bytes, got " + std::to_string(s->size()));
  }
  return *s;
}

std::optional<std::string> optional_string(const Value& body, const std::string& key, std::size_t max_length) {
  const Value* v = body.find(key);
  if (v == nullptr || v->is_null()) return std::nullopt;
  return string_field(body, key, max_length);
}

bool bool_field(const Value& body, const std::string& key, bool default_value) {
  const Value* v = body.find(key);
  if (v == nullptr || v->is_null()) return default_value;
  const auto* b = v->get_if<bool>();
  if (b == nullptr) bad_field(key + " must be true or false, got " + describe(*v));
  return *b;
}

double signal_field(const Value& body, const std::string& key, double max_magnitude) {
  return signal_value(required(body, key), key, max_magnitude);
}

std::int64_t integer_field(const Value& body, const std::string& key, std::int64_t lo, std::int64_t hi) {
  const Value& v = required(body, key);
  const auto* i = v.get_if<std::int64_t>();
  if (i == nullptr) bad_field(key + " must be an integer, got " + describe(v));
  if (*i < lo || *i > hi) {
    bad_field(key + " = " + std::to_string(*i) + " is out of range: expected " + std::to_string(lo) +
              " to " + std::to_string(hi));
  }
  return *i;
}

std::vector<float> float_array(const Value& v, const std::string& field,
                               std::optional<std::size_t> expected_size) {
  const std::vector<double> values = signal_array(v, field, expected_size);
  return std::vector<float>(values.begin(), values.end());
}

std::vector<double> signal_array(const Value& v, const std::string& field, std::optional<std::size_t> expected_size,
                                 double max_magnitude) {
  return signal_values(v, FieldName{field, std::nullopt}, expected_size, max_magnitude);
}

Observations observations(const Value& v, const std::string& field, std::size_t obs_dim,
                          std::size_t max_rows, double max_magnitude) {
  Observations out;
  const auto* array = v.get_if<Array>();
  const bool nested = array != nullptr && !array->empty() &&
                      ((*array)[0].get_if<Array>() != nullptr || (*array)[0].get_if<Bin>() != nullptr);
  if (nested) {
    if (array->size() > max_rows) {
      throw ProtocolError(code::kLimit, field + " batch has " + std::to_string(array->size()) +
                                            " rows, the limit is " + std::to_string(max_rows));
    }
    out.batch = true;
    out.rows = array->size();
    out.values.reserve(out.rows * obs_dim);
    for (std::size_t r = 0; r < array->size(); ++r) {
      const auto row = signal_values((*array)[r], FieldName{field, r}, obs_dim, max_magnitude);
      out.values.insert(out.values.end(), row.begin(), row.end());
    }
    return out;
  }
  out.values = signal_array(v, field, std::nullopt, max_magnitude);
  if (v.get_if<Bin>() != nullptr && out.values.size() > obs_dim && out.values.size() % obs_dim == 0) {
    out.rows = out.values.size() / obs_dim;
    if (out.rows > max_rows) {
      throw ProtocolError(code::kLimit, field + " batch has " + std::to_string(out.rows) +
                                            " rows, the limit is " + std::to_string(max_rows));
    }
    out.batch = true;
    return out;
  }
  if (out.values.size() != obs_dim) {
    bad_field(field + " has " + std::to_string(out.values.size()) + " values, expected " + std::to_string(obs_dim));
  }
  out.rows = 1;
  return out;
}

ActionSpec action_spec(const Value& v, std::size_t max_dim) {
  if (v.get_if<Map>() == nullptr) {
    bad_field("action must be a map {n}, {low, high} or both (hybrid), got " + describe(v));
  }
  ActionSpec spec;
  const Value* n = v.find("n");
  const Value* low = v.find("low");
  const Value* high = v.find("high");
  if (n != nullptr) spec.n = static_cast<int>(integer_field(v, "n", 2, 1'000'000));
  if (n != nullptr && low == nullptr && high == nullptr) return spec;
  if (low == nullptr || high == nullptr) bad_field("action needs n, both low and high, or all three (hybrid)");
  spec.low = float_array(*low, "action.low");
  spec.high = float_array(*high, "action.high", spec.low.size());
  if (spec.low.empty() || spec.low.size() > max_dim) {
    bad_field("action.low has " + std::to_string(spec.low.size()) + " values, expected 1 to " +
              std::to_string(max_dim));
  }
  for (std::size_t i = 0; i < spec.low.size(); ++i) {
    if (!(spec.low[i] < spec.high[i])) {
      bad_field("action bounds at index " + std::to_string(i) + " are [" + std::to_string(spec.low[i]) +
                ", " + std::to_string(spec.high[i]) + "]: expected low < high");
    }
  }
  return spec;
}

std::map<std::string, ConfigValue> config_map(const Value& v, const std::string& field) {
  std::map<std::string, ConfigValue> out;
  if (v.is_null()) return out;
  const auto* map = v.get_if<Map>();
  if (map == nullptr) bad_field(field + " must be a map, got " + describe(v));
  for (const auto& [key, value] : *map) {
    if (key.empty() || key.size() > 64) {
      bad_field(field + " keys must have 1 to 64 bytes, got \"" + clip(key, 64) + "\" (" + std::to_string(key.size()) +
                " bytes)");
    }
    if (const auto* b = value.get_if<bool>()) {
      out[key] = *b;
    } else if (value.is_number()) {
      out[key] = value.number();
    } else if (const auto* s = value.get_if<std::string>()) {
      if (s->size() > 256) bad_field(field + "." + key + " has " + std::to_string(s->size()) + " bytes, at most 256 allowed");
      out[key] = *s;
    } else if (const auto* a = value.get_if<Array>()) {
      std::vector<double> numbers;
      for (std::size_t i = 0; i < a->size(); ++i) {
        if (!(*a)[i].is_number()) bad_field(field + "." + key + "[" + std::to_string(i) + "] must be a number");
        numbers.push_back((*a)[i].number());
      }
      out[key] = numbers;
    } else {
      bad_field(field + "." + key + " must be a boolean, number, string or list of numbers, got " + describe(value));
    }
  }
  return out;
}

}  // namespace tcrl::proto
