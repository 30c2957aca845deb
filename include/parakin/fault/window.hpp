// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// The windowed bias test: a constant bias on one reading, with the evidence of the last N
/// cycles summed coherently (docs/fault-monitor.md, "Windowed bias test").
///
/// A bias b on reading k moves the edge closures of every cycle by b J_k (the column of the
/// closure Jacobian). Per cycle the w-test's numerator a_k = J_k^T M e and information
/// c_k = J_k^T M J_k (parity.hpp; M = S^-1 with nothing set aside) are the score and the
/// Fisher information of b. Both live in the nine-dimensional reading space, so they add
/// across cycles whatever the pose and its parity basis do. Over the window
///
///   G_k = (sum a_k)^2 / V_k,   V_k = sum c_k - s^2 sum |M J_k|^2 + s^2 |sum M J_k|^2,
///
/// is the generalised likelihood ratio of a constant bias on reading k, chi-square with one
/// degree of freedom when the readings agree. V_k is the variance of sum a_k: the sensor
/// noise is independent from cycle to cycle, but the model-error part of S (edge variance
/// s^2, the same closure error in every cycle of a short window) is fully correlated: its
/// share of the variance grows as N^2, not N, and a persistent model error does not
/// accumulate into an alarm. A bias b gives G_k the noncentrality b^2 (sum c_k)^2 / V_k:
/// without model error b^2 sum c_k, N cycles of information instead of one.
///
/// Real-time safe: a fixed ring of at most `window_capacity` cycles, no allocation, no
/// exceptions, work proportional to the window length.

#include <algorithm>
#include <array>

#include "parakin/fault/parity.hpp"

namespace parakin::fault {

/// Longest window the ring holds (cycles).
inline constexpr int window_capacity = 32;

/// In Real arithmetic (the plain value type of the monitor's scalar: float in firmware).
template <class Real>
class BasicWindowedBiasTest {
 public:
  /// `length` cycles (clamped to 1..window_capacity); `edge_variance` the model-error
  /// variance of an edge closure (model unit^2), as given to parity().
  explicit BasicWindowedBiasTest(int length = 10, Real edge_variance = 0)
      : length_(std::clamp(length, 1, window_capacity)), edge_variance_(edge_variance) {}

  /// Empties the window.
  void reset() noexcept {
    size_ = 0;
    next_ = 0;
    sums_ = Sums{};
  }

  /// The window's length, cycles.
  int length() const noexcept { return length_; }
  /// Cycles in the window now (at most length()).
  int size() const noexcept { return size_; }

  /// Adds one cycle: closure c and its parity p with no reading set aside (p.M = S^-1).
  /// Invalid parities are skipped.
  template <class Scalar>
  void push(const Closure<Scalar>& c, const Parity<Scalar>& p) noexcept {
    if (!p.valid || p.dof != 3) return;
    Cycle& x = ring_[std::size_t(next_)];
    const bool model_error = edge_variance_ > 0;
    if (size_ == length_) sums_.add(x, -1, model_error);  // the oldest cycle leaves
    if (model_error) {                                    // the M J_k columns only enter the model-error term
      Eigen::Matrix<Real, 3, 3> M;
      Eigen::Matrix<Real, 3, 9> J;
      for (int r = 0; r < 3; ++r) {
        for (int s = 0; s < 3; ++s) M(r, s) = Real(value_of(p.M(r, s)));
        for (int k = 0; k < joint_count; ++k) J(r, k) = Real(value_of(c.J_e_q(r, k)));
      }
      x.MJ.noalias() = M * J;
      x.MJ2 = x.MJ.colwise().squaredNorm().transpose();
    }
    for (int k = 0; k < joint_count; ++k) {
      x.a[k] = Real(value_of(p.w_numerator[k]));
      x.c[k] = Real(value_of(p.w_information[k]));
    }
    sums_.add(x, 1, model_error);
    next_ = (next_ + 1) % length_;
    size_ = std::min(size_ + 1, length_);
    if (next_ == 0) {  // once per turn of the ring: the sums afresh (no drift from the updates)
      sums_ = Sums{};
      for (int n = 0; n < size_; ++n) sums_.add(ring_[std::size_t(n)], 1, model_error);
    }
  }

  /// Variance of the window's summed score of reading k (V_k above).
  Real variance(int k) const noexcept {
    if (!(edge_variance_ > 0)) return sums_.c[k];
    return sums_.c[k] + edge_variance_ * (sums_.MJ.col(k).squaredNorm() - sums_.MJ2[k]);
  }

  /// G_k, chi-square(1) without a fault; 0 with no information.
  Real statistic(int k) const noexcept {
    const Real v = variance(k);
    return v > 0 ? square(sums_.a[k]) / v : Real(0);
  }

  /// The largest G_k over the readings; `reading` gets its index (-1 for an empty window).
  Real largest(int& reading) const noexcept {
    Real best = 0;
    reading = -1;
    for (int k = 0; k < joint_count; ++k) {
      const Real g = statistic(k);
      if (reading < 0 || g > best) {
        best = g;
        reading = k;
      }
    }
    if (size_ == 0) reading = -1;
    return best;
  }

  /// Noncentrality of G_k when a bias `bias` (rad or model unit) has been on reading k for
  /// the newest `cycles` cycles of the window: (bias sum_newest c_k)^2 / V_k.
  Real noncentrality(int k, Real bias, int cycles) const noexcept {
    const Real v = variance(k);
    if (!(v > 0)) return 0;
    Real info = 0;
    const int n = std::min(cycles, size_);
    for (int m = 1; m <= n; ++m) info += ring_[std::size_t((next_ - m + length_) % length_)].c[k];
    return square(bias * info) / v;
  }

 private:
  /// One cycle's terms, or their sums over the window.
  struct Cycle {
    Vector9<Real> a = Vector9<Real>::Zero(), c = Vector9<Real>::Zero();
    Vector9<Real> MJ2 = Vector9<Real>::Zero();                         ///< |M J_k|^2
    Eigen::Matrix<Real, 3, 9> MJ = Eigen::Matrix<Real, 3, 9>::Zero();  ///< columns M J_k
  };
  struct Sums : Cycle {
    void add(const Cycle& x, Real sign, bool model_error) {
      this->a += sign * x.a;
      this->c += sign * x.c;
      if (!model_error) return;
      this->MJ2 += sign * x.MJ2;
      this->MJ += sign * x.MJ;
    }
  };
  int length_ = 10;
  Real edge_variance_ = 0;
  int size_ = 0, next_ = 0;
  std::array<Cycle, window_capacity> ring_{};
  Sums sums_;
};

/// The test in double.
using WindowedBiasTest = BasicWindowedBiasTest<double>;

}  // namespace parakin::fault
