// Loading FMUs: each bad archive, description or binary is refused with a message that
// names the file and the fault.
#include <fstream>

#include <catch2/catch.hpp>

#include "clients/fmu/fmu_package.h"
#include "fmu_files.h"

using namespace tcrl::fmu;
using namespace tcrl::fmu::testing;
using Catch::Matchers::Contains;

namespace {

std::string load_error(const std::filesystem::path& path) {
  try {
    FmuPackage package(path);
    package.library();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("an FMU that is not a zip is refused as such", "[fmu]") {
  ScratchDir dir;
  const auto path = dir.path() / "plant.fmu";
  std::ofstream(path) << "this is a text file";
  const std::string error = load_error(path);
  CHECK_THAT(error, Contains(path.string()));
  CHECK_THAT(error, Contains("not a zip archive") || Contains("is not one"));
  CHECK_THAT(load_error(dir.path() / "missing.fmu"), Contains("no such file"));
}

TEST_CASE("a zip without modelDescription.xml is not an FMU", "[fmu]") {
  ScratchDir dir;
  const auto path = dir.path() / "empty.fmu";
  write_zip(path, {{"readme.txt", "hello"}});
  CHECK_THAT(load_error(path), Contains("no modelDescription.xml"));
}

TEST_CASE("FMI 1.0 and 3.0 FMUs are refused with the version that is supported", "[fmu]") {
  ScratchDir dir;
  for (const std::string version : {"1.0", "3.0"}) {
    const auto path = faulty_fmu(dir.path(), TCRL_FAULTY_FMU, {.fmi_version = version});
    const std::string error = load_error(path);
    CHECK_THAT(error, Contains("FMI " + version + " FMU") && Contains("supports FMI 2.0 co-simulation"));
  }
}

TEST_CASE("a model-exchange-only FMU is refused", "[fmu]") {
  ScratchDir dir;
  const auto path = faulty_fmu(dir.path(), TCRL_FAULTY_FMU, {.co_simulation = false});
  CHECK_THAT(load_error(path), Contains("model-exchange-only"));
}

TEST_CASE("an FMU without a linux64 binary lists the platforms it has", "[fmu]") {
  ScratchDir dir;
  const auto path = faulty_fmu(dir.path(), TCRL_FAULTY_FMU, {}, "win64");
  const std::string error = load_error(path);
  CHECK_THAT(error, Contains("no binary for linux64") && Contains("win64"));
}

TEST_CASE("a binary that lacks an FMI function is named with the symbol", "[fmu]") {
  ScratchDir dir;
  const auto path = faulty_fmu(dir.path(), TCRL_FAULTY_NO_DO_STEP_FMU);
  CHECK_THAT(load_error(path), Contains("does not export fmi2DoStep"));
}

TEST_CASE("a binary that is not a shared library is refused by dlopen's reason", "[fmu]") {
  ScratchDir dir;
  const auto path = dir.path() / "garbage.fmu";
  write_zip(path, {{"modelDescription.xml", faulty_model_description()}, {"binaries/linux64/faulty.so", "not ELF"}});
  CHECK_THAT(load_error(path), Contains("cannot load binaries/linux64/faulty.so"));
}

TEST_CASE("malformed descriptions and unsafe archive entries are refused", "[fmu]") {
  ScratchDir dir;
  const auto broken = dir.path() / "broken.fmu";
  write_zip(broken, {{"modelDescription.xml", "<fmiModelDescription fmiVersion=\"2.0\"><CoSimulation"}});
  CHECK_THAT(load_error(broken), Contains("not well-formed XML"));
  const auto escaping = dir.path() / "escaping.fmu";
  write_zip(escaping, {{"modelDescription.xml", faulty_model_description()}, {"../outside.txt", "x"}});
  CHECK_THAT(load_error(escaping), Contains("refused archive entry"));
  CHECK_FALSE(std::filesystem::exists(std::filesystem::temp_directory_path() / "outside.txt"));
}

TEST_CASE("fmi2Instantiate returning null is reported with the FMU's own message", "[fmu]") {
  ScratchDir dir;
  FmuPackage package(faulty_fmu(dir.path(), TCRL_FAULTY_NULL_INSTANCE_FMU));
  try {
    package.instantiate(nullptr);
    FAIL("instantiate did not throw");
  } catch (const FmuCallError& e) {
    CHECK_THAT(std::string(e.what()), Contains("fmi2Instantiate returned null") && Contains("no licence for this model"));
  }
}

TEST_CASE("the cooling FMU's description reads as written", "[fmu]") {
  FmuPackage package(TCRL_COOLING_FMU);
  const ModelDescription& d = package.description();
  CHECK(d.model_identifier == "cooling_plant");
  CHECK(d.step_size == 900.0);
  REQUIRE(d.find("T_zone_1") != nullptr);
  CHECK(d.find("T_zone_1")->unit == "degC");
  CHECK(d.find("seed")->type == VariableType::integer);
  CHECK(d.find("valve_1")->min == -1.0);
  CHECK(d.near_names("T_zone1", 2) == std::vector<std::string>{"T_zone_1", "T_zone_2"});
}
