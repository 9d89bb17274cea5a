// tcrl-server's log line formats: text for people, or one JSON object per line for log
// shippers ({"time", "level", "logger", "message"}, the message escaped as JSON requires).
#pragma once

#include <string>

namespace tcrl::service {

// Sets the default logger's format: "text" or "json". Throws std::invalid_argument otherwise.
void use_log_format(const std::string& format);

}  // namespace tcrl::service
