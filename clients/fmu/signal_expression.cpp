#include "clients/fmu/signal_expression.h"

#include <cmath>
#include <stdexcept>

#include <muParser.h>

#include "agents/settings.h"

namespace tcrl::fmu {
namespace {

// Letters, digits, '_' and '.': Modelica's dotted component names read as one name.
constexpr const char* kNameChars = "0123456789_.abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ";

}  // namespace

SignalExpression::SignalExpression(const std::string& text, const std::string& what, const ModelDescription& description)
    : text_(text), what_(what), parser_(std::make_unique<mu::Parser>()) {
  try {
    parser_->DefineNameChars(kNameChars);
    parser_->SetExpr(text);
    const mu::varmap_type used = parser_->GetUsedVar();  // also checks the syntax
    slots_ = std::make_unique<double[]>(used.size());
    std::size_t slot = 0;
    for (const auto& [name, ignored] : used) {
      const ScalarVariable* variable = description.find(name);
      if (variable == nullptr) {
        throw std::invalid_argument(what_ + ": \"" + text + "\" uses " + name + ", which the FMU does not have (near: " +
                                    agents::join(description.near_names(name), ", ") + ")");
      }
      if (!variable->numeric()) {
        throw std::invalid_argument(what_ + ": \"" + text + "\" uses " + name + ", a String; a formula takes numbers");
      }
      variables_.push_back(variable);
      parser_->DefineVar(name, &slots_[slot++]);
    }
    parser_->Eval();  // the last syntax checks need a pass with every name defined
  } catch (const mu::Parser::exception_type& e) {
    throw std::invalid_argument(what_ + ": \"" + text + "\" does not parse: " + e.GetMsg() + " (at character " +
                                std::to_string(e.GetPos() + 1) + ")");
  }
}

SignalExpression::~SignalExpression() = default;
SignalExpression::SignalExpression(SignalExpression&&) noexcept = default;
SignalExpression& SignalExpression::operator=(SignalExpression&&) noexcept = default;

double SignalExpression::evaluate(const std::vector<double>& values) {
  for (std::size_t i = 0; i < variables_.size(); ++i) slots_[i] = values[i];
  double value = 0;
  try {
    value = parser_->Eval();
  } catch (const mu::Parser::exception_type& e) {
    throw std::runtime_error(what_ + ": \"" + text_ + "\" failed: " + e.GetMsg());
  }
  if (!std::isfinite(value)) {
    std::string names;
    for (std::size_t i = 0; i < variables_.size(); ++i) {
      names += (i ? ", " : "") + variables_[i]->name + " = " + std::to_string(values[i]);
    }
    throw std::runtime_error(what_ + ": \"" + text_ + "\" is " + std::to_string(value) + " with " + names);
  }
  return value;
}

}  // namespace tcrl::fmu
