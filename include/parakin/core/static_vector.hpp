// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// A fixed-capacity vector: solution sets on the real-time path never touch the heap.

#include <array>
#include <cstddef>

#include "parakin/core/scalar.hpp"

namespace parakin {

/// Up to `Capacity` elements of `T` stored inline, in insertion order; every operation is
/// real-time safe (no allocation, no exception). All `Capacity` slots are always constructed.
template <class T, std::size_t Capacity>
class StaticVector {
 public:
  /// Size, capacity and emptying as in std::vector; clear() keeps the slots' values.
  ///@{
  using value_type = T;
  static constexpr std::size_t capacity() { return Capacity; }

  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == Capacity; }
  void clear() { size_ = 0; }
  ///@}

  /// Appends `v`; returns false (and drops it) when full.
  bool push_back(const T& v) {
    if (size_ == Capacity) return false;
    items_[size_++] = v;
    return true;
  }
  /// Appends an element to be filled in place (it keeps whatever value the slot held);
  /// returns false when full.
  bool grow() {
    if (size_ == Capacity) return false;
    ++size_;
    return true;
  }
  /// Removes element `i` (< size(), asserted), keeping the order of the rest.
  void erase(std::size_t i) {
    PARAKIN_ASSERT(i < size_, "StaticVector::erase out of range");
    for (std::size_t k = i + 1; k < size_; ++k) items_[k - 1] = items_[k];
    --size_;
  }

  /// Element access and iteration over [0, size()); indices are not checked.
  ///@{
  T& operator[](std::size_t i) { return items_[i]; }
  const T& operator[](std::size_t i) const { return items_[i]; }
  T& back() { return items_[size_ - 1]; }
  T* begin() { return items_.data(); }
  T* end() { return items_.data() + size_; }
  const T* begin() const { return items_.data(); }
  const T* end() const { return items_.data() + size_; }
  ///@}

 private:
  std::array<T, Capacity> items_{};
  std::size_t size_ = 0;
};

}  // namespace parakin
