// Config settings as they arrive from flags, JSON files or the wire, before validation.
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace tcrl::agents {

// A flag's text ("1e-3", "64,64", "none"), or an already typed value.
using SettingValue = std::variant<bool, double, std::string, std::vector<double>>;
using Settings = std::map<std::string, SettingValue>;

// An invalid setting: names the field, the value that came and what is accepted.
class ConfigError : public std::invalid_argument {
 public:
  ConfigError(std::string field, const std::string& message)
      : std::invalid_argument(message), field_(std::move(field)) {}
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

// Parses "key=value" (as given to --set); throws ConfigError when there is no '='.
std::pair<std::string, SettingValue> parse_setting(const std::string& key_equals_value);

// A value as text, for messages and summaries.
std::string to_text(const SettingValue& value);

// The parts with sep between them.
std::string join(const std::vector<std::string>& parts, const std::string& sep);

}  // namespace tcrl::agents
