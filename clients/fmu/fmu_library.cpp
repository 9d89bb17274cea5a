#include "clients/fmu/fmu_library.h"

#include <dlfcn.h>

#include <stdexcept>
#include <string_view>

namespace tcrl::fmu {
namespace {

namespace fs = std::filesystem;

std::string platforms_in(const fs::path& binaries) {
  std::string names;
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(binaries, error)) {
    if (!entry.is_directory()) continue;
    names += (names.empty() ? "" : ", ") + entry.path().filename().string();
  }
  return names.empty() ? "none" : names;
}

}  // namespace

FmuLibrary::FmuLibrary(const fs::path& dir, const std::string& model_identifier, const std::string& where) {
  const fs::path binary = dir / "binaries" / "linux64" / (model_identifier + ".so");
  if (!fs::exists(binary)) {
    throw std::runtime_error(where + ": has no binary for linux64 (binaries/linux64/" + model_identifier +
                             ".so); the platforms it has: " + platforms_in(dir / "binaries"));
  }
  handle_ = ::dlopen(binary.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle_ == nullptr) {
    const char* error = ::dlerror();
    throw std::runtime_error(where + ": cannot load binaries/linux64/" + model_identifier + ".so: " +
                             (error ? error : "dlopen failed"));
  }
  auto bind = [&](auto& function, const char* symbol, bool required) {
    void* address = ::dlsym(handle_, symbol);
    if (address == nullptr && required) {
      ::dlclose(handle_);
      handle_ = nullptr;
      throw std::runtime_error(where + ": binaries/linux64/" + model_identifier + ".so does not export " + symbol +
                               ", which every FMI 2.0 co-simulation FMU must");
    }
    function = reinterpret_cast<std::remove_reference_t<decltype(function)>>(address);
  };
  Fmi2Functions& f = functions_;
  bind(f.get_version, "fmi2GetVersion", true);
  bind(f.instantiate, "fmi2Instantiate", true);
  bind(f.free_instance, "fmi2FreeInstance", true);
  bind(f.setup_experiment, "fmi2SetupExperiment", true);
  bind(f.enter_initialization_mode, "fmi2EnterInitializationMode", true);
  bind(f.exit_initialization_mode, "fmi2ExitInitializationMode", true);
  bind(f.terminate, "fmi2Terminate", true);
  bind(f.reset, "fmi2Reset", true);
  bind(f.get_real, "fmi2GetReal", true);
  bind(f.get_integer, "fmi2GetInteger", true);
  bind(f.get_boolean, "fmi2GetBoolean", true);
  bind(f.set_real, "fmi2SetReal", true);
  bind(f.set_integer, "fmi2SetInteger", true);
  bind(f.set_boolean, "fmi2SetBoolean", true);
  bind(f.do_step, "fmi2DoStep", true);
  bind(f.get_boolean_status, "fmi2GetBooleanStatus", false);
  bind(f.get_fmu_state, "fmi2GetFMUstate", false);
  bind(f.set_fmu_state, "fmi2SetFMUstate", false);
  bind(f.free_fmu_state, "fmi2FreeFMUstate", false);
  const char* version = f.get_version();
  if (version == nullptr || std::string_view(version).substr(0, 2) != "2.") {
    const std::string said = version ? version : "(null)";
    ::dlclose(handle_);
    handle_ = nullptr;
    throw std::runtime_error(where + ": its binary reports FMI version \"" + said + "\"; tcrl-fmu supports FMI 2.0");
  }
}

FmuLibrary::~FmuLibrary() {
  if (handle_ != nullptr) ::dlclose(handle_);
}

}  // namespace tcrl::fmu
