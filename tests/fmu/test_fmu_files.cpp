#include "fmu_files.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

#include <zip.h>

namespace tcrl::fmu::testing {

namespace fs = std::filesystem;

ScratchDir::ScratchDir() {
  std::string pattern = (fs::temp_directory_path() / "tcrl-fmu-test-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
  path_ = pattern;
}

ScratchDir::~ScratchDir() {
  std::error_code ignored;
  fs::remove_all(path_, ignored);
}

void write_zip(const fs::path& path, const std::vector<Entry>& entries) {
  int error = 0;
  zip_t* archive = zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &error);
  if (archive == nullptr) throw std::runtime_error("cannot create " + path.string());
  for (const Entry& entry : entries) {
    zip_source_t* source = zip_source_buffer(archive, entry.content.data(), entry.content.size(), 0);
    if (source == nullptr || zip_file_add(archive, entry.name.c_str(), source, ZIP_FL_OVERWRITE) < 0) {
      zip_source_free(source);
      zip_discard(archive);
      throw std::runtime_error("cannot add " + entry.name + " to " + path.string());
    }
  }
  if (zip_close(archive) != 0) throw std::runtime_error("cannot write " + path.string());
}

std::string file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

std::string faulty_model_description(const FaultyDescription& d) {
  const std::string state = d.can_get_and_set_state ? " canGetAndSetFMUstate=\"true\"" : "";
  const std::string interface = d.co_simulation
                                    ? "<CoSimulation modelIdentifier=\"" + d.model_identifier + "\"" + state + "/>"
                                    : "<ModelExchange modelIdentifier=\"" + d.model_identifier + "\"/>";
  return "<?xml version=\"1.0\"?>\n<fmiModelDescription fmiVersion=\"" + d.fmi_version +
         "\" modelName=\"faulty\" guid=\"{faulty}\">\n  " + interface +
         "\n  <DefaultExperiment startTime=\"0\" stopTime=\"10\" stepSize=\"1\"/>\n"
         "  <ModelVariables>\n"
         "    <ScalarVariable name=\"fault\" valueReference=\"1\" causality=\"parameter\" variability=\"fixed\"><Integer start=\"0\"/></ScalarVariable>\n"
         "    <ScalarVariable name=\"fault_step\" valueReference=\"2\" causality=\"parameter\" variability=\"fixed\"><Integer start=\"5\"/></ScalarVariable>\n"
         "    <ScalarVariable name=\"u\" valueReference=\"3\" causality=\"input\"><Real start=\"0\" min=\"-1\" max=\"1\"/></ScalarVariable>\n"
         "    <ScalarVariable name=\"y\" valueReference=\"4\" causality=\"output\"><Real unit=\"m\"/></ScalarVariable>\n"
         "    <ScalarVariable name=\"steps\" valueReference=\"5\" causality=\"output\" variability=\"discrete\"><Integer/></ScalarVariable>\n"
         "    <ScalarVariable name=\"inits\" valueReference=\"6\" causality=\"output\" variability=\"discrete\"><Integer/></ScalarVariable>\n"
         "  </ModelVariables>\n</fmiModelDescription>\n";
}

fs::path faulty_fmu(const fs::path& dir, const std::string& so, const FaultyDescription& d, const std::string& platform) {
  const fs::path path = dir / (fs::path(so).stem().string() + "-" + platform + ".fmu");
  write_zip(path, {{"modelDescription.xml", faulty_model_description(d)},
                   {"binaries/" + platform + "/" + d.model_identifier + ".so", file_bytes(so)}});
  return path;
}

}  // namespace tcrl::fmu::testing
