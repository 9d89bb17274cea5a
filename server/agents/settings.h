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

// The names of known closest to name, for "did you mean": those within a few edits (or
// containing it, or contained in it), nearest first, at most max of them.
std::vector<std::string> near_names(const std::string& name, const std::vector<std::string>& known,
                                    std::size_t max = 3);
// " (did you mean a or b?)", or "" when no known name is near.
std::string did_you_mean(const std::string& name, const std::vector<std::string>& known);

}  // namespace tcrl::agents
