// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// What the fuzz targets share: FUZZ_CHECK (a failed property aborts, which libFuzzer and
// replay_main.cpp report as a finding) and a reader of structured values from the input.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#define FUZZ_CHECK(cond)       \
  do {                         \
    if (!(cond)) std::abort(); \
  } while (0)

namespace parakin::fuzz {

/// Little-endian values from the fuzzer's bytes; zeros past the end.
class Input {
 public:
  Input(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  bool empty() const { return pos_ >= size_; }
  std::size_t left() const { return pos_ < size_ ? size_ - pos_ : 0; }
  template <class U>
  U get() {
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < sizeof(U); ++i) v |= std::uint64_t(pos_ < size_ ? data_[pos_++] : 0) << (8 * i);
    return U(v);
  }
  std::uint8_t byte() { return get<std::uint8_t>(); }
  std::uint16_t u16() { return get<std::uint16_t>(); }
  std::uint32_t u32() { return get<std::uint32_t>(); }
  /// A double with the next eight bytes' bits (NaNs, infinities and subnormals included).
  double f64() {
    const std::uint64_t bits = get<std::uint64_t>();
    double x;
    std::memcpy(&x, &bits, 8);
    return x;
  }
  /// The next `n` bytes.
  void bytes(std::uint8_t* out, std::size_t n) {
    const std::size_t have = std::min(n, left());
    std::memcpy(out, data_ + pos_, have);
    std::memset(out + have, 0, n - have);
    pos_ += have;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_, pos_ = 0;
};

/// The same bits (NaNs compare by their payload, -0 differs from 0).
template <class T>
bool same_bits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

}  // namespace parakin::fuzz
