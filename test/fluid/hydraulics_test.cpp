// Valve limits of the lumped hydraulics (spec §3.5, §8.2 item 8), through the full fluid step.
#include <gtest/gtest.h>

#include <cmath>

#include "fluid_cases.hpp"

namespace tessera::fluid {
namespace {

StableFluids cavity(const HydraulicsInput& commands, double p0_Pa) {
  StableFluidsModel m;
  m.grid.cells = {12, 12, 12};
  m.grid.spacing_m = 1e-3;
  m.initial_commands = commands;
  m.initial_cavity_pressure_Pa = p0_Pa;
  Eigen::Isometry3d tip = Eigen::Isometry3d::Identity();
  tip.translation() = Eigen::Vector3d(0.006, 0.006, 0.004);
  m.initial_T_world_tip = tip;
  return StableFluids(m, testing::ellipsoid(m.grid, {0.006, 0.006, 0.006}, {0.0055, 0.005, 0.0055}));
}

// Outflow shut: P_cav → P_pump with τ = R_in C_cav; the analytic exponential within 1 %.
TEST(Hydraulics, OutflowClosedPressureRisesToPumpWithInflowTimeConstant) {
  const double pump = 13332.0;
  StableFluids f = cavity({1.0, 0.0, pump}, 0.0);
  const HydraulicsModel& hy = f.model().hydraulics;
  const double tau = hy.inflow_resistance_Pa_s_m3 * hy.compliance_m3_Pa;
  EXPECT_NEAR(pressure_time_constant_s(hy, f.commands()), tau, 1e-12 * tau);
  const double dt = 0.03;
  for (int s = 1; s <= 100; ++s) {
    f.step(dt);
    const double exact = pump * (1.0 - std::exp(-s * dt / tau));
    ASSERT_NEAR(f.hydraulics().cavity_pressure_Pa, exact, 0.01 * exact) << "step " << s;
  }
  // Mass balance of the step: C ΔP = (Q_in − Q_out) Δt.
  const double p_before = f.hydraulics().cavity_pressure_Pa;
  f.step(dt);
  EXPECT_NEAR(hy.compliance_m3_Pa * (f.hydraulics().cavity_pressure_Pa - p_before),
              (f.hydraulics().inflow_m3_s - f.hydraulics().outflow_m3_s) * dt, 1e-18);
  EXPECT_GT(f.hydraulics().inflow_m3_s, 0.0);
  EXPECT_EQ(f.hydraulics().outflow_m3_s, 0.0);
}

// Inflow shut: P_cav → P_out = 0 with τ = R_out C_cav.
TEST(Hydraulics, InflowClosedCavityDrainsWithOutflowTimeConstant) {
  const double p0 = 8000.0;
  StableFluids f = cavity({0.0, 1.0, 13332.0}, p0);
  const HydraulicsModel& hy = f.model().hydraulics;
  const double tau = hy.outflow_resistance_Pa_s_m3 * hy.compliance_m3_Pa;
  for (int s = 1; s <= 100; ++s) {
    f.step(0.03);
    ASSERT_NEAR(f.hydraulics().cavity_pressure_Pa, p0 * std::exp(-s * 0.03 / tau), 0.01 * p0 * std::exp(-s * 0.03 / tau));
  }
}

// Both shut: pressure and volume constant, pump on gives a warning.
TEST(Hydraulics, BothClosedHoldsPressureAndWarns) {
  StableFluids f = cavity({0.0, 0.0, 13332.0}, 4000.0);
  const double v0 = f.cavity_volume_m3();
  FluidStepReport r;
  for (int s = 0; s < 20; ++s) r = f.step(0.03);
  EXPECT_EQ(f.hydraulics().cavity_pressure_Pa, 4000.0);
  EXPECT_EQ(f.cavity_volume_m3(), v0);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings.front().find("valves closed"), std::string::npos);
}

// Half-open valves: steady pressure is the conductance-weighted mean of pump and outflow pressure.
TEST(Hydraulics, SteadyPressureIsConductanceWeightedMean) {
  HydraulicsModel m;
  HydraulicsInput in{0.5, 0.25, 10000.0};
  HydraulicsState s;
  for (int i = 0; i < 1000; ++i) s = step_hydraulics(m, s, in, 0.1, nullptr);
  const double gi = 0.5 / m.inflow_resistance_Pa_s_m3, go = 0.25 / m.outflow_resistance_Pa_s_m3;
  EXPECT_NEAR(s.cavity_pressure_Pa, gi * 10000.0 / (gi + go), 1e-6);
  EXPECT_NEAR(s.inflow_m3_s, s.outflow_m3_s, 1e-12 * s.inflow_m3_s);
}

TEST(Hydraulics, InvalidModelAndCommandsThrow) {
  HydraulicsModel m;
  m.compliance_m3_Pa = 0.0;
  EXPECT_THROW(validate(m), Error);
  StableFluids f = cavity({1.0, 1.0, 1000.0}, 0.0);
  EXPECT_THROW(f.set_valves(1.5, 0.0), Error);
  EXPECT_THROW(f.set_pump_pressure_Pa(-1.0), Error);
  EXPECT_THROW(f.step(0.0), Error);
  EXPECT_THROW(f.step(std::nan("")), Error);
}

}  // namespace
}  // namespace tessera::fluid
