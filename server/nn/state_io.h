// Binary state streams for checkpoints: little-endian integers and float32 arrays with
// their shapes, so a reader can check that what it restores has the size it expects.
#pragma once

#include <cstdint>
#include <istream>
#include <ostream>
#include <string>

#include "nn/matrix.h"
#include "nn/mlp.h"
#include "nn/rng.h"

namespace tcrl::nn {

class StateWriter {
 public:
  explicit StateWriter(std::ostream& out) : out_(out) {}
  void u64(std::uint64_t v);
  void i64(std::int64_t v) { u64(static_cast<std::uint64_t>(v)); }
  void f32(float v);
  void f64(double v);
  void bytes(const std::string& s);
  // What another StateWriter wrote, appended as it is (no length in front).
  void raw(const std::string& written) { out_.write(written.data(), static_cast<std::streamsize>(written.size())); }
  void matrix(const Matrix& m);
  // The first rows of m (a prefix of its row-major storage), as a rows x cols matrix.
  void matrix_rows(const Matrix& m, Eigen::Index rows);
  void rng(const Rng& rng);
  // Weights and Adam moments of every parameter.
  void mlp(const Mlp& net);

 private:
  std::ostream& out_;
};

// Every read throws std::runtime_error when the stream ends early or a shape differs.
// format is the version of the layout being read (a checkpoint's format number; the
// largest value means the current layout), for readers of older layouts to branch on.
class StateReader {
 public:
  explicit StateReader(std::istream& in, std::uint64_t format = UINT64_MAX) : in_(in), format_(format) {}
  std::uint64_t format() const { return format_; }
  std::uint64_t u64();
  std::int64_t i64() { return static_cast<std::int64_t>(u64()); }
  float f32();
  double f64();
  std::string bytes(std::size_t max_size = std::size_t{1} << 32);
  // Reads into m, which must already have the stored shape.
  void matrix(Matrix& m, const std::string& what);
  // Reads a rows x cols matrix into the first rows of m.
  void matrix_rows(Matrix& m, Eigen::Index rows, const std::string& what);
  void rng(Rng& rng);
  void mlp(Mlp& net, const std::string& what);

 private:
  void read(char* data, std::size_t n);
  std::istream& in_;
  std::uint64_t format_;
};

}  // namespace tcrl::nn
