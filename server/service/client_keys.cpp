#include "service/client_keys.h"

#include <sstream>

#include <spdlog/spdlog.h>

#include "proto/curve_certificate.h"
#include "proto/key_file.h"

namespace tcrl::service {
namespace {

// One certificate name or key per line: a megabyte is tens of thousands of admins.
constexpr std::size_t kMaxAdminFileBytes = 1 << 20;

}  // namespace

ClientKeys::ClientKeys(std::filesystem::path authorized_dir, std::filesystem::path admin_file)
    : authorized_dir_(std::move(authorized_dir)), admin_file_(std::move(admin_file)) {
  load();
}

void ClientKeys::load() {
  std::vector<std::string> problems;
  auto names = proto::read_public_keys(authorized_dir_, problems);
  for (const auto& problem : problems) spdlog::warn("{}: that client cannot connect", problem);

  std::set<std::string> admins;
  std::error_code ec;
  if (!admin_file_.empty() && std::filesystem::exists(admin_file_, ec)) {
    std::istringstream in;
    try {
      in.str(proto::read_key_file(admin_file_, kMaxAdminFileBytes));
    } catch (const proto::KeyFileError& e) {
      spdlog::warn("{}: no client key is admin", e.what());
    }
    std::map<std::string, std::string> by_name;
    for (const auto& [key, name] : names) by_name[name] = key;
    std::string line;
    for (int number = 1; std::getline(in, line); ++number) {
      const auto first = line.find_first_not_of(" \t\r");
      if (first == std::string::npos || line[first] == '#') continue;
      const std::string entry = line.substr(first, line.find_last_not_of(" \t\r") - first + 1);
      if (const auto found = by_name.find(entry); found != by_name.end()) {
        admins.insert(found->second);
      } else if (proto::is_curve_key(entry)) {
        admins.insert(entry);
        if (names.count(entry) == 0) {
          spdlog::warn("{}:{}: admin key {} has no certificate in {}, so it cannot connect", admin_file_.string(),
                       number, entry, authorized_dir_.string());
        }
      } else {
        spdlog::warn("{}:{}: \"{}\" is neither a certificate name in {} nor a Z85 public key; ignored",
                     admin_file_.string(), number, entry.substr(0, 64), authorized_dir_.string());
      }
    }
  }
  if (names.empty()) {
    spdlog::warn("no client certificate (NAME.key) in {}: no client can connect until one is added and the server "
                 "gets SIGHUP",
                 authorized_dir_.string());
  }
  std::lock_guard lock(mutex_);
  names_ = std::move(names);
  admins_ = std::move(admins);
}

void ClientKeys::reload() {
  const std::size_t before = size();
  try {
    load();
  } catch (const proto::CertificateError& e) {
    spdlog::error("cannot reload the client keys, keeping the {} loaded before: {}", before, e.what());
    return;
  }
  std::lock_guard lock(mutex_);
  spdlog::info("client keys reloaded from {}: {} authorized ({} before), {} admin", authorized_dir_.string(),
               names_.size(), before, admins_.size());
}

bool ClientKeys::authorized(const std::string& key) const {
  std::lock_guard lock(mutex_);
  return names_.count(key) > 0;
}

bool ClientKeys::admin(const std::string& key) const {
  std::lock_guard lock(mutex_);
  return admins_.count(key) > 0;
}

std::string ClientKeys::name_of(const std::string& key) const {
  std::lock_guard lock(mutex_);
  const auto found = names_.find(key);
  return found == names_.end() ? key : found->second;
}

std::size_t ClientKeys::size() const {
  std::lock_guard lock(mutex_);
  return names_.size();
}

}  // namespace tcrl::service
