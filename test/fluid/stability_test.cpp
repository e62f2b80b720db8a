// The extremes: pump pressure 0 and 100× normal, viscosity water … 10³× water, a cavity
// collapsing to a few cells, an empty mask, a single cell, all valves closed with the pump on.
// Fields must stay finite, and leaving the valid range must be reported as a warning.
#include <gtest/gtest.h>

#include <cmath>

#include "fluid_cases.hpp"

namespace tessera::fluid {
namespace {

StableFluidsModel cavity_model(double pump_Pa, double viscosity_Pa_s) {
  StableFluidsModel m;
  m.grid.cells = {14, 12, 10};
  m.grid.spacing_m = 1e-3;
  m.viscosity_Pa_s = viscosity_Pa_s;
  m.initial_commands = {1.0, 1.0, pump_Pa};
  Eigen::Isometry3d tip = Eigen::Isometry3d::Identity();
  tip.linear() = Eigen::AngleAxisd(0.5 * 3.14159265358979, Eigen::Vector3d::UnitY()).toRotationMatrix();  // jet along +x
  tip.translation() = Eigen::Vector3d(0.004, 0.006, 0.005);
  m.initial_T_world_tip = tip;
  return m;
}

CellMask cavity_mask(const Grid& g) { return testing::ellipsoid(g, {0.007, 0.006, 0.005}, {0.0065, 0.0055, 0.0045}); }

bool finite(const StableFluidsState& s) {
  for (const auto& c : s.velocity_m_s)
    for (double v : c)
      if (!std::isfinite(v)) return false;
  for (double v : s.pressure_Pa)
    if (!std::isfinite(v)) return false;
  return std::isfinite(s.hydraulics.cavity_pressure_Pa);
}

bool has_warning(const FluidStepReport& r, const std::string& text) {
  for (const auto& w : r.warnings)
    if (w.find(text) != std::string::npos) return true;
  return false;
}

TEST(Extremes, PumpPressureZeroAndHundredTimesNormal) {
  for (double pump : {0.0, 100 * 13332.0}) {
    StableFluids f(cavity_model(pump, 1e-3), cavity_mask(cavity_model(pump, 1e-3).grid));
    FluidStepReport r;
    for (int s = 0; s < 40; ++s) r = f.step(0.03);
    ASSERT_TRUE(finite(f.state())) << pump;
    if (pump == 0.0) {
      EXPECT_EQ(f.hydraulics().cavity_pressure_Pa, 0.0);
      EXPECT_TRUE(r.warnings.empty());
    } else {
      EXPECT_GT(f.hydraulics().cavity_pressure_Pa, 2e4);
      EXPECT_TRUE(has_warning(r, "outside the model's range"));
      EXPECT_TRUE(has_warning(r, "CFL"));
    }
  }
}

TEST(Extremes, ViscosityFromWaterToThousandTimesWater) {
  for (double mu : {1e-3, 1.0}) {
    StableFluidsModel m = cavity_model(13332.0, mu);
    StableFluids f(m, cavity_mask(m.grid));
    for (int s = 0; s < 30; ++s) f.step(0.03);
    ASSERT_TRUE(finite(f.state())) << mu;
  }
}

TEST(Extremes, CollapsedCavityEmptyMaskAndSingleCell) {
  StableFluidsModel m = cavity_model(13332.0, 1e-3);
  StableFluids f(m, cavity_mask(m.grid));
  // Collapse to a 3-cell sliver, then to nothing, then back.
  CellMask sliver(m.grid.num_cells(), 0);
  for (int i = 5; i < 8; ++i) sliver[m.grid.dense_index(i, 6, 5)] = 1;
  f.set_mask(sliver);
  FluidStepReport r = f.step(0.03);
  EXPECT_EQ(r.fluid_cells, 3);
  EXPECT_TRUE(has_warning(r, "collapsed"));
  EXPECT_TRUE(finite(f.state()));
  f.set_mask(CellMask(m.grid.num_cells(), 0));
  r = f.step(0.03);
  EXPECT_EQ(r.fluid_cells, 0);
  EXPECT_TRUE(finite(f.state()));
  f.set_mask(cavity_mask(m.grid));
  for (int s = 0; s < 5; ++s) r = f.step(0.03);
  EXPECT_TRUE(finite(f.state()));
  EXPECT_GT(r.max_speed_m_s, 0.0);

  // A 1×1×1 grid with its one fluid cell: every face is a wall face, the velocity stays zero.
  StableFluidsModel one;
  one.grid.cells = {1, 1, 1};
  StableFluids g(one, CellMask(1, 1));
  r = g.step(0.03);
  EXPECT_EQ(r.max_speed_m_s, 0.0);
  EXPECT_TRUE(finite(g.state()));
}

TEST(Extremes, AllValvesClosedWithPumpOn) {
  StableFluidsModel m = cavity_model(13332.0, 1e-3);
  m.initial_commands = {0.0, 0.0, 13332.0};
  StableFluids f(m, cavity_mask(m.grid));
  FluidStepReport r;
  for (int s = 0; s < 20; ++s) r = f.step(0.03);
  EXPECT_TRUE(finite(f.state()));
  EXPECT_EQ(r.max_speed_m_s, 0.0);
  EXPECT_TRUE(has_warning(r, "all valves closed"));
}

TEST(Extremes, BadModelThrowsNamingTheField) {
  StableFluidsModel m = cavity_model(13332.0, 1e-3);
  m.density_kg_m3 = -1.0;
  try {
    StableFluids f(m, cavity_mask(m.grid));
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.context().field, "density_kg_m3");
  }
  m = cavity_model(13332.0, 1e-3);
  EXPECT_THROW(StableFluids(m, CellMask(3, 1)), Error);
}

}  // namespace
}  // namespace tessera::fluid
