#include "tessera/scene/scene_file.hpp"

#include <gtest/gtest.h>

#include <string>

#include "../support/temp_file.hpp"
#include "tessera/common/error.hpp"

namespace tessera::scene {
namespace {

std::filesystem::path write_scene(const std::string& name, const std::string& text) {
  return test::write_temp_file("tessera_scene_test", name, text);
}

// Loads `text` and returns the Error it raises; fails the test if it loads.
Error load_error(const std::string& name, const std::string& text) {
  const auto p = write_scene(name, text);
  try {
    load_scene_file(p);
  } catch (const Error& e) {
    return e;
  }
  ADD_FAILURE() << "scene " << name << " loaded but should have failed";
  return Error("no error");
}

const char* kGood = R"(scene: probe
description: a block and a probe
rates_Hz:
  main: 500
  haptic: 1000
components:
  tool:
    type: sphere_tool
    rate: haptic
    radius_m: 0.004
  tissue:
    type: corotational_fem
    young_modulus_Pa: 5000
)";

TEST(SceneFile, LoadsSlotsInBuildOrderWithRates) {
  const SceneFile s = load_scene_file(write_scene("good.yaml", kGood));
  EXPECT_EQ(s.name, "probe");
  EXPECT_EQ(s.world_frame, "world");
  ASSERT_EQ(s.rates.size(), 2u);
  EXPECT_EQ(s.rate_Hz("haptic"), 1000.0);
  ASSERT_EQ(s.components.size(), 2u);
  EXPECT_EQ(s.components[0].slot, "tissue");  // kSlots order, not file order
  EXPECT_EQ(s.components[0].rate_group, "main");
  EXPECT_EQ(s.components[1].type, "sphere_tool");
  EXPECT_EQ(s.components[1].rate_group, "haptic");
  EXPECT_EQ(s.components[0].params.number("young_modulus_Pa", Range::positive()), 5000.0);
  EXPECT_EQ(s.find("fluid"), nullptr);
}

TEST(SceneFile, UnknownSlotNamesFileLineAndKey) {
  const Error e = load_error("slot.yaml", "scene: x\nrates_Hz: {main: 100}\ncomponents:\n  tisue:\n    type: a\n");
  EXPECT_EQ(e.context().line, 4);
  EXPECT_EQ(e.context().field, "components.tisue");
  EXPECT_NE(std::string(e.what()).find("slot.yaml:4"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("unknown component slot"), std::string::npos);
}

TEST(SceneFile, UnknownTopLevelKeyIsRejected) {
  const Error e = load_error("top.yaml", "scene: x\nrates_Hz: {main: 100}\ncomponents: {}\ngravity: 9.81\n");
  EXPECT_EQ(e.context().line, 4);
  EXPECT_EQ(e.context().field, "gravity");
  EXPECT_NE(e.message().find("unknown parameter"), std::string::npos);
}

TEST(SceneFile, MissingMainRateAndBadRatesAreRejected) {
  EXPECT_NE(load_error("nomain.yaml", "scene: x\nrates_Hz: {haptic: 100}\ncomponents: {}\n").message().find("'main'"),
            std::string::npos);
  const Error neg = load_error("neg.yaml", "scene: x\nrates_Hz:\n  main: -5\ncomponents: {}\n");
  EXPECT_EQ(neg.context().line, 3);
  EXPECT_EQ(neg.context().field, "rates_Hz.main");
  const Error txt = load_error("txt.yaml", "scene: x\nrates_Hz:\n  main: fast\ncomponents: {}\n");
  EXPECT_NE(txt.message().find("expected a number"), std::string::npos);
}

TEST(SceneFile, ComponentRateMustNameAGroup) {
  const Error e = load_error("rate.yaml", "scene: x\nrates_Hz: {main: 100}\ncomponents:\n  tissue:\n    type: a\n    rate: haptic\n");
  EXPECT_EQ(e.context().field, "components.tissue.rate");
  EXPECT_EQ(e.context().line, 6);
}

TEST(SceneFile, MissingTypeAndSyntaxErrorsAreLocated) {
  const Error t = load_error("notype.yaml", "scene: x\nrates_Hz: {main: 100}\ncomponents:\n  tissue:\n    rate: main\n");
  EXPECT_EQ(t.context().field, "components.tissue.type");
  EXPECT_NE(t.message().find("missing"), std::string::npos);
  const Error y = load_error("syntax.yaml", "scene: x\nrates_Hz: {main: 100\ncomponents: {}\n");
  EXPECT_NE(y.message().find("YAML syntax error"), std::string::npos);
  EXPECT_GT(y.context().line, 0);
  EXPECT_THROW(load_scene_file("/nonexistent/scene.yaml"), Error);
}

TEST(Params, TypesRangesChoicesAndUnknownKeys) {
  const auto p = write_scene("params.yaml", R"(scene: x
rates_Hz: {main: 100}
components:
  tissue:
    type: t
    poisson_ratio: 0.5
    cells: 2.5
    solver: cg_jacobi
    gravity_m_s2: [0, 0]
    flag: maybe
    typo_key: 1
)");
  const SceneFile s = load_scene_file(p);
  const Params& b = s.components[0].params;
  try {
    b.number("poisson_ratio", Range::half_open(0.0, 0.5));
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.context().line, 6);
    EXPECT_NE(e.message().find("outside [0, 0.5)"), std::string::npos) << e.what();
  }
  EXPECT_THROW(b.integer("cells"), Error);
  EXPECT_EQ(b.choice("solver", {"ldlt", "cg_jacobi"}, "ldlt"), "cg_jacobi");
  EXPECT_THROW(b.choice("solver", {"ldlt"}, "ldlt"), Error);
  EXPECT_THROW(b.vec3("gravity_m_s2"), Error);
  EXPECT_THROW(b.boolean("flag", false), Error);
  EXPECT_EQ(b.number("absent", 3.0), 3.0);
  EXPECT_THROW(b.number("absent"), Error);
  try {
    b.finish();
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.context().field, "components.tissue.typo_key");
    EXPECT_EQ(e.context().line, 11);
  }
}

}  // namespace
}  // namespace tessera::scene
