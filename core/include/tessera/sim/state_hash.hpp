// StateHasher — a 64-bit FNV-1a digest of simulation state, used to prove bit-for-bit determinism.
//
// FNV-1a (Fowler, Noll, Vo): h₀ = 0xcbf29ce484222325; for each byte b: h = (h ⊕ b) · 0x100000001b3
// (mod 2⁶⁴). Written here rather than taken from a library because it is five lines and the digest
// must be stable across library versions. Numbers are hashed by their object representation
// (IEEE-754 bits for doubles, so -0.0 ≠ +0.0 and every NaN payload counts), in the host byte
// order; strings and matrices are prefixed by their sizes so that concatenations cannot collide.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string_view>
#include <type_traits>

namespace tessera::sim {

class StateHasher {
 public:
  void add_bytes(const void* data, std::size_t size) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) h_ = (h_ ^ p[i]) * kPrime;
  }
  void add(double v) { add_bytes(&v, sizeof v); }
  void add(std::int64_t v) { add_bytes(&v, sizeof v); }
  void add(int v) { add(static_cast<std::int64_t>(v)); }
  void add(std::string_view s) {
    add(static_cast<std::int64_t>(s.size()));
    add_bytes(s.data(), s.size());
  }
  // Rows, columns, then every coefficient in column-major order (as double or int64).
  template <class Derived>
  void add(const Eigen::DenseBase<Derived>& m) {
    using Scalar = typename Derived::Scalar;
    static_assert(std::is_arithmetic_v<Scalar>, "StateHasher hashes real or integer matrices");
    add(static_cast<std::int64_t>(m.rows()));
    add(static_cast<std::int64_t>(m.cols()));
    for (Eigen::Index j = 0; j < m.cols(); ++j)
      for (Eigen::Index i = 0; i < m.rows(); ++i) {
        if constexpr (std::is_floating_point_v<Scalar>)
          add(static_cast<double>(m(i, j)));
        else
          add(static_cast<std::int64_t>(m(i, j)));
      }
  }

  std::uint64_t digest() const { return h_; }

 private:
  static constexpr std::uint64_t kOffset = 0xcbf29ce484222325ull;
  static constexpr std::uint64_t kPrime = 0x100000001b3ull;
  std::uint64_t h_ = kOffset;
};

}  // namespace tessera::sim
