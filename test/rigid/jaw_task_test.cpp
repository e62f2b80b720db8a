// The seed paper's jaw tasks (spec jaw-larynx-rigid-muscle §8, §10, §12) on the shipped model, plus the
// constraint-fidelity, symmetry and energy checks of §12 on the full jaw.
#include "tessera/rigid/jaw_task.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "tessera/common/error.hpp"
#include "tessera/rigid/jaw_model.hpp"

namespace tessera::rigid {
namespace {

const JawModel& model() {
  static const JawModel m = load_default_jaw_model();
  return m;
}

std::vector<TaskSample> run(const std::string& task) {
  return run_jaw_task(model(), load_jaw_task(jaw_data_dir() / "tasks" / (task + ".yaml")));
}

const TaskSample& at(const std::vector<TaskSample>& s, double t) {
  return *std::min_element(s.begin(), s.end(), [&](const TaskSample& a, const TaskSample& b) {
    return std::fabs(a.time_s - t) < std::fabs(b.time_s - t);
  });
}

TEST(JawTasks, RestPostureGapIsThreeToFiveMillimetres) {
  const std::vector<TaskSample> s = run("rest");
  const TaskSample& end = s.back();
  EXPECT_GT(end.gap_m, 3e-3);
  EXPECT_LT(end.gap_m, 5e-3);
  // Settled: the incisor moved less than 1 µm over the last 0.1 s (|v| < 1e-5 m/s), overshoot < 0.5 mm.
  EXPECT_LT((end.incisor_skull_m - at(s, end.time_s - 0.1).incisor_skull_m).norm(), 1e-6);
  double max_gap = 0.0;
  for (const TaskSample& x : s) max_gap = std::max(max_gap, x.gap_m);
  EXPECT_LT(max_gap - end.gap_m, 0.5e-3);
  // Incisors apart: no bite reaction; symmetric drive keeps the incisor mid-sagittal.
  EXPECT_EQ(end.bite_force_N, 0.0);
  for (const TaskSample& x : s) EXPECT_LT(std::fabs(x.incisor_skull_m.x()), 1e-6);
}

TEST(JawTasks, ClosingStopsRigidlyAtTheBitePlane) {
  const std::vector<TaskSample> s = run("close");
  for (const TaskSample& x : s) {
    EXPECT_GT(x.bite_distance_m, -0.05e-3) << "t = " << x.time_s;  // no penetration beyond 0.05 mm
    EXPECT_GE(x.bite_force_N, 0.0);
    if (x.bite_distance_m > 1e-6) {
      EXPECT_LT(x.bite_force_N, 1e-6) << "λ_b = 0 while apart, t = " << x.time_s;
    }
  }
  // Rest gap first, then contact held at 5 % and 20 % closer drive, the bite force growing with it.
  EXPECT_GT(at(s, 0.5).gap_m, 3e-3);
  const TaskSample &low = at(s, 0.9), &high = s.back();
  EXPECT_LT(low.gap_m, 0.05e-3);
  EXPECT_LT(high.gap_m, 0.05e-3);
  EXPECT_GT(low.bite_force_N, 1.0);
  EXPECT_GT(high.bite_force_N, 2.0 * low.bite_force_N);
}

TEST(JawTasks, DentalContactStopsEveryToothPointAndSplitsTheBiteForce) {
  // N-point dental contact (spec §3.2-3.3): the mid-incisor and the left/right first-molar points, each a
  // unilateral row against the occlusal plane. Closing at 20 % closer drive: no point penetrates beyond
  // 0.05 mm and no contact ever pulls (reaction · plane normal ≥ 0 at every step) in any solver. Where the
  // constraint problem is solved exactly (Bullet Dantzig/Lemke with its regularising CFM, the implicit
  // scheme's MLCP and the RK4 reference's active set) the symmetric drive gives the two molars equal shares
  // (within 2 %: Lemke's rejected steps fall back to Bullet's PGS pass) and, since the closers insert behind
  // the dental arch, together more than the incisor. PGS splits the load by its sweep order instead
  // (measured 108 / 24 N right / left): bench_jaw_solver §5 prints that split against iterations and CFM.
  std::vector<int> dental;
  for (std::size_t k = 0; k < model().planes.size(); ++k)
    if (model().planes[k].name.rfind("bite", 0) == 0) dental.push_back(static_cast<int>(k));
  ASSERT_EQ(dental.size(), 3u);
  const JawTask task = load_jaw_task(jaw_data_dir() / "tasks" / "close.yaml");
  for (Solver solver : {Solver::kDantzig, Solver::kLemke, Solver::kImplicit, Solver::kReferenceRK4, Solver::kSequentialImpulse}) {
    SimOptions o = task.options;
    o.solver = solver;
    JawSimulator sim(model(), o);
    double worst_m = 0.0, worst_push_N = 0.0;
    for (long i = 0; i < std::lround(task.duration_s / task.dt_s); ++i) {
      for (const auto& [name, timeline] : task.excitation) sim.excitations().set(name, timeline.at(sim.time_s()));
      sim.step(task.dt_s);
      for (int k : dental) {
        const PlaneConstraint& p = model().planes[k];
        const double g = p.normal_skull.dot(sim.T_world_skull().inverse() * sim.point_world(p.point) - p.plane_point_skull_m);
        worst_m = std::min(worst_m, g);
        const Eigen::Vector3d n = sim.T_world_skull().linear() * p.normal_skull;
        worst_push_N = std::min(worst_push_N, n.dot(sim.constraint_reactions()[k].force_N));
      }
    }
    EXPECT_GT(worst_m, -0.05e-3) << solver_name(solver);
    EXPECT_GE(worst_push_N, 0.0) << solver_name(solver);
    if (solver == Solver::kSequentialImpulse) continue;
    const double incisor_N = sim.constraint_reactions()[dental[0]].force_N.norm();
    const double right_N = sim.constraint_reactions()[dental[1]].force_N.norm();
    const double left_N = sim.constraint_reactions()[dental[2]].force_N.norm();
    EXPECT_NEAR(left_N, right_N, 0.02 * right_N) << solver_name(solver);
    EXPECT_GT(left_N + right_N, incisor_N) << solver_name(solver);
    EXPECT_GT(incisor_N, 1.0) << solver_name(solver);  // all three in contact
    // The split is the same solution in every exact solver: measured Dantzig 26.4 / 44.1 / 44.2 N,
    // implicit and RK4 25.9 / 44.6 / 44.6 N.
    EXPECT_NEAR(incisor_N + left_N + right_N, 114.6, 3.0) << solver_name(solver);
  }
}

TEST(JawConstraints, ReferenceReportsTheContactImpulseOfTheStep) {
  // The RK4 reference's reported reaction is the constraint impulse of the whole step over h (RK4-weighted
  // stage forces plus the projection impulse). Check: with the jaw held shut by the closers, the
  // mandible's momentum balance over one step, m Δv = h (Σ f + m g − c v) + h Σ F_contact, closes with the
  // reported reactions; and in static contact they carry the closers' pull (Σ F ≈ total muscle force on
  // the mandible along the bite normal).
  SimOptions o;
  o.solver = Solver::kReferenceRK4;
  JawSimulator sim(model(), o);
  sim.excitations().set("closers", 0.2);
  for (int i = 0; i < 400; ++i) sim.step(1e-3);
  const int mandible = model().body("mandible");
  const Body& b = model().bodies[mandible];
  const JawState before = sim.state();
  const double h = 0.5e-3;  // one sub-step
  std::vector<Eigen::Vector3d> f, t;
  sim.force_elements(before, f, t);
  sim.step(h);
  const JawState& after = sim.state();
  Eigen::Vector3d constraint_N = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < model().planes.size(); ++k)
    if (model().planes[k].point.body == mandible) constraint_N += sim.constraint_reactions()[k].force_N;
  const Eigen::Vector3d applied_N = f[mandible] + b.mass_kg * model().gravity_m_per_s2 -
                                    b.mass_kg * b.linear_damping_per_s * before.bodies[mandible].velocity_m_per_s;
  const Eigen::Vector3d dp = b.mass_kg * (after.bodies[mandible].velocity_m_per_s - before.bodies[mandible].velocity_m_per_s);
  // Static: Δp ≈ 0 and the constraints cancel the applied force (≈ 300 N of closer pull) to 0.1 %.
  EXPECT_LT(dp.norm() / h, 1e-3 * applied_N.norm());
  EXPECT_LT((applied_N + constraint_N).norm(), 1e-3 * applied_N.norm());
  double bite_N = 0.0;
  for (std::size_t k = 0; k < model().planes.size(); ++k)
    if (model().planes[k].name.rfind("bite", 0) == 0) bite_N += sim.constraint_reactions()[k].force_N.norm();
  EXPECT_GT(bite_N, 100.0);
}

TEST(JawTasks, ProtrusionConvergesToAForwardPosition) {
  // Inferior lateral pterygoids alone: the condyles slide down the eminence until the TMJ capsules
  // (tension-only ligaments, jaw_muscles.yaml) take the pull; forward incisor travel within the typical
  // human range of about 5-10 mm (spec §10). Without the capsules the ILPs shortened to the end of their
  // force-length window and carried the incisor 13 mm forward.
  const std::vector<TaskSample> s = run("protrusion");
  const TaskSample& end = s.back();
  const double forward_m = end.incisor_skull_m.y() - s.front().incisor_skull_m.y();
  EXPECT_GT(forward_m, 5e-3);
  EXPECT_LT(forward_m, 10e-3);
  // Self-limited: steady over the last 0.2 s.
  EXPECT_LT((end.incisor_skull_m - at(s, end.time_s - 0.2).incisor_skull_m).norm(), 1e-5);
  // The limit is the capsule: taut and carrying (most of) the ILP pull along the condylar path.
  JawTask task = load_jaw_task(jaw_data_dir() / "tasks" / "protrusion.yaml");
  JawSimulator sim(model(), task.options);
  for (long i = 0; i < std::lround(task.duration_s / task.dt_s); ++i) {
    for (const auto& [name, timeline] : task.excitation) sim.excitations().set(name, timeline.at(sim.time_s()));
    sim.step(task.dt_s);
  }
  double capsule_N = 0.0, ilp_N = 0.0;
  for (std::size_t i = 0; i < model().strands.size(); ++i)
    if (model().strands[i].name == "r_tmj_capsule") capsule_N = sim.strand_forces_N()[i];
  ilp_N = sim.muscle_forces_N()[model().muscle("r_ILP")];
  EXPECT_GT(capsule_N, 0.2 * ilp_N);
  EXPECT_LT(capsule_N, ilp_N);
}

TEST(JawTasks, WideGapeReachesTheReportedOpening) {
  const std::vector<TaskSample> s = run("wide_gape");
  const TaskSample& end = s.back();
  // Paper: 35 mm (caption) – 38 mm (text); acceptance ±2 mm.
  EXPECT_GT(end.gap_m, 33e-3);
  EXPECT_LT(end.gap_m, 40e-3);
  // Laryngeal complex (thyroid + cricoid) lowered by about 1 mm (0.5–2 mm) relative to rest (t = 0.3 s).
  const double lowering_m = at(s, 0.3).larynx_world_m.z() - end.larynx_world_m.z();
  EXPECT_GT(lowering_m, 0.5e-3);
  EXPECT_LT(lowering_m, 2e-3);
  EXPECT_LT(end.constraint_violation_m, 1e-4);
}

// Strand forces of the closers' length limits (jaw_muscles.yaml muscle_length_limits) at the end of a task.
std::vector<double> closer_limit_forces_N(const std::string& task_name) {
  const JawTask task = load_jaw_task(jaw_data_dir() / "tasks" / (task_name + ".yaml"));
  JawSimulator sim(model(), task.options);
  for (const auto& [name, s] : task.passive_scale) sim.set_passive_scale(name, s);
  for (long i = 0; i < std::lround(task.duration_s / task.dt_s); ++i) {
    for (const auto& [name, timeline] : task.excitation) sim.excitations().set(name, timeline.at(sim.time_s()));
    sim.step(task.dt_s);
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < model().strands.size(); ++i)
    if (model().strands[i].name.size() > 6 && model().strands[i].name.compare(model().strands[i].name.size() - 6, 6, "_limit") == 0)
      out.push_back(sim.strand_forces_N()[i]);
  return out;
}

TEST(JawTasks, HeadRotationWidensTheGapeToTheClosersMaximalLength) {
  // Paper: 50 mm (text) / 51 mm (caption) with the head 15° back vs 35-38 mm upright; acceptance ±2 mm.
  // With the head back the hyoid stays with the sternum while the chin turns up, so the openers start longer and
  // open the jaw until the closers reach their maximal length l_max (measured 50.4 mm; 59.3 mm without the
  // length limits, whose tendon stiffness comes from Zajac's 3.3 % tendon strain, not from this target).
  // Upright the openers' force-length window ends the opening first and every limit is slack.
  const std::vector<TaskSample> up = run("wide_gape"), back = run("wide_gape_head15");
  EXPECT_GT(back.back().gap_m, 48e-3);
  EXPECT_LT(back.back().gap_m, 53e-3);
  double max_gap = 0.0;
  for (const TaskSample& x : back) max_gap = std::max(max_gap, x.gap_m);
  EXPECT_LT(max_gap, 53e-3);  // no overshoot past the limit
  const double lowering_m = at(back, 0.3).larynx_world_m.z() - back.back().larynx_world_m.z();
  EXPECT_GT(lowering_m, 0.5e-3);
  EXPECT_LT(lowering_m, 2e-3);
  EXPECT_LT(back.back().constraint_violation_m, 1e-4);
  const std::vector<double> upright_N = closer_limit_forces_N("wide_gape"), back_N = closer_limit_forces_N("wide_gape_head15");
  ASSERT_EQ(upright_N.size(), 12u);
  EXPECT_EQ(*std::max_element(upright_N.begin(), upright_N.end()), 0.0);
  EXPECT_GT(*std::max_element(back_N.begin(), back_N.end()), 10.0);  // measured MP 53 N, AT 29 N, SM 7 N per side
}

TEST(JawTasks, SwallowRaisesTheLarynxAndMovesItForward) {
  const std::vector<TaskSample> s = run("swallow");
  const TaskSample &rest = at(s, 0.5), &peak = at(s, 1.0);
  const Eigen::Vector3d d = peak.hyoid_tip_world_m - rest.hyoid_tip_world_m;
  EXPECT_GT(d.z(), 1e-3);
  EXPECT_GT(d.y(), 1e-3);
  EXPECT_LT(d.norm(), 25e-3);  // literature excursions ~1–2 cm
  EXPECT_GT(peak.larynx_world_m.z(), rest.larynx_world_m.z());
}

TEST(JawConstraints, TmjDriftStaysBelowAMicrometreOverTenSeconds) {
  // 10 s of rest followed by an opening-closing cycle at h = 1 ms (10⁴ steps, 2·10⁴ Bullet sub-steps).
  JawSimulator sim(model());
  double worst = 0.0;
  for (int i = 0; i < 10000; ++i) {
    const double t = sim.time_s();
    sim.excitations().set("closers", t < 5.0 ? 0.0004 : (t < 7.0 ? 0.0 : 0.1));
    sim.excitations().set("openers", t >= 5.0 && t < 7.0 ? 0.5 : 0.0);
    sim.step(1e-3);
    for (int k = 0; k < 2; ++k) {
      const PlaneConstraint& p = model().planes[k];
      const double g = p.normal_skull.dot(sim.T_world_skull().inverse() * sim.point_world(p.point) - p.plane_point_skull_m);
      worst = std::max(worst, std::fabs(g));
    }
  }
  EXPECT_LT(worst, 1e-6);
}

TEST(JawConstraints, DriftBoundedOverOneHundredThousandSteps) {
  // 10⁵ steps of 0.5 ms (one Bullet step each) with the sequential-impulse solver: constraint error bounded.
  SimOptions o;
  o.solver = Solver::kSequentialImpulse;
  JawSimulator sim(model(), o);
  sim.excitations().set("closers", 0.0004);
  double worst = 0.0;
  for (int i = 0; i < 100000; ++i) {
    sim.step(0.5e-3);
    if (i % 100 == 0) worst = std::max(worst, sim.constraint_violation_m());
  }
  EXPECT_LT(worst, 1e-5);
  EXPECT_LT(sim.constraint_violation_m(), 1e-5);
}

TEST(JawConstraints, SymmetricDriveKeepsTheJawMidSagittal) {
  // Openers switched from 0 to 60 % at once throw the jaw open at ~1.7 m/s into the closers' length limits
  // (tendon-stiff strands, up to 300 kN/m): Bullet's explicit force path needs sub-steps of 0.25 ms there (at
  // 0.5 ms it rings against the limits and loses the symmetry), as the jaw node uses for arbitrary inputs.
  for (Solver s : {Solver::kDantzig, Solver::kReferenceRK4}) {
    SimOptions o;
    o.solver = s;
    o.max_substep_s = 0.25e-3;
    JawSimulator sim(model(), o);
    sim.excitations().set("openers", 0.6);
    sim.excitations().set("hyoid_depressors", 0.2);
    const int mandible = model().body("mandible");
    for (int i = 0; i < 300; ++i) {
      sim.step(1e-3);
      EXPECT_LT(std::fabs(sim.lower_incisor_skull_m().x()), 1e-6) << solver_name(s);
    }
    // Zero yaw and roll: the mandible's rotation relative to its start is about the left-right axis.
    const Eigen::Quaterniond q0(model().bodies[mandible].T_skull_body.linear());
    const Eigen::AngleAxisd rel(sim.state().bodies[mandible].orientation * q0.inverse());
    EXPECT_GT(rel.angle(), 0.1) << solver_name(s);
    EXPECT_NEAR(std::fabs(rel.axis().x()), 1.0, 1e-6) << solver_name(s);
  }
}

TEST(JawConstraints, ReferenceConservesEnergyWithSpringsOnly) {
  // No gravity, no damping, no muscle force (drive and passive off); the hyoid, kicked, rings on its
  // springs and constraints. RK4 keeps the total energy constant up to its own dissipation on the
  // stiffest strand modes, which falls as h⁴ (≈ 2 % at 0.1 ms, ≈ 2·10⁻⁵ at 25 µs over 0.2 s).
  JawModel m = model();
  m.gravity_m_per_s2.setZero();
  for (MuscleElement& e : m.muscles) e.params.passive_fraction = 0.0;
  for (Body& b : m.bodies) b.linear_damping_per_s = b.angular_damping_per_s = 0.0;
  for (Strand& st : m.strands) st.damping_Ns_per_m = 0.0;
  SimOptions o;
  o.solver = Solver::kReferenceRK4;
  o.max_substep_s = 25e-6;
  JawSimulator sim(m, o);
  JawState st = sim.state();
  st.bodies[m.body("hyoid")].velocity_m_per_s = Eigen::Vector3d(0, 0.05, 0.08);
  sim.set_state(st);
  const double e0 = sim.mechanical_energy_J();
  ASSERT_GT(e0, 1e-5);
  double worst = 0.0;
  for (int i = 0; i < 200; ++i) {
    sim.step(1e-3);
    worst = std::max(worst, std::fabs(sim.mechanical_energy_J() - e0));
  }
  EXPECT_LT(worst, 1e-4 * e0);
}

TEST(JawConstraints, BitePlaneParallelToTheTmjPlanesStaysSolvable) {
  // Degenerate geometry (spec §12): the bite plane turned parallel to the condylar planes, closers
  // driving the incisors onto it; every solver keeps a finite state and the bite unpenetrated.
  JawModel m = model();
  for (PlaneConstraint& p : m.planes)
    if (p.name == "bite") p.normal_skull = -m.planes[0].normal_skull;
  for (Solver s : {Solver::kSequentialImpulse, Solver::kDantzig, Solver::kLemke, Solver::kReferenceRK4}) {
    SimOptions o;
    o.solver = s;
    JawSimulator sim(m, o);
    sim.excitations().set("closers", 0.2);
    for (int i = 0; i < 300; ++i) ASSERT_NO_THROW(sim.step(1e-3)) << solver_name(s);
    EXPECT_GT(sim.bite_distance_m(), -0.05e-3) << solver_name(s);
    EXPECT_LT(sim.constraint_violation_m(), 1e-4) << solver_name(s);
  }
}

TEST(ImplicitEuler, StiffAndLightExtremesStayStableAtLargeSteps) {
  // Spec §12.10: hyoid 1 g and every strand at 60 000 N/m, all muscles fully active. The linearised
  // backward Euler stays finite and bounded at 1, 5 and 10 ms; Bullet's explicit force elements need a
  // step below ≈ 2/ω (they diverge already at 1 ms).
  JawModel m = model();
  m.bodies[m.body("hyoid")].mass_kg = 0.001;
  m.bodies[m.body("hyoid")].principal_inertia_kg_m2 *= 0.1;
  for (Strand& st : m.strands) st.stiffness_N_per_m = 60000.0;
  for (double h : {1e-3, 5e-3, 10e-3}) {
    SimOptions o;
    o.solver = Solver::kImplicit;
    o.max_substep_s = h;
    JawSimulator sim(m, o);
    sim.excitations().set_all(1.0);
    double worst = 0.0;
    for (int i = 0; i < static_cast<int>(std::lround(0.5 / h)); ++i) {
      ASSERT_NO_THROW(sim.step(h)) << "h = " << h;
      worst = std::max(worst, sim.constraint_violation_m());
      ASSERT_LT(std::fabs(sim.mechanical_energy_J()), 1.0) << "h = " << h;
    }
    EXPECT_LT(worst, 1e-4) << "h = " << h;
  }
  SimOptions o;
  o.solver = Solver::kDantzig;
  o.max_substep_s = 1e-3;
  JawSimulator explicit_sim(m, o);
  explicit_sim.excitations().set_all(1.0);
  bool diverged = false;
  for (int i = 0; i < 500 && !diverged; ++i) {
    try {
      explicit_sim.step(1e-3);
      diverged = explicit_sim.constraint_violation_m() > 1e-3 || std::fabs(explicit_sim.mechanical_energy_J()) > 1.0;
    } catch (const Error&) {
      diverged = true;
    }
  }
  EXPECT_TRUE(diverged);
}

TEST(ImplicitEuler, IncisorErrorFallsWithTheStep) {
  // Spec §12.11: wide-gape incisor path against the RK4 0.1 ms reference for h = 10, 5, 2, 1, 0.5 ms;
  // the error falls about linearly with h. The largest error is in the fast opening transient just after
  // the openers switch on (t ≈ 0.35 s), where 10-0.5 ms is not yet the asymptotic range.
  JawTask task = load_jaw_task(jaw_data_dir() / "tasks" / "wide_gape.yaml");
  task.sample_rate_Hz = 100.0;
  JawTask ref = task;
  ref.dt_s = 1e-4;
  ref.options.solver = Solver::kReferenceRK4;
  ref.options.max_substep_s = 1e-4;
  const std::vector<TaskSample> r = run_jaw_task(model(), ref);
  const std::vector<double> hs = {10e-3, 5e-3, 2e-3, 1e-3, 0.5e-3};
  std::vector<double> err;
  for (double h : hs) {
    JawTask t = task;
    t.dt_s = h;
    t.options.solver = Solver::kImplicit;
    t.options.max_substep_s = h;
    const std::vector<TaskSample> s = run_jaw_task(model(), t);
    double e = 0.0;
    for (std::size_t i = 0; i < std::min(s.size(), r.size()); ++i)
      e = std::max(e, (s[i].incisor_skull_m - r[i].incisor_skull_m).norm());
    err.push_back(e);
  }
  // Measured: 8.2, 4.9, 2.7, 1.8, 1.1 mm (observed order 0.67 over the 20× range).
  for (std::size_t i = 1; i < err.size(); ++i) EXPECT_LT(err[i], err[i - 1]) << i;
  const double order = std::log(err.front() / err.back()) / std::log(hs.front() / hs.back());
  EXPECT_GT(order, 0.5);
  EXPECT_LT(order, 1.5);
}

TEST(JawSimulator, LinkFramesStartAtTheUrdfPosesAndTurnWithTheHead) {
  JawSimulator upright(model());
  EXPECT_TRUE(upright.T_world_link(model().body("mandible")).isApprox(Eigen::Isometry3d::Identity(), 1e-12));
  EXPECT_LT((upright.T_world_link(model().body("cricoid")).translation() - Eigen::Vector3d(0, 0.004, -0.128)).norm(), 1e-12);
  SimOptions o;
  o.head_rotation_rad = 15.0 * M_PI / 180.0;
  JawSimulator back(model(), o);
  const Eigen::Isometry3d skull_mandible =
      back.T_world_link(model().body("skull")).inverse() * back.T_world_link(model().body("mandible"));
  EXPECT_TRUE(skull_mandible.isApprox(Eigen::Isometry3d::Identity(), 1e-12));
  EXPECT_NEAR(Eigen::AngleAxisd(back.T_world_link(model().body("skull")).linear()).angle(), o.head_rotation_rad, 1e-12);
  EXPECT_TRUE(back.T_world_link(model().body("sternum")).isApprox(Eigen::Isometry3d::Identity(), 1e-12));
}

TEST(JawTasks, BadTaskFilesNameTheKey) {
  const std::string path = ::testing::TempDir() + "bad_task.yaml";
  std::ofstream(path) << "task: x\nduration_s: 1\ndt_s: 0.001\nexcitation:\n  closers: [0, 0.5, 0.1]\n";
  try {
    load_jaw_task(path);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.context().field, "excitation.closers");
    EXPECT_EQ(e.context().line, 5);
  }
  std::ofstream(path) << "task: x\nduration_s: 1\ndt_s: 0.001\nsolver: euler\nexcitation:\n  closers: [0, 0.5]\n";
  EXPECT_THROW(load_jaw_task(path), Error);
}

}  // namespace
}  // namespace tessera::rigid
