#include "tessera/common/error.hpp"

#include <gtest/gtest.h>

namespace tessera {
namespace {

TEST(Error, RendersFileLineFieldAndElement) {
  const Error e("inverted tetrahedron", {"mesh.msh", 12, "tets", 7});
  EXPECT_STREQ(e.what(), "mesh.msh:12: field 'tets': element 7: inverted tetrahedron");
  EXPECT_EQ(e.message(), "inverted tetrahedron");
  EXPECT_EQ(e.context().line, 12);
}

TEST(Error, OmitsMissingContext) {
  EXPECT_STREQ(Error("bad").what(), "bad");
  EXPECT_STREQ(Error("bad", {"f.yaml", 0, "", -1}).what(), "f.yaml: bad");
}

}  // namespace
}  // namespace tessera
