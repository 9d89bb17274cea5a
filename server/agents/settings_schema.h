// The kinds of setting a config is built from, and what a field of a config table is: its
// name and help, how its value is parsed, checked and shown, and whether a live session may
// change it. Generic: nothing here knows an algorithm (the tables are
// agents/config_fields.cpp's).
#pragma once

#include <charconv>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "agents/settings.h"

namespace tcrl::agents {

// What a live session's configure may change: the kind decides what the change restarts
// (agents/live_settings.h). planning: how a planning agent searches, from its next plan on.
enum class LiveSetting { learning_rate, update_ratio, exploration, planning };

// Why a setting that is not live is fixed, unless its row says otherwise.
inline const std::string kFixedByLearningRule =
    "it is part of the learning rule (the targets, the loss or the target update) the session was created with; "
    "create a session to try another value";

struct ConfigField {
  std::string name;
  std::string help;  // meaning, units and accepted range
  // Parses and stores; throws ConfigError naming the field as `name` (the name it has in
  // its table: a hybrid head's fields carry the head's prefix).
  std::function<void(const std::string& name, const SettingValue&)> assign;
  // What is wrong with the value, if anything, naming the field as `name`.
  std::function<std::optional<std::string>(const std::string& name)> check;
  std::function<std::string()> show;  // the current value as text
  // Whether configure may change it on a live session, and if not, why.
  std::optional<LiveSetting> live = std::nullopt;
  std::string fixed_because = kFixedByLearningRule;

  ConfigField&& changes_live(LiveSetting kind) && {
    live = kind;
    return std::move(*this);
  }
  ConfigField&& fixed_by(std::string reason) && {
    fixed_because = std::move(reason);
    return std::move(*this);
  }
};

// The shortest text that reads back as exactly v, so a checkpoint's effective config
// rebuilds the same agent.
template <class T>
std::string number_text(T v) {
  char text[64];
  const auto end = std::to_chars(text, text + sizeof text, v).ptr;
  return std::string(text, end);
}

// Throws ConfigError: "name = value what".
[[noreturn]] void fail_setting(const std::string& name, const SettingValue& value, const std::string& what);

// A list of numbers from a typed list, one number, or text such as "64,64"; throws
// ConfigError naming the setting when it is none of these.
std::vector<double> to_numbers(const std::string& name, const SettingValue& value);

// The field kinds. Each stores into the referenced member, which must outlive the field.
ConfigField int_field(std::string name, int& field, int lo, int hi, std::string help);
// A number in [lo, hi], or (lo, hi] when lo_open.
ConfigField float_field(std::string name, float& field, double lo, double hi, bool lo_open, std::string help);
// "none", or a number in [0, hi].
ConfigField optional_float_field(std::string name, std::optional<float>& field, std::string help,
                                 double hi = std::numeric_limits<double>::infinity());
ConfigField bool_field(std::string name, bool& field, std::string help);
// Hidden layer widths: 1 to 8 of them, each in [1, 4096].
ConfigField widths_field(std::string name, std::vector<int>& field, std::string help);
// Finite numbers within ±1e30 (raw signal bounds); empty = unset.
ConfigField numbers_field(std::string name, std::vector<double>& field, std::string help);

// One of the named values of an enum.
template <class E>
ConfigField enum_field(std::string name, E& field, std::vector<std::pair<std::string, E>> names,
                       std::string help) {
  std::vector<std::string> texts;
  for (const auto& [text, e] : names) texts.push_back(text);
  const std::string choices = join(texts, ", ");
  return {name, help + "; one of " + choices,
          [&field, names, choices](const std::string& name, const SettingValue& v) {
            if (const std::string* s = std::get_if<std::string>(&v)) {
              for (const auto& [text, e] : names) {
                if (*s == text) {
                  field = e;
                  return;
                }
              }
            }
            fail_setting(name, v, "is not one of " + choices);
          },
          [](const std::string&) { return std::optional<std::string>(); },
          [&field, names] {
            for (const auto& [text, e] : names) {
              if (e == field) return text;
            }
            return std::string("?");
          }};
}

}  // namespace tcrl::agents
