// Dense float32 matrices used by the learning core. Batch-major: one sample per row.
#pragma once

#include <Eigen/Core>

namespace tcrl::nn {

using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Vector = Eigen::VectorXf;
using MatrixRef = Eigen::Ref<Matrix>;
using ConstMatrixRef = Eigen::Ref<const Matrix>;
using ConstMatrixMap = Eigen::Map<const Matrix>;

// The first n rows of a row-major matrix, as a read-only view (no copy).
inline ConstMatrixMap top_rows(const Matrix& m, Eigen::Index n) {
  return ConstMatrixMap(m.data(), n, m.cols());
}

}  // namespace tcrl::nn
