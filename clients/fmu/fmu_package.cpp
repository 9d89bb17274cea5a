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

// The most a modelDescription.xml may take (a large one lists tens of thousands of variables).
constexpr std::uint64_t kMaxDescriptionBytes = 256ull << 20;

}  // namespace

ModelDescription read_description(const std::filesystem::path& path) {
  const std::string where = path.string();
  std::string text;
  try {
    text = read_archive_entry(path, "modelDescription.xml", kMaxDescriptionBytes);
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()) == where + ": no modelDescription.xml") {
      throw std::runtime_error(where + ": the archive has no modelDescription.xml at its top level, so it is not an FMU");
    }
    throw;
  }
  return parse_model_description(text, where);
}

FmuPackage::FmuPackage(const std::filesystem::path& path, std::uint64_t max_unpacked_bytes)
    : where_(path.string()),
      archive_(path, max_unpacked_bytes),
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
