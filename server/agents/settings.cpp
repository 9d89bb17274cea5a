#include "agents/settings.h"

#include <algorithm>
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

namespace {

// Edits (insert, delete, replace, swap of neighbours) that turn a into b.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t replace = d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, replace});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[a.size()][b.size()];
}

}  // namespace

std::vector<std::string> near_names(const std::string& name, const std::vector<std::string>& known, std::size_t max) {
  const std::size_t allowed = std::max<std::size_t>(2, name.size() / 3);
  std::vector<std::pair<std::size_t, std::string>> near;
  for (const std::string& k : known) {
    const std::size_t distance = edit_distance(name, k);
    const bool part = name.size() >= 3 && (k.find(name) != std::string::npos || name.find(k) != std::string::npos);
    if (distance <= allowed || part) near.emplace_back(part ? std::min(distance, allowed) : distance, k);
  }
  std::stable_sort(near.begin(), near.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::string> names;
  for (std::size_t i = 0; i < near.size() && i < max; ++i) names.push_back(near[i].second);
  return names;
}

std::string did_you_mean(const std::string& name, const std::vector<std::string>& known) {
  std::vector<std::string> near = near_names(name, known);
  if (near.empty()) return "";
  const std::string last = near.back();
  near.pop_back();
  return " (did you mean " + (near.empty() ? last : join(near, ", ") + " or " + last) + "?)";
}

}  // namespace tcrl::agents
