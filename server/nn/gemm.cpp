#include "nn/gemm.h"

#include <stdexcept>
#include <string>
#include <vector>

#ifdef TCRL_WITH_LIBXSMM
#include <libxsmm.h>
#endif

namespace tcrl::nn {
namespace {

void check_shapes(const char* what, Eigen::Index m, Eigen::Index k, Eigen::Index k2, Eigen::Index n,
                  const MatrixRef& c) {
  if (k != k2 || c.rows() != m || c.cols() != n) {
    throw std::invalid_argument(std::string(what) + ": cannot multiply " + std::to_string(m) + "x" +
                                std::to_string(k) + " by " + std::to_string(k2) + "x" + std::to_string(n) +
                                " into " + std::to_string(c.rows()) + "x" + std::to_string(c.cols()));
  }
}

// The Eigen product, written over c or added to it.
template <class Product>
void eigen_into(MatrixRef c, const Product& product, Into into) {
  if (into == Into::accumulate) {
    c.noalias() += product;
  } else {
    c.noalias() = product;
  }
}

#ifdef TCRL_WITH_LIBXSMM
// libxsmm is column-major: a row-major m x n matrix is its n x m transpose there, so the
// row-major c = a b is the column-major c' = b' a'. Returns false when libxsmm has no kernel
// (then the caller uses Eigen). Dispatch looks the kernel up in libxsmm's registry, JIT-
// compiling it the first time a shape is seen; it is thread-safe and takes tens of ns.
bool libxsmm_multiply(const ConstMatrixRef& a, const ConstMatrixRef& b, MatrixRef c, Into into,
                      bool transpose_a) {
  if (c.size() == 0 || a.size() == 0) return false;  // Eigen handles the empty products
  static const bool ready = (libxsmm_init(), true);
  (void)ready;
  const libxsmm_blasint m = static_cast<libxsmm_blasint>(c.cols());
  const libxsmm_blasint n = static_cast<libxsmm_blasint>(c.rows());
  const libxsmm_blasint k = static_cast<libxsmm_blasint>(transpose_a ? a.rows() : a.cols());
  const libxsmm_blasint lda = static_cast<libxsmm_blasint>(b.outerStride());
  const libxsmm_blasint ldb = static_cast<libxsmm_blasint>(a.outerStride());
  const libxsmm_blasint ldc = static_cast<libxsmm_blasint>(c.outerStride());
  const float alpha = 1.0f, beta = into == Into::accumulate ? 1.0f : 0.0f;
  const int flags = transpose_a ? LIBXSMM_GEMM_FLAG_TRANS_B : LIBXSMM_GEMM_FLAG_NONE;
  const libxsmm_smmfunction kernel = libxsmm_smmdispatch(m, n, k, &lda, &ldb, &ldc, &alpha, &beta, &flags, nullptr);
  if (kernel == nullptr) return false;
  kernel(b.data(), a.data(), c.data());
  return true;
}
#endif

}  // namespace

void multiply(const ConstMatrixRef& a, const ConstMatrixRef& b, MatrixRef c, Into into) {
  check_shapes("multiply", a.rows(), a.cols(), b.rows(), b.cols(), c);
#ifdef TCRL_WITH_LIBXSMM
  if (libxsmm_multiply(a, b, c, into, false)) return;
#endif
  eigen_into(c, a * b, into);
}

void multiply_transposed_a(const ConstMatrixRef& a, const ConstMatrixRef& b, MatrixRef c, Into into) {
  check_shapes("multiply_transposed_a", a.cols(), a.rows(), b.rows(), b.cols(), c);
#ifdef TCRL_WITH_LIBXSMM
  if (libxsmm_multiply(a, b, c, into, true)) return;
#endif
  eigen_into(c, a.transpose() * b, into);
}

void multiply_transposed_b(const ConstMatrixRef& a, const ConstMatrixRef& b, MatrixRef c, Into into) {
  check_shapes("multiply_transposed_b", a.rows(), a.cols(), b.cols(), b.rows(), c);
#ifdef TCRL_WITH_LIBXSMM
  // libxsmm 1.17 cannot transpose its first operand, which b becomes, so b is transposed into
  // a per-thread buffer first (a weight matrix: small next to the product). The buffer only
  // grows, so layers of different shapes taking turns allocate nothing.
  thread_local std::vector<float> scratch;
  if (scratch.size() < static_cast<std::size_t>(b.size())) scratch.resize(static_cast<std::size_t>(b.size()));
  Eigen::Map<Matrix> b_transposed(scratch.data(), b.cols(), b.rows());
  b_transposed = b.transpose();
  if (libxsmm_multiply(a, b_transposed, c, into, false)) return;
#endif
  eigen_into(c, a * b.transpose(), into);
}

const char* matrix_backend() {
#ifdef TCRL_WITH_LIBXSMM
  return "libxsmm";
#else
  return "eigen";
#endif
}

}  // namespace tcrl::nn
