// An FMU opened for running: its archive unpacked, its modelDescription.xml parsed, its
// co-simulation binary loaded. Instances made from it share the one loaded library.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "clients/fmu/fmu_archive.h"
#include "clients/fmu/fmu_instance.h"
#include "clients/fmu/fmu_library.h"
#include "clients/fmu/model_description.h"

namespace tcrl::fmu {

// The modelDescription.xml of the FMU at path, read from the archive without unpacking it
// (--describe). Throws std::runtime_error as FmuPackage does.
ModelDescription read_description(const std::filesystem::path& path);

class FmuPackage {
 public:
  // Throws std::runtime_error with the file's name and the fault (fmu_archive.h,
  // model_description.h, fmu_library.h).
  explicit FmuPackage(const std::filesystem::path& path, std::uint64_t max_unpacked_bytes = kDefaultMaxUnpackedBytes);

  const std::string& where() const { return where_; }
  const ModelDescription& description() const { return description_; }
  // Where the archive is unpacked (removed with the package).
  const std::filesystem::path& unpacked_dir() const { return archive_.dir(); }
  // The binary is loaded on first use, so --describe reads an FMU without running its code.
  const FmuLibrary& library();
  std::unique_ptr<FmuInstance> instantiate(FmuLogSink sink);

 private:
  std::string where_;
  FmuArchive archive_;
  ModelDescription description_;
  std::unique_ptr<FmuLibrary> library_;
};

}  // namespace tcrl::fmu
