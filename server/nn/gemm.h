// The matrix products of the learning core, on row-major float32 matrices:
//   c = a b,   c = a^T b,   c = a b^T,   each written over c or added to it.
// With libxsmm (the default on x86-64) they run on its JIT-generated kernels, made for
// exactly these small shapes and this CPU's vector width; any product libxsmm declines, and
// every product in a build without it, runs on Eigen. Both are deterministic: the same
// inputs give the same bits on the same machine.
#pragma once

#include "nn/matrix.h"

namespace tcrl::nn {

enum class Into { overwrite, accumulate };

// Throws std::invalid_argument when the shapes do not fit (c must already have its shape).
void multiply(const ConstMatrixRef& a, const ConstMatrixRef& b, MatrixRef c, Into into);
void multiply_transposed_a(const ConstMatrixRef& a, const ConstMatrixRef& b, MatrixRef c, Into into);
void multiply_transposed_b(const ConstMatrixRef& a, const ConstMatrixRef& b, MatrixRef c, Into into);

// "libxsmm" or "eigen": what this build multiplies with.
const char* matrix_backend();

}  // namespace tcrl::nn
