#include "clients/fmu/fmu_package.h"

#include <stdexcept>

namespace tcrl::fmu {
namespace {

std::string model_description_text(const FmuArchive& archive, const std::string& where) {
  try {
    return archive.read_text("modelDescription.xml");
  } catch (const std::runtime_error&) {
    throw std::runtime_error(where + ": the archive has no modelDescription.xml at its top level, so it is not an FMU");
  }
}

}  // namespace

FmuPackage::FmuPackage(const std::filesystem::path& path)
    : where_(path.string()),
      archive_(path),
      description_(parse_model_description(model_description_text(archive_, where_), where_)) {}

const FmuLibrary& FmuPackage::library() {
  if (!library_) library_ = std::make_unique<FmuLibrary>(archive_.dir(), description_.model_identifier, where_);
  return *library_;
}

std::unique_ptr<FmuInstance> FmuPackage::instantiate(FmuLogSink sink) {
  const FmuLibrary& loaded = library();
  return std::make_unique<FmuInstance>(loaded, description_, (archive_.dir() / "resources").string(), where_,
                                       std::move(sink));
}

}  // namespace tcrl::fmu
