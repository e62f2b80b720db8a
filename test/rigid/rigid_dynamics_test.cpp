// Rigid-body dynamics of JawSimulator on small synthetic models against analytic solutions:
// free fall, torque-free spin, a point-on-plane slider, a compound pendulum, and muscle action–reaction.
#include <gtest/gtest.h>

#include <cmath>

#include "tessera/common/error.hpp"
#include "tessera/rigid/jaw_sim.hpp"

namespace tessera::rigid {
namespace {

constexpr double kG = 9.81;

// Ground body 0 and one dynamic box body 1 (0.2 kg, 40 × 60 × 80 mm) with its COM at `com`.
JawModel one_body(const Eigen::Vector3d& com = Eigen::Vector3d::Zero()) {
  JawModel m;
  Body ground;
  ground.name = "skull";
  ground.fixed = true;
  Body box;
  box.name = "box";
  box.mass_kg = 0.2;
  const double a = 0.04, b = 0.06, c = 0.08;
  box.principal_inertia_kg_m2 = Eigen::Vector3d(b * b + c * c, a * a + c * c, a * a + b * b) * (0.2 / 12.0);
  box.T_skull_body.translation() = com;
  m.bodies = {ground, box};
  m.gravity_m_per_s2 = Eigen::Vector3d(0, 0, -kG);
  return m;
}

const Solver kAll[] = {Solver::kSequentialImpulse, Solver::kDantzig, Solver::kLemke, Solver::kReferenceRK4, Solver::kImplicit};

TEST(FreeBody, FallsOnTheParabola) {
  const JawModel m = one_body();
  for (Solver s : kAll) {
    SimOptions o;
    o.solver = s;
    o.max_substep_s = 1e-3;
    JawSimulator sim(m, o);
    for (int i = 0; i < 500; ++i) sim.step(1e-3);
    const double t = 0.5;
    const double z = sim.state().bodies[1].position_m.z();
    const double vz = sim.state().bodies[1].velocity_m_per_s.z();
    EXPECT_NEAR(vz, -kG * t, 1e-5 * kG * t) << solver_name(s);
    if (s == Solver::kReferenceRK4) {
      EXPECT_NEAR(z, -0.5 * kG * t * t, 1e-12) << "RK4 integrates a constant force exactly";
    } else {
      // Semi-implicit Euler: z_n = −½ g h² n (n + 1) = −½ g t² − ½ g h t.
      EXPECT_NEAR(z, -0.5 * kG * t * t - 0.5 * kG * 1e-3 * t, 1e-5) << solver_name(s);
    }
  }
}

TEST(FreeBody, ExternalWrenchAcceleratesByNewton) {
  JawModel m = one_body();
  m.gravity_m_per_s2.setZero();
  for (Solver s : kAll) {
    SimOptions o;
    o.solver = s;
    JawSimulator sim(m, o);
    sim.set_external_wrench(1, Eigen::Vector3d(0.4, 0, 0), Eigen::Vector3d(0, 0, 1e-4));
    for (int i = 0; i < 100; ++i) sim.step(1e-3);
    const BodyState& b = sim.state().bodies[1];
    EXPECT_NEAR(b.velocity_m_per_s.x(), 0.4 / 0.2 * 0.1, 1e-5) << solver_name(s);  // F t / m
    const double Izz = m.bodies[1].principal_inertia_kg_m2.z();
    EXPECT_NEAR(b.angular_velocity_rad_per_s.z(), 1e-4 / Izz * 0.1, 1e-3 * 1e-4 / Izz * 0.1) << solver_name(s);
  }
  JawSimulator sim(m);
  EXPECT_THROW(sim.set_external_wrench(0, Eigen::Vector3d::UnitX(), Eigen::Vector3d::Zero()), Error);
}

TEST(FreeBody, TorqueFreeSpinConservesAngularMomentum) {
  JawModel m = one_body();
  m.gravity_m_per_s2.setZero();
  for (Solver s : kAll) {
    SimOptions o;
    o.solver = s;
    o.max_substep_s = 1e-4;
    JawSimulator sim(m, o);
    JawState st = sim.state();
    // Spin mostly about the intermediate axis plus a perturbation: the tumbling (Dzhanibekov) case.
    st.bodies[1].angular_velocity_rad_per_s = Eigen::Vector3d(0.2, 10.0, 0.3);
    sim.set_state(st);
    auto momentum = [&] {
      const BodyState& b = sim.state().bodies[1];
      const Eigen::Matrix3d R = b.orientation.toRotationMatrix();
      return Eigen::Vector3d(R * m.bodies[1].principal_inertia_kg_m2.asDiagonal() * R.transpose() *
                             b.angular_velocity_rad_per_s);
    };
    const Eigen::Vector3d L0 = momentum();
    double worst = 0.0;
    for (int i = 0; i < 2000; ++i) {  // 0.2 s
      sim.step(1e-4);
      worst = std::max(worst, (momentum() - L0).norm() / L0.norm());
    }
    if (s == Solver::kReferenceRK4)
      EXPECT_LT(worst, 1e-9);
    else
      EXPECT_LT(worst, 0.05) << solver_name(s) << ": bounded drift of Bullet's implicit gyroscopic term";
  }
}

TEST(PointOnPlane, SliderFollowsTheInclineAnalytically) {
  // COM constrained to a plane through the origin inclined 30° (normal (0, sin, cos)); frictionless, so
  // the COM accelerates at g sin 30° down the slope and the normal force is m g cos 30°.
  JawModel m = one_body();
  const double th = 30.0 * M_PI / 180.0;
  m.planes.push_back({"incline", {1, Eigen::Vector3d::Zero()}, Eigen::Vector3d::Zero(),
                      Eigen::Vector3d(0, std::sin(th), std::cos(th)), false});
  for (Solver s : kAll) {
    SimOptions o;
    o.solver = s;
    JawSimulator sim(m, o);
    for (int i = 0; i < 400; ++i) sim.step(1e-3);
    const double t = 0.4;
    const Eigen::Vector3d down(0, std::cos(th), -std::sin(th));
    const double travel = sim.state().bodies[1].position_m.dot(down);
    const double exact = 0.5 * kG * std::sin(th) * t * t;
    const double tol = s == Solver::kReferenceRK4 ? 1e-10 : 0.5 * kG * std::sin(th) * 1e-3 * t + 1e-6;
    EXPECT_NEAR(travel, exact, tol) << solver_name(s);
    EXPECT_LT(sim.constraint_violation_m(), 1e-6) << solver_name(s);
    // Bullet works in single precision: the rounding of the projected pose feeds a ~1e-3 relative Baumgarte
    // term into the reaction.
    EXPECT_NEAR(sim.constraint_reactions()[0].force_N.norm(), 0.2 * kG * std::cos(th),
                s == Solver::kReferenceRK4 ? 1e-9 : 5e-3) << solver_name(s);
  }
}

// Complete elliptic integral of the first kind by the arithmetic–geometric mean.
double ellint_K(double k) {
  double a = 1.0, b = std::sqrt(1.0 - k * k);
  for (int i = 0; i < 30; ++i) {
    const double an = 0.5 * (a + b);
    b = std::sqrt(a * b);
    a = an;
  }
  return M_PI / (2.0 * a);
}

TEST(PointOnPlane, ThreePlanesMakeACompoundPendulumWithTheEllipticPeriod) {
  // Pivot at the origin, COM 50 mm below; three orthogonal planes through the pivot point = ball joint.
  JawModel m = one_body(Eigen::Vector3d(0, 0, -0.05));
  const Eigen::Vector3d pivot_body(0, 0, 0.05);
  for (const Eigen::Vector3d n : {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()})
    m.planes.push_back({"pivot", {1, pivot_body}, Eigen::Vector3d::Zero(), n, false});
  const double d = 0.05, I = m.bodies[1].principal_inertia_kg_m2.x() + 0.2 * d * d;  // swing about x
  const double theta0 = 1.0;  // rad
  const double period = 4.0 * std::sqrt(I / (0.2 * kG * d)) * ellint_K(std::sin(theta0 / 2));
  for (Solver s : kAll) {
    SimOptions o;
    o.solver = s;
    o.max_substep_s = 1e-4;
    JawSimulator sim(m, o);
    JawState st = sim.state();
    const Eigen::AngleAxisd R(theta0, Eigen::Vector3d::UnitX());
    st.bodies[1].orientation = Eigen::Quaterniond(R);
    st.bodies[1].position_m = R * Eigen::Vector3d(0, 0, -d);
    sim.set_state(st);
    // Time of the second upward zero crossing of the swing angle's sine = one full period after start+T/4.
    double prev = 1.0, t_cross = -1.0;
    int crossings = 0;
    while (sim.time_s() < 2.5 * period && crossings < 3) {
      sim.step(1e-4);
      const double y = sim.state().bodies[1].position_m.y();  // ∝ −sin θ … sign changes at θ = 0
      if ((prev > 0) != (y > 0) && sim.time_s() > 1e-3) {
        ++crossings;
        const double frac = prev / (prev - y);
        if (crossings == 1) t_cross = sim.time_s() - 1e-4 * (1 - frac);
        if (crossings == 3) t_cross = sim.time_s() - 1e-4 * (1 - frac) - t_cross;
      }
      prev = y;
    }
    ASSERT_EQ(crossings, 3) << solver_name(s);
    const double tol = s == Solver::kReferenceRK4 ? 1e-6 * period : 2e-3 * period;
    EXPECT_NEAR(t_cross, period, tol) << solver_name(s);
    EXPECT_LT(sim.constraint_violation_m(), 1e-6) << solver_name(s);
  }
}

TEST(ForceElements, MuscleForcesOnTwoBodiesAreActionReaction) {
  JawModel m = one_body();
  Body second = m.bodies[1];
  second.name = "second";
  second.T_skull_body.translation() = Eigen::Vector3d(0.03, 0.07, -0.02);
  m.bodies.push_back(second);
  MuscleElement e;
  e.name = "m";
  e.origin = {1, Eigen::Vector3d(0.01, 0.0, 0.02)};
  e.insertion = {2, Eigen::Vector3d(-0.005, 0.01, 0.0)};
  e.params.max_force_N = 50;
  e.params.optimal_length_m = 0.06;
  e.params.max_length_m = 0.08;
  m.muscles.push_back(e);
  JawSimulator sim(m);
  sim.excitations().set("m", 0.7);
  sim.step(1e-3);
  std::vector<Eigen::Vector3d> f, t;
  JawState st = sim.state();
  st.activations[0] = 0.7;
  sim.force_elements(st, f, t);
  EXPECT_GT(sim.muscle_forces_N()[0], 0.5);
  EXPECT_LT((f[1] + f[2]).norm(), 1e-12);
  // Net moment about the world origin vanishes too (the force pair is collinear).
  const Eigen::Vector3d M = t[1] + st.bodies[1].position_m.cross(f[1]) + t[2] + st.bodies[2].position_m.cross(f[2]);
  EXPECT_LT(M.norm(), 1e-12);
  // Zero-length muscle: no force, flagged.
  m.muscles[0].insertion = {1, m.muscles[0].origin.point_body_m};
  JawSimulator degenerate(m);
  degenerate.excitations().set("m", 1.0);
  degenerate.step(1e-3);
  EXPECT_EQ(degenerate.degenerate_muscles(), 1);
  EXPECT_EQ(degenerate.muscle_forces_N()[0], 0.0);
}

TEST(JawSimulator, RejectsBadSteps) {
  const JawModel m = one_body();
  JawSimulator sim(m);
  EXPECT_THROW(sim.step(0.0), Error);
  EXPECT_THROW(sim.step(std::nan("")), Error);
  SimOptions o;
  o.max_substep_s = -1;
  EXPECT_THROW(JawSimulator(m, o), Error);
}

}  // namespace
}  // namespace tessera::rigid
