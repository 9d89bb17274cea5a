#include "proto/codec.h"

#include <bit>
#include <cstdio>
#include <limits>
#include <optional>
#include <string_view>
#include <unordered_set>

#include <msgpack.hpp>

#include "proto/error.h"
#include "proto/utf8.h"

namespace tcrl::proto {
namespace {

[[noreturn]] void bad(const std::string& what) { throw ProtocolError(code::kBadMessage, what); }

// Where a value sits in the message (a chain of map keys and array indices), spelled out
// only when an error names it.
struct Path {
  const Path* parent = nullptr;
  std::string_view key;
  std::optional<std::size_t> index;  // an array element

  std::string text() const {
    if (parent == nullptr) return "the message";
    const std::string up = parent->parent == nullptr ? "" : parent->text();
    if (index) return up + "[" + std::to_string(*index) + "]";
    return up.empty() ? std::string(key) : up + "." + std::string(key);
  }
};

// msgpack's str is UTF-8: a string that is not would break every client that decodes it.
void check_utf8(std::string_view s, const std::string& what) {
  if (const auto at = invalid_utf8_at(s)) {
    char byte[8];
    std::snprintf(byte, sizeof byte, "0x%02x", static_cast<unsigned char>(s[*at]));
    throw ProtocolError(code::kBadField, what + " is not valid UTF-8 (byte " + std::to_string(*at) + " is " + byte + ")");
  }
}

Value from_object(const msgpack::object& o, std::size_t depth, const Path& path) {
  if (depth > kMaxDepth) bad("message nests deeper than " + std::to_string(kMaxDepth) + " levels");
  switch (o.type) {
    case msgpack::type::NIL: return Value();
    case msgpack::type::BOOLEAN: return Value(o.via.boolean);
    case msgpack::type::POSITIVE_INTEGER:
      if (o.via.u64 > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
        bad("integer " + std::to_string(o.via.u64) + " is beyond int64");
      }
      return Value(static_cast<std::int64_t>(o.via.u64));
    case msgpack::type::NEGATIVE_INTEGER: return Value(o.via.i64);
    case msgpack::type::FLOAT32:
    case msgpack::type::FLOAT64: return Value(o.via.f64);
    case msgpack::type::STR: {
      std::string text(o.via.str.ptr, o.via.str.size);
      check_utf8(text, path.text());
      return Value(std::move(text));
    }
    case msgpack::type::BIN: return Value(Bin{std::string(o.via.bin.ptr, o.via.bin.size)});
    case msgpack::type::ARRAY: {
      Array array;
      array.reserve(o.via.array.size);
      for (std::uint32_t i = 0; i < o.via.array.size; ++i) {
        array.push_back(from_object(o.via.array.ptr[i], depth + 1, Path{&path, {}, i}));
      }
      return Value(std::move(array));
    }
    case msgpack::type::MAP: {
      Map map;
      map.reserve(o.via.map.size);
      std::unordered_set<std::string_view> keys;
      for (std::uint32_t i = 0; i < o.via.map.size; ++i) {
        const msgpack::object_kv& kv = o.via.map.ptr[i];
        if (kv.key.type != msgpack::type::STR) bad("map keys must be strings");
        const std::string_view key(kv.key.via.str.ptr, kv.key.via.str.size);
        check_utf8(key, "a map key in " + path.text());
        if (!keys.insert(key).second) bad("map key \"" + clip(key, 64) + "\" appears twice");
        map.emplace_back(std::string(key), from_object(kv.val, depth + 1, Path{&path, key, std::nullopt}));
      }
      return Value(std::move(map));
    }
    default: bad("msgpack ext types are not used by this protocol");
  }
}

void pack(msgpack::sbuffer& buffer, msgpack::packer<msgpack::sbuffer>& out, const Value& v) {
  struct Visitor {
    msgpack::sbuffer& buffer;
    msgpack::packer<msgpack::sbuffer>& out;
    void operator()(std::monostate) const { out.pack_nil(); }
    void operator()(bool b) const { b ? out.pack_true() : out.pack_false(); }
    void operator()(std::int64_t i) const { out.pack(i); }
    // Always float64: msgpack-c's pack_double would turn 1.0 into the integer 1.
    void operator()(double d) const {
      const auto bits = std::bit_cast<std::uint64_t>(d);
      char bytes[9];
      bytes[0] = static_cast<char>(0xcb);
      for (int i = 0; i < 8; ++i) bytes[1 + i] = static_cast<char>(bits >> (56 - 8 * i));
      buffer.write(bytes, sizeof bytes);
    }
    void operator()(const std::string& s) const { out.pack(s); }
    void operator()(const Bin& b) const {
      out.pack_bin(static_cast<std::uint32_t>(b.bytes.size()));
      out.pack_bin_body(b.bytes.data(), static_cast<std::uint32_t>(b.bytes.size()));
    }
    void operator()(const Array& a) const {
      out.pack_array(static_cast<std::uint32_t>(a.size()));
      for (const Value& x : a) pack(buffer, out, x);
    }
    void operator()(const Map& m) const {
      out.pack_map(static_cast<std::uint32_t>(m.size()));
      for (const auto& [k, x] : m) {
        out.pack(k);
        pack(buffer, out, x);
      }
    }
  };
  std::visit(Visitor{buffer, out}, v.data);
}

}  // namespace

Value decode(std::string_view bytes, std::size_t max_bytes) {
  if (bytes.size() > max_bytes) {
    throw ProtocolError(code::kLimit, "message has " + std::to_string(bytes.size()) +
                                          " bytes, the limit is " + std::to_string(max_bytes));
  }
  if (bytes.empty()) bad("message body is empty");
  const std::size_t n = bytes.size();
  const msgpack::unpack_limit limit(n, n, n, n, n, kMaxDepth + 1);
  std::size_t offset = 0;
  msgpack::object_handle handle;
  try {
    handle = msgpack::unpack(bytes.data(), bytes.size(), offset, nullptr, nullptr, limit);
  } catch (const msgpack::insufficient_bytes&) {
    bad("message body is truncated msgpack");
  } catch (const msgpack::depth_size_overflow&) {
    bad("message nests deeper than " + std::to_string(kMaxDepth) + " levels");
  } catch (const std::exception& e) {
    bad(std::string("message body is not valid msgpack: ") + e.what());
  }
  if (offset != bytes.size()) {
    bad("message body has " + std::to_string(bytes.size() - offset) + " bytes after its msgpack value");
  }
  return from_object(handle.get(), 0, Path{});
}

std::string encode(const Value& value) {
  msgpack::sbuffer buffer;
  msgpack::packer<msgpack::sbuffer> packer(buffer);
  pack(buffer, packer, value);
  return std::string(buffer.data(), buffer.size());
}

}  // namespace tcrl::proto
