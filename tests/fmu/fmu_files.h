// FMUs the tests make: zip archives with the entries given, and the modelDescription.xml
// of tests/fmu/faulty_fmu.cpp with parts changed, to build each bad FMU tcrl-fmu refuses.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace tcrl::fmu::testing {

// A fresh directory under the system's temporary one, removed with the object.
class ScratchDir {
 public:
  ScratchDir();
  ~ScratchDir();
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

struct Entry {
  std::string name;     // the path inside the archive
  std::string content;  // its bytes
};

void write_zip(const std::filesystem::path& path, const std::vector<Entry>& entries);
std::string file_bytes(const std::filesystem::path& path);

struct FaultyDescription {
  std::string fmi_version = "2.0";
  bool co_simulation = true;
  std::string model_identifier = "faulty";
  bool can_get_and_set_state = false;
};
std::string faulty_model_description(const FaultyDescription& d = {});

// An FMU of the faulty model: its description and the binary `so` under binaries/linux64.
std::filesystem::path faulty_fmu(const std::filesystem::path& dir, const std::string& so,
                                 const FaultyDescription& d = {}, const std::string& platform = "linux64");

}  // namespace tcrl::fmu::testing
