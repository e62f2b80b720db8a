#include "tessera/sim/state_hash.hpp"

#include <gtest/gtest.h>

#include <string_view>

namespace tessera::sim {
namespace {

std::uint64_t fnv(std::string_view s) {
  StateHasher h;
  h.add_bytes(s.data(), s.size());
  return h.digest();
}

// Published FNV-1a 64-bit test vectors (Fowler/Noll/Vo reference implementation).
TEST(StateHasher, MatchesFnv1aReferenceVectors) {
  EXPECT_EQ(fnv(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(fnv("a"), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(fnv("foobar"), 0x85944171f73967e8ull);
}

TEST(StateHasher, HashesTheBitsOfNumbers) {
  StateHasher plus, minus, bits;
  plus.add(0.0);
  minus.add(-0.0);
  EXPECT_NE(plus.digest(), minus.digest());
  const double v = 1.25;
  bits.add_bytes(&v, sizeof v);
  StateHasher typed;
  typed.add(1.25);
  EXPECT_EQ(typed.digest(), bits.digest());
  StateHasher a, b;
  a.add(std::int64_t{3});
  b.add(3);
  EXPECT_EQ(a.digest(), b.digest());
}

TEST(StateHasher, MatricesIncludeShapeAndColumnMajorOrder) {
  Eigen::Matrix<double, 2, 3> m;
  m << 1, 2, 3, 4, 5, 6;
  StateHasher hm;
  hm.add(m);
  StateHasher manual;
  manual.add(std::int64_t{2});
  manual.add(std::int64_t{3});
  for (double c : {1.0, 4.0, 2.0, 5.0, 3.0, 6.0}) manual.add(c);
  EXPECT_EQ(hm.digest(), manual.digest());

  Eigen::Matrix<double, 3, 2> t = Eigen::Map<const Eigen::Matrix<double, 3, 2>>(m.data());
  StateHasher ht;
  ht.add(t);
  EXPECT_NE(ht.digest(), hm.digest());  // same coefficients, other shape

  Eigen::Vector3i vi(1, 2, 3);
  StateHasher hi, hd;
  hi.add(vi);
  hd.add(vi.cast<double>().eval());
  EXPECT_NE(hi.digest(), hd.digest());  // integers are hashed as integers
}

TEST(StateHasher, StringsAreLengthPrefixed) {
  StateHasher x, y;
  x.add(std::string_view("ab"));
  x.add(std::string_view("c"));
  y.add(std::string_view("a"));
  y.add(std::string_view("bc"));
  EXPECT_NE(x.digest(), y.digest());
}

}  // namespace
}  // namespace tessera::sim
