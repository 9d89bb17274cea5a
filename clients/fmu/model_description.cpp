#include "clients/fmu/model_description.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <map>
#include <stdexcept>

#include <pugixml.hpp>

namespace tcrl::fmu {
namespace {

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) == std::tolower(static_cast<unsigned char>(b[j - 1]));
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (same ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::optional<double> number_attribute(const pugi::xml_node& node, const char* name, const std::string& where) {
  const pugi::xml_attribute attribute = node.attribute(name);
  if (!attribute) return std::nullopt;
  char* end = nullptr;
  const double value = std::strtod(attribute.value(), &end);
  if (end == attribute.value() || *end != '\0') {
    throw std::runtime_error(where + ": " + node.name() + " " + name + "=\"" + attribute.value() + "\" is not a number");
  }
  return value;
}

}  // namespace

const char* type_name(VariableType type) {
  switch (type) {
    case VariableType::real: return "Real";
    case VariableType::integer: return "Integer";
    case VariableType::boolean: return "Boolean";
    case VariableType::string: return "String";
    case VariableType::enumeration: return "Enumeration";
  }
  return "?";
}

const ScalarVariable* ModelDescription::find(const std::string& name) const {
  for (const auto& v : variables) {
    if (v.name == name) return &v;
  }
  return nullptr;
}

std::vector<std::string> ModelDescription::near_names(const std::string& name, std::size_t count) const {
  std::vector<std::pair<std::size_t, std::string>> ranked;
  for (const auto& v : variables) ranked.emplace_back(edit_distance(name, v.name), v.name);
  std::stable_sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::string> names;
  for (std::size_t i = 0; i < ranked.size() && i < count; ++i) names.push_back(ranked[i].second);
  return names;
}

ModelDescription parse_model_description(const std::string& xml, const std::string& where) {
  pugi::xml_document document;
  const pugi::xml_parse_result parsed = document.load_buffer(xml.data(), xml.size());
  if (!parsed) {
    throw std::runtime_error(where + ": modelDescription.xml is not well-formed XML (" + parsed.description() +
                             " at byte " + std::to_string(parsed.offset) + ")");
  }
  const pugi::xml_node root = document.child("fmiModelDescription");
  if (!root) throw std::runtime_error(where + ": modelDescription.xml has no fmiModelDescription element");
  const std::string version = root.attribute("fmiVersion").value();
  if (version.rfind("2.", 0) != 0) {
    const std::string which = version.rfind("1.", 0) == 0 ? "an FMI 1.0" : version.rfind("3.", 0) == 0 ? "an FMI 3.0"
                                                                                                         : "an FMI \"" + version + "\"";
    throw std::runtime_error(where + ": is " + which + " FMU; tcrl-fmu supports FMI 2.0 co-simulation FMUs only");
  }
  ModelDescription d;
  d.model_name = root.attribute("modelName").value();
  d.guid = root.attribute("guid").value();
  const pugi::xml_node cs = root.child("CoSimulation");
  if (!cs) {
    throw std::runtime_error(where + ": is a model-exchange-only FMU (no CoSimulation element); tcrl-fmu runs "
                             "FMI 2.0 co-simulation FMUs, which bring their own solver");
  }
  d.model_identifier = cs.attribute("modelIdentifier").value();
  if (d.model_identifier.empty()) throw std::runtime_error(where + ": CoSimulation has no modelIdentifier");
  // FMI 2.0: a short class name in C syntax. It names the binary to load, so a path (a "/",
  // a "\\", "..") would load a library from outside the archive.
  const auto c_name = [](const std::string& s) {
    if (s.size() > 200 || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
    return std::all_of(s.begin(), s.end(), [](char ch) { return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_'; });
  };
  if (!c_name(d.model_identifier)) {
    throw std::runtime_error(where + ": CoSimulation's modelIdentifier \"" + d.model_identifier.substr(0, 64) +
                             "\" is not a name in C syntax (letters, digits and _, as FMI 2.0 requires): it names the "
                             "binary to load, so it may hold no path");
  }
  d.can_get_and_set_state = cs.attribute("canGetAndSetFMUstate").as_bool(false);
  d.can_handle_variable_step = cs.attribute("canHandleVariableCommunicationStepSize").as_bool(false);
  if (const pugi::xml_node experiment = root.child("DefaultExperiment")) {
    d.start_time = number_attribute(experiment, "startTime", where);
    d.stop_time = number_attribute(experiment, "stopTime", where);
    d.step_size = number_attribute(experiment, "stepSize", where);
  }

  std::map<std::string, std::string> declared_units;  // SimpleType name -> unit
  for (const pugi::xml_node type : root.child("TypeDefinitions").children("SimpleType")) {
    for (const pugi::xml_node element : type.children()) {
      if (element.attribute("unit")) declared_units[type.attribute("name").value()] = element.attribute("unit").value();
    }
  }
  static const std::map<std::string, VariableType> kTypes = {{"Real", VariableType::real},
                                                             {"Integer", VariableType::integer},
                                                             {"Boolean", VariableType::boolean},
                                                             {"String", VariableType::string},
                                                             {"Enumeration", VariableType::enumeration}};
  for (const pugi::xml_node node : root.child("ModelVariables").children("ScalarVariable")) {
    ScalarVariable v;
    v.name = node.attribute("name").value();
    if (v.name.empty()) throw std::runtime_error(where + ": a ScalarVariable has no name");
    if (!node.attribute("valueReference")) {
      throw std::runtime_error(where + ": variable " + v.name + " has no valueReference");
    }
    v.value_reference = node.attribute("valueReference").as_uint();
    if (node.attribute("causality")) v.causality = node.attribute("causality").value();
    if (node.attribute("variability")) v.variability = node.attribute("variability").value();
    v.initial = node.attribute("initial").value();
    v.description = node.attribute("description").value();
    const pugi::xml_node element = node.first_child();
    const auto type = element ? kTypes.find(element.name()) : kTypes.end();
    if (type == kTypes.end()) {
      throw std::runtime_error(where + ": variable " + v.name + " has no Real, Integer, Boolean, String or Enumeration element");
    }
    v.type = type->second;
    if (element.attribute("start")) v.start = element.attribute("start").value();
    v.min = number_attribute(element, "min", where);
    v.max = number_attribute(element, "max", where);
    if (element.attribute("unit")) {
      v.unit = element.attribute("unit").value();
    } else if (element.attribute("declaredType")) {
      const auto unit = declared_units.find(element.attribute("declaredType").value());
      if (unit != declared_units.end()) v.unit = unit->second;
    }
    d.variables.push_back(std::move(v));
  }
  if (d.variables.empty()) throw std::runtime_error(where + ": modelDescription.xml declares no ScalarVariable");
  return d;
}

}  // namespace tcrl::fmu
