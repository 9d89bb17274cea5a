// libFuzzer target: any bytes as an FMU's modelDescription.xml and a map file, split at the
// first "\n%%MAP%%\n" (the seed is envs/fmu's pair). Parsing must either refuse the input
// with an exception or give a description, a map checked against it and formulas that
// evaluate, without crashing, reading out of bounds or leaking.
#include <cstdint>
#include <string>

#include "clients/fmu/fmu_map.h"
#include "clients/fmu/model_description.h"

using namespace tcrl::fmu;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  const std::string marker = "\n%%MAP%%\n";
  const auto split = bytes.find(marker);
  const std::string xml = bytes.substr(0, split);
  const std::string map_text = split == std::string::npos ? "" : bytes.substr(split + marker.size());
  try {
    const ModelDescription description = parse_model_description(xml, "fuzz.fmu");
    (void)description.near_names(map_text.substr(0, 64));
    FmuMap map = parse_fmu_map(map_text, "fuzz.toml", description);
    std::vector<double> values(map.reward.variables().size(), 1.0);
    try {
      (void)map.reward.evaluate(values);
    } catch (const std::runtime_error&) {  // a formula may be NaN or infinite at these values: refused
    }
  } catch (const std::runtime_error&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
