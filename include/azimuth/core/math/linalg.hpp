// Small fixed-size linear algebra without Eigen's blocked kernels (which reference malloc for
// their work buffers even when they never call it): safe to link on a microcontroller.
#pragma once

#include "azimuth/core/math/types.hpp"

namespace azimuth {

/// Solves S X = B in place (B becomes X) for a symmetric positive definite N x N matrix S by
/// Cholesky factorisation. Returns false, leaving B unspecified, if S is not positive definite.
template <typename T, int N, int M>
bool choleskySolve(const Eigen::Matrix<T, N, N>& S, Eigen::Matrix<T, N, M>& B) {
  Eigen::Matrix<T, N, N> L = Eigen::Matrix<T, N, N>::Zero();
  for (int j = 0; j < N; ++j) {
    T d = S(j, j);
    for (int k = 0; k < j; ++k) d -= L(j, k) * L(j, k);
    if (!(d > T(0))) return false;
    L(j, j) = std::sqrt(d);
    for (int i = j + 1; i < N; ++i) {
      T s = S(i, j);
      for (int k = 0; k < j; ++k) s -= L(i, k) * L(j, k);
      L(i, j) = s / L(j, j);
    }
  }
  for (int c = 0; c < M; ++c) {
    for (int i = 0; i < N; ++i) {  // L y = b
      T s = B(i, c);
      for (int k = 0; k < i; ++k) s -= L(i, k) * B(k, c);
      B(i, c) = s / L(i, i);
    }
    for (int i = N - 1; i >= 0; --i) {  // L^T x = y
      T s = B(i, c);
      for (int k = i + 1; k < N; ++k) s -= L(k, i) * B(k, c);
      B(i, c) = s / L(i, i);
    }
  }
  return true;
}

}  // namespace azimuth
