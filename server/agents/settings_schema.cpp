#include "agents/settings_schema.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "agents/signal_bounds.h"

namespace tcrl::agents {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A number from a typed value or from its text; rejects trailing characters.
double to_number(const std::string& name, const SettingValue& value) {
  if (const double* d = std::get_if<double>(&value)) return *d;
  if (const std::string* s = std::get_if<std::string>(&value)) {
    try {
      std::size_t used = 0;
      const double d = std::stod(*s, &used);
      if (used == s->size()) return d;
    } catch (const std::exception&) {
    }
  }
  fail_setting(name, value, "is not a number");
}

std::string range_text(double lo, double hi, bool lo_open) {
  return std::string(lo_open ? "(" : "[") + number_text(lo) + ", " +
         (hi == kInf ? std::string("inf)") : number_text(hi) + "]");
}

}  // namespace

void fail_setting(const std::string& name, const SettingValue& value, const std::string& what) {
  throw ConfigError(name, name + " = " + to_text(value) + " " + what);
}

ConfigField int_field(std::string name, int& field, int lo, int hi, std::string help) {
  const std::string range = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return {name, help + "; " + range,
          [&field, lo, hi, range](const std::string& name, const SettingValue& v) {
            const double d = to_number(name, v);
            if (d != std::floor(d) || d < lo || d > hi) fail_setting(name, v, "is out of range: expected " + range);
            field = static_cast<int>(d);
          },
          [&field, lo, hi, range](const std::string& name) -> std::optional<std::string> {
            if (field < lo || field > hi) {
              return name + " = " + std::to_string(field) + " is out of range: expected " + range;
            }
            return std::nullopt;
          },
          [&field] { return std::to_string(field); }};
}

ConfigField float_field(std::string name, float& field, double lo, double hi, bool lo_open,
                        std::string help) {
  const std::string range = "a number in " + range_text(lo, hi, lo_open);
  auto in_range = [lo, hi, lo_open](double d) {
    return std::isfinite(d) && (lo_open ? d > lo : d >= lo) && d <= hi;
  };
  return {name, help + "; " + range,
          [&field, in_range, range](const std::string& name, const SettingValue& v) {
            const double d = to_number(name, v);
            if (!in_range(d)) fail_setting(name, v, "is out of range: expected " + range);
            field = static_cast<float>(d);
          },
          [&field, in_range, range](const std::string& name) -> std::optional<std::string> {
            if (!in_range(field)) {
              return name + " = " + number_text(field) + " is out of range: expected " + range;
            }
            return std::nullopt;
          },
          [&field] { return number_text(field); }};
}

// "none", or a number in [0, hi].
ConfigField optional_float_field(std::string name, std::optional<float>& field, std::string help, double hi) {
  const std::string range = "\"none\" or a number in " + range_text(0, hi, false);
  return {name, help + "; " + range,
          [&field, hi, range](const std::string& name, const SettingValue& v) {
            if (const std::string* s = std::get_if<std::string>(&v); s && *s == "none") {
              field.reset();
              return;
            }
            const double d = to_number(name, v);
            if (!std::isfinite(d) || d < 0 || d > hi) fail_setting(name, v, "is out of range: expected " + range);
            field = static_cast<float>(d);
          },
          [&field, hi, range](const std::string& name) -> std::optional<std::string> {
            if (field && (!std::isfinite(*field) || *field < 0 || *field > hi)) {
              return name + " = " + number_text(*field) + " is out of range: expected " + range;
            }
            return std::nullopt;
          },
          [&field] { return field ? number_text(*field) : std::string("none"); }};
}

ConfigField bool_field(std::string name, bool& field, std::string help) {
  return {name, help + "; true or false",
          [&field](const std::string& name, const SettingValue& v) {
            if (const bool* b = std::get_if<bool>(&v)) {
              field = *b;
            } else if (const std::string* s = std::get_if<std::string>(&v);
                       s && (*s == "true" || *s == "false")) {
              field = *s == "true";
            } else {
              fail_setting(name, v, "is not a boolean: expected true or false");
            }
          },
          [](const std::string&) { return std::optional<std::string>(); },
          [&field] { return std::string(field ? "true" : "false"); }};
}

constexpr int kMaxWidth = 4096;
constexpr int kMaxLayers = 8;

ConfigField widths_field(std::string name, std::vector<int>& field, std::string help) {
  const std::string range = "1 to " + std::to_string(kMaxLayers) + " widths, each in [1, " +
                            std::to_string(kMaxWidth) + "], as \"64,64\" or a list";
  auto bad = [](const std::vector<int>& widths) {
    if (widths.empty() || widths.size() > kMaxLayers) return true;
    for (int w : widths) {
      if (w < 1 || w > kMaxWidth) return true;
    }
    return false;
  };
  auto show = [&field] {
    std::vector<std::string> texts;
    for (int w : field) texts.push_back(std::to_string(w));
    return join(texts, ",");
  };
  return {name, help + "; " + range,
          [&field, bad, range](const std::string& name, const SettingValue& v) {
            std::vector<int> widths;
            for (double d : to_numbers(name, v)) {
              if (d != std::floor(d) || d < 1 || d > kMaxWidth) fail_setting(name, v, "is out of range: expected " + range);
              widths.push_back(static_cast<int>(d));
            }
            if (bad(widths)) fail_setting(name, v, "is out of range: expected " + range);
            field = widths;
          },
          [&field, bad, range, show](const std::string& name) -> std::optional<std::string> {
            if (bad(field)) return name + " = " + show() + " is out of range: expected " + range;
            return std::nullopt;
          },
          show};
}

// Raw signal bounds: scaled sessions take plant values far beyond what the float32 core
// could, up to kMaxRawSignal, and compute in double.

ConfigField numbers_field(std::string name, std::vector<double>& field, std::string help) {
  const std::string range = "a list of finite numbers within ±1e30, as \"0,1e5\" or a list; empty = unset";
  auto bad = [](const std::vector<double>& values) {
    for (double d : values) {
      if (!std::isfinite(d) || std::abs(d) > kMaxRawSignal) return true;
    }
    return values.size() > 65536;
  };
  auto show = [&field] {
    std::vector<std::string> texts;
    for (double d : field) texts.push_back(number_text(d));
    return join(texts, ",");
  };
  return {name, help + "; " + range,
          [&field, bad, range](const std::string& name, const SettingValue& v) {
            const std::vector<double> numbers = to_numbers(name, v);
            if (bad(numbers)) fail_setting(name, v, "is out of range: expected " + range);
            field = numbers;
          },
          [&field, bad, range, show](const std::string& name) -> std::optional<std::string> {
            if (bad(field)) return name + " = " + show() + " is out of range: expected " + range;
            return std::nullopt;
          },
          show};
}

// A list of numbers from a typed list, one number, or text such as "64,64".
std::vector<double> to_numbers(const std::string& name, const SettingValue& value) {
  if (const auto* list = std::get_if<std::vector<double>>(&value)) return *list;
  if (const double* d = std::get_if<double>(&value)) return {*d};
  std::vector<double> numbers;
  if (const std::string* s = std::get_if<std::string>(&value)) {
    std::stringstream in(*s);
    for (std::string part; std::getline(in, part, ',');) numbers.push_back(to_number(name, SettingValue(part)));
    return numbers;
  }
  fail_setting(name, value, "is not a list of numbers");
}

}  // namespace tcrl::agents
