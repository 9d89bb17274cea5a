#include <catch2/catch.hpp>

#include <limits>
#include <string>

#include "nn/gemm.h"
#include "nn_test_util.h"

using namespace tcrl;

namespace {

// The products the nets take, including the 1-row act, the 200-row stacked critic pass and a
// 4-wide first layer, and shapes no kernel is tuned for.
const int kShapes[][3] = {{1, 64, 64}, {100, 4, 64}, {200, 64, 64}, {200, 64, 1}, {7, 3, 5}, {33, 17, 65}};

}  // namespace

TEST_CASE("the three products match Eigen's, over and into c", "[nn]") {
  INFO(std::string("backend ") + nn::matrix_backend());
  nn::Rng rng(12);
  for (const auto& s : kShapes) {
    const int m = s[0], k = s[1], n = s[2];
    INFO(m << "x" << k << " by " << k << "x" << n);
    const nn::Matrix a = testing::random_matrix(m, k, rng), b = testing::random_matrix(k, n, rng);
    const nn::Matrix c0 = testing::random_matrix(m, n, rng);
    nn::Matrix c = c0;
    nn::multiply(a, b, c, nn::Into::overwrite);
    CHECK(c.isApprox(a * b, 1e-5f));
    c = c0;
    nn::multiply(a, b, c, nn::Into::accumulate);
    CHECK(c.isApprox(c0 + a * b, 1e-5f));

    const nn::Matrix at = a.transpose();  // k x m
    c = c0;
    nn::multiply_transposed_a(at, b, c, nn::Into::overwrite);
    CHECK(c.isApprox(a * b, 1e-5f));
    c = c0;
    nn::multiply_transposed_a(at, b, c, nn::Into::accumulate);
    CHECK(c.isApprox(c0 + a * b, 1e-5f));

    const nn::Matrix bt = b.transpose();  // n x k
    c = c0;
    nn::multiply_transposed_b(a, bt, c, nn::Into::overwrite);
    CHECK(c.isApprox(a * b, 1e-5f));
    c = c0;
    nn::multiply_transposed_b(a, bt, c, nn::Into::accumulate);
    CHECK(c.isApprox(c0 + a * b, 1e-5f));
  }
}

TEST_CASE("products read and write views with a row stride and touch nothing outside them", "[nn]") {
  nn::Rng rng(13);
  const nn::Matrix big_a = testing::random_matrix(10, 9, rng), b = testing::random_matrix(4, 3, rng);
  nn::Matrix big_c = testing::random_matrix(10, 8, rng);
  const nn::Matrix before = big_c;
  const auto a = big_a.block(2, 1, 5, 4);  // 5x4, rows 9 floats apart
  nn::multiply(a, b, big_c.block(3, 2, 5, 3), nn::Into::overwrite);
  nn::Matrix expected = before;
  expected.block(3, 2, 5, 3) = a * b;
  CHECK(big_c.isApprox(expected, 1e-5f));
  CHECK(big_c.block(0, 0, 3, 8) == before.block(0, 0, 3, 8));  // exactly untouched
  CHECK(big_c.col(5) == before.col(5));
}

TEST_CASE("a product of shapes that do not fit is refused", "[nn]") {
  nn::Matrix a(3, 4), b(5, 2), c(3, 2), wrong_c(2, 2);
  a.setOnes();
  b.setOnes();
  CHECK_THROWS_AS(nn::multiply(a, b, c, nn::Into::overwrite), std::invalid_argument);
  CHECK_THROWS_AS(nn::multiply(a, nn::Matrix::Ones(4, 2), wrong_c, nn::Into::overwrite), std::invalid_argument);
  CHECK_THROWS_AS(nn::multiply_transposed_a(a, b, c, nn::Into::overwrite), std::invalid_argument);
  CHECK_THROWS_AS(nn::multiply_transposed_b(a, b, c, nn::Into::overwrite), std::invalid_argument);
  nn::Matrix empty(0, 2);
  nn::multiply(nn::Matrix(0, 4), nn::Matrix::Ones(4, 2), empty, nn::Into::overwrite);  // no rows: nothing to do
  CHECK(empty.rows() == 0);
}

TEST_CASE("writing over c never reads it, so garbage in c cannot leak into the product", "[nn]") {
  nn::Rng rng(15);
  const nn::Matrix a = testing::random_matrix(100, 64, rng), b = testing::random_matrix(64, 64, rng);
  nn::Matrix c = nn::Matrix::Constant(100, 64, std::numeric_limits<float>::quiet_NaN());
  nn::multiply(a, b, c, nn::Into::overwrite);
  CHECK(c.allFinite());
  c.setConstant(std::numeric_limits<float>::quiet_NaN());
  nn::multiply_transposed_b(a, b, c.leftCols(64), nn::Into::overwrite);
  CHECK(c.allFinite());
  nn::Matrix g = nn::Matrix::Constant(64, 64, std::numeric_limits<float>::infinity());
  nn::multiply_transposed_a(a, a, g, nn::Into::overwrite);
  CHECK(g.allFinite());
}

TEST_CASE("a product is the same bits every time", "[nn]") {
  nn::Rng rng(14);
  const nn::Matrix a = testing::random_matrix(100, 64, rng), b = testing::random_matrix(64, 64, rng);
  nn::Matrix c1(100, 64), c2(100, 64);
  nn::multiply(a, b, c1, nn::Into::overwrite);
  nn::multiply(a, b, c2, nn::Into::overwrite);
  CHECK(c1 == c2);
}
