// A formula over an FMU's variables, by their names, such as a map's reward
// "-(P_el/1000*price*0.25) - 4*max(0, T_zone-24)" or its end condition "T_zone > 40",
// parsed and evaluated by muparser. The constructor names every variable the formula
// uses, so a caller reads only those each step; a formula that does not parse, or names
// a variable the FMU lacks (the near names are listed) or one that is not a number,
// throws std::invalid_argument.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "clients/fmu/model_description.h"

namespace mu {
class Parser;
}

namespace tcrl::fmu {

class SignalExpression {
 public:
  // what says where the formula comes from ("map.toml: reward"), for messages.
  SignalExpression(const std::string& text, const std::string& what, const ModelDescription& description);
  ~SignalExpression();
  SignalExpression(SignalExpression&&) noexcept;
  SignalExpression& operator=(SignalExpression&&) noexcept;

  const std::string& text() const { return text_; }
  // The variables the formula uses, in the order evaluate() takes their values.
  const std::vector<const ScalarVariable*>& variables() const { return variables_; }
  // The formula's value for these values of variables(); throws std::runtime_error when
  // it is not a finite number.
  double evaluate(const std::vector<double>& values);

 private:
  std::string text_, what_;
  std::vector<const ScalarVariable*> variables_;
  std::unique_ptr<double[]> slots_;  // muparser reads the variables from here
  std::unique_ptr<mu::Parser> parser_;
};

}  // namespace tcrl::fmu
