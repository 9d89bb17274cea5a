// UTF-8 checks for strings that come from the network, and cutting strings for messages
// without splitting a character. msgpack's str type is UTF-8 by definition; the decoder
// refuses any that is not, so every string a handler sees, and every error message that
// quotes one, is valid UTF-8.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace tcrl::proto {

// The offset of the first byte that is not part of a well-formed UTF-8 sequence
// (overlong forms, surrogates and code points past U+10FFFF included), or none.
std::optional<std::size_t> invalid_utf8_at(std::string_view s);

// s itself when it has at most max_bytes bytes; otherwise its longest prefix of whole
// characters that fits, followed by "...". s must be valid UTF-8.
std::string clip(std::string_view s, std::size_t max_bytes);

}  // namespace tcrl::proto
