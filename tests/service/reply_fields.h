// Typed access to the fields of a decoded reply in tests: each REQUIREs that the field is
// there with the expected type, naming the field when it is not.
#pragma once

#include <catch2/catch.hpp>

#include "proto/value.h"

namespace tcrl::testing {

inline const proto::Value& at(const proto::Value& v, const std::string& key) {
  const proto::Value* found = v.find(key);
  INFO("field " << key);
  REQUIRE(found != nullptr);
  return *found;
}

template <typename T>
const T& typed(const proto::Value& v, const std::string& key) {
  const T* typed_value = at(v, key).get_if<T>();
  INFO("field " << key << " is " << proto::type_name(at(v, key)));
  REQUIRE(typed_value != nullptr);
  return *typed_value;
}

inline std::int64_t integer(const proto::Value& v, const std::string& key) { return typed<std::int64_t>(v, key); }
inline const std::string& text(const proto::Value& v, const std::string& key) { return typed<std::string>(v, key); }
inline const proto::Array& array(const proto::Value& v, const std::string& key) { return typed<proto::Array>(v, key); }
// An error reply's code and message.
inline const std::string& error_code(const proto::Value& reply) { return text(at(reply, "error"), "code"); }
inline const std::string& error_message(const proto::Value& reply) { return text(at(reply, "error"), "message"); }

}  // namespace tcrl::testing
