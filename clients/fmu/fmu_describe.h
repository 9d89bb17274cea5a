// tcrl-fmu --describe: an FMU's variables as a table (name, causality, variability, type,
// unit, start, description) and a starter map file (fmu_map.h) to edit: its outputs as
// the observation, its inputs as the action, ranges from the declared min and max where
// there are some (to be checked where there are none), and its default experiment. The
// table comes as TOML comments, so the whole of --describe's output is a map to edit.
#pragma once

#include <string>

#include "clients/fmu/model_description.h"

namespace tcrl::fmu {

std::string describe_variables(const ModelDescription& description);
std::string starter_map(const ModelDescription& description, const std::string& fmu_name);

}  // namespace tcrl::fmu
