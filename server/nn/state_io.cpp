#include "nn/state_io.h"

#include <algorithm>
#include <bit>
#include <sstream>
#include <stdexcept>

namespace tcrl::nn {

static_assert(std::endian::native == std::endian::little, "checkpoints are written little-endian");

void StateWriter::u64(std::uint64_t v) { out_.write(reinterpret_cast<const char*>(&v), sizeof v); }

void StateWriter::f32(float v) { out_.write(reinterpret_cast<const char*>(&v), sizeof v); }

void StateWriter::f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }

void StateWriter::bytes(const std::string& s) {
  u64(s.size());
  out_.write(s.data(), static_cast<std::streamsize>(s.size()));
}

void StateWriter::matrix(const Matrix& m) {
  u64(static_cast<std::uint64_t>(m.rows()));
  u64(static_cast<std::uint64_t>(m.cols()));
  out_.write(reinterpret_cast<const char*>(m.data()), static_cast<std::streamsize>(m.size() * sizeof(float)));
}

void StateWriter::matrix_rows(const Matrix& m, Eigen::Index rows) {
  u64(static_cast<std::uint64_t>(rows));
  u64(static_cast<std::uint64_t>(m.cols()));
  out_.write(reinterpret_cast<const char*>(m.data()), static_cast<std::streamsize>(rows * m.cols() * sizeof(float)));
}

void StateWriter::rng(const Rng& rng) {
  std::ostringstream text;
  text << rng;
  bytes(text.str());
}

void StateWriter::mlp(const Mlp& net) {
  const auto params = net.parameters();
  u64(params.size());
  for (const Parameter* p : params) {
    matrix(p->value);
    matrix(p->adam_m);
    matrix(p->adam_v);
  }
}

void StateReader::read(char* data, std::size_t n) {
  in_.read(data, static_cast<std::streamsize>(n));
  if (static_cast<std::size_t>(in_.gcount()) != n) throw std::runtime_error("checkpoint is truncated");
}

std::uint64_t StateReader::u64() {
  std::uint64_t v = 0;
  read(reinterpret_cast<char*>(&v), sizeof v);
  return v;
}

double StateReader::f64() { return std::bit_cast<double>(u64()); }

float StateReader::f32() {
  float v = 0;
  read(reinterpret_cast<char*>(&v), sizeof v);
  return v;
}

std::string StateReader::bytes(std::size_t max_size) {
  const std::uint64_t n = u64();
  if (n > max_size) throw std::runtime_error("checkpoint holds a block of " + std::to_string(n) + " bytes, more than expected");
  // Grown as the bytes arrive, so a size that lies cannot allocate more than the stream holds.
  std::string s;
  constexpr std::size_t kChunk = 1 << 20;
  for (std::uint64_t done = 0; done < n;) {
    const std::size_t part = static_cast<std::size_t>(std::min<std::uint64_t>(kChunk, n - done));
    s.resize(static_cast<std::size_t>(done) + part);
    read(s.data() + done, part);
    done += part;
  }
  return s;
}

void StateReader::matrix(Matrix& m, const std::string& what) {
  const std::uint64_t rows = u64();
  const std::uint64_t cols = u64();
  if (rows != static_cast<std::uint64_t>(m.rows()) || cols != static_cast<std::uint64_t>(m.cols())) {
    throw std::runtime_error("checkpoint's " + what + " is " + std::to_string(rows) + "x" + std::to_string(cols) +
                             ", expected " + std::to_string(m.rows()) + "x" + std::to_string(m.cols()));
  }
  read(reinterpret_cast<char*>(m.data()), static_cast<std::size_t>(m.size()) * sizeof(float));
}

void StateReader::matrix_rows(Matrix& m, Eigen::Index rows, const std::string& what) {
  const std::uint64_t stored_rows = u64();
  const std::uint64_t cols = u64();
  if (stored_rows != static_cast<std::uint64_t>(rows) || rows > m.rows() || cols != static_cast<std::uint64_t>(m.cols())) {
    throw std::runtime_error("checkpoint's " + what + " is " + std::to_string(stored_rows) + "x" + std::to_string(cols) +
                             ", expected " + std::to_string(rows) + "x" + std::to_string(m.cols()));
  }
  read(reinterpret_cast<char*>(m.data()), static_cast<std::size_t>(rows * m.cols()) * sizeof(float));
}

void StateReader::rng(Rng& rng) {
  std::istringstream text(bytes(1 << 16));
  text >> rng;
  if (!text) throw std::runtime_error("checkpoint's generator state is malformed");
}

void StateReader::mlp(Mlp& net, const std::string& what) {
  const auto params = net.parameters();
  if (u64() != params.size()) throw std::runtime_error("checkpoint's " + what + " has a different layer count");
  for (std::size_t i = 0; i < params.size(); ++i) {
    const std::string name = what + " tensor " + std::to_string(i);
    matrix(params[i]->value, name);
    matrix(params[i]->adam_m, name + " Adam m");
    matrix(params[i]->adam_v, name + " Adam v");
  }
}

}  // namespace tcrl::nn
