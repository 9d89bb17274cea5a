#include "agents/settings.h"

#include <sstream>

namespace tcrl::agents {

std::pair<std::string, SettingValue> parse_setting(const std::string& key_equals_value) {
  const auto eq = key_equals_value.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError(key_equals_value,
                      "setting '" + key_equals_value + "' is not of the form key=value");
  }
  return {key_equals_value.substr(0, eq), SettingValue(key_equals_value.substr(eq + 1))};
}

std::string to_text(const SettingValue& value) {
  struct Visitor {
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(double d) const {
      std::ostringstream out;
      out << d;
      return out.str();
    }
    std::string operator()(const std::string& s) const { return "\"" + s + "\""; }
    std::string operator()(const std::vector<double>& v) const {
      std::vector<std::string> parts;
      for (double d : v) parts.push_back((*this)(d));
      std::string text = "[";
      text += join(parts, ",");
      return text += "]";
    }
  };
  return std::visit(Visitor{}, value);
}

std::string join(const std::vector<std::string>& parts, const std::string& sep) {
  std::string text;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (i > 0) text += sep;
    text += parts[i];
  }
  return text;
}

}  // namespace tcrl::agents
