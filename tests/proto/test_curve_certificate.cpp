// CurveZMQ certificate files: what tcrl-keygen writes reads back, and every malformed
// file is refused with a message that names it.
#include <catch2/catch.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "proto/curve_certificate.h"

using namespace tcrl;
namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) {
  auto dir = fs::temp_directory_path() / ("tcrl-test-curve-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

void write_text(const fs::path& file, const std::string& text) { std::ofstream(file) << text; }

}  // namespace

TEST_CASE("a written key pair reads back, the secret file private to its owner", "[curve]") {
  const auto dir = fresh_dir("pair");
  const auto made = proto::generate_certificate();
  CHECK(proto::is_curve_key(made.public_key));
  CHECK(proto::is_curve_key(made.secret_key));
  const auto files = proto::write_certificate_pair(dir / "keys", "alice", made);
  REQUIRE(files == std::vector<fs::path>{dir / "keys" / "alice.key", dir / "keys" / "alice.key_secret"});

  const auto public_only = proto::read_certificate(files[0]);
  CHECK(public_only.public_key == made.public_key);
  CHECK(public_only.secret_key.empty());
  const auto both = proto::read_certificate(files[1], true);
  CHECK(both.public_key == made.public_key);
  CHECK(both.secret_key == made.secret_key);

  struct stat info {};
  REQUIRE(::stat(files[1].c_str(), &info) == 0);
  CHECK((info.st_mode & 0777) == 0600);

  // Never over an existing pair unless asked.
  CHECK_THROWS_WITH(proto::write_certificate_pair(dir / "keys", "alice", proto::generate_certificate()),
                    Catch::Contains("already exists"));
  CHECK(proto::read_certificate(files[1], true).secret_key == made.secret_key);
  const auto other = proto::generate_certificate();
  proto::write_certificate_pair(dir / "keys", "alice", other, true);
  CHECK(proto::read_certificate(files[1], true).secret_key == other.secret_key);
  CHECK_THROWS_WITH(proto::write_certificate_pair(dir, "../x", other), Catch::Contains("plain file name"));
  fs::remove_all(dir);
}

TEST_CASE("the format other ZeroMQ tools write is read: quotes optional, comments and metadata skipped", "[curve]") {
  const auto dir = fresh_dir("format");
  fs::create_directories(dir);
  const auto made = proto::generate_certificate();
  write_text(dir / "czmq.key_secret", "#   ZeroMQ CURVE **Secret** Certificate\n\nmetadata\n    name = \"x\"\ncurve\n"
                                      "    public-key = \"" + made.public_key + "\"\n    secret-key = \"" +
                                          made.secret_key + "\"\n");
  write_text(dir / "bare.key", "curve\n\tpublic-key=" + made.public_key + "\r\n");
  CHECK(proto::read_certificate(dir / "czmq.key_secret", true).secret_key == made.secret_key);
  CHECK(proto::read_certificate(dir / "bare.key").public_key == made.public_key);
  fs::remove_all(dir);
}

TEST_CASE("a file that is not a usable certificate is refused, naming the file and the fault", "[curve]") {
  const auto dir = fresh_dir("bad");
  fs::create_directories(dir);
  const auto a = proto::generate_certificate();
  const auto b = proto::generate_certificate();
  write_text(dir / "empty.key", "# nothing here\n");
  write_text(dir / "short.key", "public-key = \"abc\"\n");
  write_text(dir / "mixed.key_secret", "public-key = \"" + a.public_key + "\"\nsecret-key = \"" + b.secret_key + "\"\n");
  write_text(dir / "public.key", "public-key = \"" + a.public_key + "\"\n");

  CHECK_THROWS_WITH(proto::read_certificate(dir / "missing.key"), Catch::Contains("missing.key"));
  CHECK_THROWS_WITH(proto::read_certificate(dir / "empty.key"), Catch::Contains("no public-key line"));
  CHECK_THROWS_WITH(proto::read_certificate(dir / "short.key"), Catch::Contains("not a CURVE key"));
  CHECK_THROWS_WITH(proto::read_certificate(dir / "mixed.key_secret", true),
                    Catch::Contains("not the one its secret-key gives"));
  CHECK_THROWS_WITH(proto::read_certificate(dir / "public.key", true), Catch::Contains("give the NAME.key_secret"));
  CHECK_FALSE(proto::is_curve_key(std::string(40, ' ')));
  fs::remove_all(dir);
}

TEST_CASE("a directory's public keys are its NAME.key files; bad ones are reported and left out", "[curve]") {
  const auto dir = fresh_dir("dir");
  const auto alice = proto::generate_certificate();
  const auto bob = proto::generate_certificate();
  proto::write_certificate_pair(dir, "alice", alice);
  proto::write_certificate_pair(dir, "bob", bob);
  write_text(dir / "broken.key", "public-key = \"x\"\n");
  write_text(dir / "notes.txt", "public-key = \"" + proto::generate_certificate().public_key + "\"\n");

  std::vector<std::string> problems;
  const auto keys = proto::read_public_keys(dir, problems);
  CHECK(keys == std::map<std::string, std::string>{{alice.public_key, "alice"}, {bob.public_key, "bob"}});
  REQUIRE(problems.size() == 1);
  CHECK_THAT(problems[0], Catch::Contains("broken.key"));
  CHECK_THROWS_WITH(proto::read_public_keys(dir / "nowhere", problems), Catch::Contains("not a directory"));
  fs::remove_all(dir);
}
