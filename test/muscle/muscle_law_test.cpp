#include "tessera/muscle/muscle_law.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "tessera/common/error.hpp"
#include "tessera/muscle/excitation.hpp"

namespace tessera::muscle {
namespace {

// Anterior temporalis of the spec's Table 5.3 (F_max 158 N, r_t 0.50, l_max/l_opt 1.27, l_opt 75.5 mm).
MuscleParams anterior_temporalis(Law law) {
  MuscleParams p;
  p.law = law;
  p.max_force_N = 158.0;
  p.optimal_length_m = 0.0755;
  p.max_length_m = 1.27 * 0.0755;
  p.tendon_ratio = 0.5;
  p.passive_fraction = 0.015;
  p.damping_Ns_per_m = 0.3;
  return p;
}

TEST(PeckLaw, FullActivationAtOptimalLengthGivesMaxForce) {
  MuscleParams p = anterior_temporalis(Law::kPeck);
  p.damping_Ns_per_m = 0.0;
  EXPECT_NEAR(tension(p, 1.0, p.optimal_length_m, 0.0).force_N, 158.0, 1e-12);
  EXPECT_NEAR(tension(p, 0.3, p.optimal_length_m, 0.0).force_N, 0.3 * 158.0, 1e-12);
}

TEST(PeckLaw, ActiveWindowAndPassiveRamp) {
  MuscleParams p = anterior_temporalis(Law::kPeck);
  p.damping_Ns_per_m = 0.0;
  // ℓ̃ = 0.5 at l = (r_t + 0.5 (1 − r_t)) l_opt = 0.75 l_opt: outside the open window, no passive below l_opt.
  EXPECT_EQ(tension(p, 1.0, 0.75 * p.optimal_length_m, 0.0).force_N, 0.0);
  EXPECT_EQ(tension(p, 1.0, 0.70 * p.optimal_length_m, 0.0).force_N, 0.0);
  // ℓ̃ = 0.75 → f_L = ½(1 + cos 1.5π) = 0.5.
  EXPECT_NEAR(tension(p, 1.0, 0.875 * p.optimal_length_m, 0.0).force_N, 79.0, 1e-9);
  // Above l_max: active window ended at ℓ̃ = 1.5 (l = 1.25 l_opt), passive saturated at φ_p F_max.
  EXPECT_NEAR(tension(p, 1.0, 1.30 * p.optimal_length_m, 0.0).force_N, 0.015 * 158.0, 1e-12);
  EXPECT_NEAR(tension(p, 0.0, 2.0 * p.optimal_length_m, 0.0).force_N, 0.015 * 158.0, 1e-12);
  // Halfway up the passive ramp with the passive scale at 0.5: ¼ φ_p F_max.
  const double mid = 0.5 * (p.optimal_length_m + p.max_length_m);
  EXPECT_NEAR(tension(p, 0.0, mid, 0.0, 0.5).force_N, 0.25 * 0.015 * 158.0, 1e-12);
}

// Central differences of the force against the analytic partials, at points away from the kinks.
void check_derivatives(const MuscleParams& p, double a, double l, double rate) {
  const Tension t = tension(p, a, l, rate);
  const double hl = 1e-7 * l, hr = 1e-6;
  const double dl = (tension(p, a, l + hl, rate).force_N - tension(p, a, l - hl, rate).force_N) / (2 * hl);
  const double dr = (tension(p, a, l, rate + hr).force_N - tension(p, a, l, rate - hr).force_N) / (2 * hr);
  EXPECT_NEAR(t.dforce_dlength_N_per_m, dl, 1e-6 * std::max(1.0, std::fabs(dl))) << law_name(p.law) << " l=" << l;
  EXPECT_NEAR(t.dforce_drate_Ns_per_m, dr, 1e-6 * std::max(1.0, std::fabs(dr))) << law_name(p.law) << " rate=" << rate;
}

TEST(MuscleLaws, DerivativesMatchFiniteDifferences) {
  for (Law law : {Law::kPeck, Law::kZajac, Law::kLinear}) {
    const MuscleParams p = anterior_temporalis(law);
    for (double f : {0.82, 0.95, 1.07, 1.2, 1.4})
      for (double rate : {-0.05, 0.0002, 0.04}) check_derivatives(p, 0.6, f * p.optimal_length_m, rate);
  }
}

TEST(ZajacLaw, IsometricAndVelocityLimits) {
  MuscleParams p = anterior_temporalis(Law::kZajac);
  p.damping_Ns_per_m = 0.0;
  EXPECT_NEAR(tension(p, 1.0, p.optimal_length_m, 0.0).force_N, 158.0, 1e-9);
  // Shortening at v_max: no active force; fast lengthening approaches the 1.4 plateau.
  const double v_max = 10.0 * 0.5 * p.optimal_length_m;
  EXPECT_NEAR(tension(p, 1.0, p.optimal_length_m, -v_max).force_N, 0.0, 1e-9);
  EXPECT_NEAR(tension(p, 1.0, p.optimal_length_m, 1e3 * v_max).force_N, 1.4 * 158.0, 0.01);
  // Passive element equals φ_p F_max at l_max.
  EXPECT_NEAR(tension(p, 0.0, p.max_length_m, 0.0).force_N, 0.015 * 158.0, 1e-9);
  // Pennation scales the whole tension by cos α.
  p.pennation_rad = 0.5;
  EXPECT_NEAR(tension(p, 1.0, p.optimal_length_m, 0.0).force_N, 158.0 * std::cos(0.5), 1e-9);
}

TEST(ZajacLaw, ActivationDynamicsTimeConstants) {
  const MuscleParams p = anterior_temporalis(Law::kZajac);
  // Full excitation from rest: ȧ = (1 − a)/τ_act, so a(t) = 1 − exp(−t/τ_act).
  double a = 0.0;
  const double h = 1e-5;
  for (int i = 0; i < 1000; ++i) {  // 10 ms with RK2
    const double k1 = activation_rate_per_s(p, 1.0, a);
    a += h * activation_rate_per_s(p, 1.0, a + 0.5 * h * k1);
  }
  EXPECT_NEAR(a, 1.0 - std::exp(-1.0), 1e-6);
  // Zero excitation from full: ȧ = −a/τ_deact.
  EXPECT_NEAR(activation_rate_per_s(p, 0.0, 0.8), -0.8 / 0.040, 1e-12);
}

TEST(MuscleParams, ValidationNamesTheField) {
  MuscleParams p = anterior_temporalis(Law::kPeck);
  p.max_length_m = 0.5 * p.optimal_length_m;
  try {
    validate(p, "muscles.l_AT");
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.context().field, "muscles.l_AT.max_length_m");
  }
  EXPECT_THROW(parse_law("hill", "muscles.l_AT.law"), Error);
  EXPECT_EQ(parse_law("zajac", "x"), Law::kZajac);
}

TEST(Timeline, InterpolatesShiftsAndStretches) {
  const Timeline t({{0.0, 0.0}, {0.1, 1.0}, {0.6, 1.0}, {0.7, 0.2}}, "probe");
  EXPECT_DOUBLE_EQ(t.at(-1.0), 0.0);
  EXPECT_DOUBLE_EQ(t.at(0.05), 0.5);
  EXPECT_DOUBLE_EQ(t.at(0.3), 1.0);
  EXPECT_NEAR(t.at(0.65), 0.6, 1e-12);
  EXPECT_DOUBLE_EQ(t.at(5.0), 0.2);
  EXPECT_NEAR(t.shifted(0.2).at(0.25), 0.5, 1e-12);
  EXPECT_NEAR(t.stretched(2.0, 0.0).at(0.1), 0.5, 1e-12);
  try {
    Timeline({{0.0, 0.0}, {0.2, 1.5}}, "probe");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.context().element, 1);
  }
  EXPECT_THROW(Timeline({{0.3, 0.0}, {0.2, 0.5}}, "probe"), Error);
}

TEST(Excitations, MuscleAndGroupNames) {
  Excitations ex({"l_AT", "r_AT", "l_AD"}, {{"AT", {0, 1}}, {"openers", {2}}});
  ex.set("AT", 0.5);
  ex.set("l_AD", 0.25);
  EXPECT_DOUBLE_EQ(ex.values()[0], 0.5);
  EXPECT_DOUBLE_EQ(ex.values()[1], 0.5);
  EXPECT_DOUBLE_EQ(ex.values()[2], 0.25);
  ex.set("openers", 1.0);
  EXPECT_DOUBLE_EQ(ex.values()[2], 1.0);
  EXPECT_THROW(ex.set("masseter", 0.1), Error);
  EXPECT_THROW(ex.set("AT", 1.1), Error);
  EXPECT_THROW(Excitations({"a"}, {{"g", {3}}}), Error);
}

TEST(Excitations, NamedVectorIsAllOrNothing) {
  Excitations ex({"l_AT", "r_AT", "l_AD"}, {{"AT", {0, 1}}, {"openers", {2}}});
  ex.set({"AT", "r_AT", "openers"}, {0.5, 0.75, 0.25});  // later names override earlier ones
  EXPECT_DOUBLE_EQ(ex.values()[0], 0.5);
  EXPECT_DOUBLE_EQ(ex.values()[1], 0.75);
  EXPECT_DOUBLE_EQ(ex.values()[2], 0.25);
  const Eigen::VectorXd before = ex.values();
  const std::vector<std::pair<std::vector<std::string>, std::vector<double>>> bad = {
      {{"AT", "masseter"}, {0.1, 0.2}},       // unknown name, element 1
      {{"AT", "openers"}, {0.1, std::nan("")}},  // not a number, element 1
      {{"AT", "openers"}, {0.1, 1.5}},        // outside [0, 1], element 1
  };
  for (const auto& [names, values] : bad) {
    try {
      ex.set(names, values);
      ADD_FAILURE() << "expected an Error";
    } catch (const Error& e) {
      EXPECT_EQ(e.context().element, 1);
      EXPECT_EQ(e.context().field, names[1]);
    }
    EXPECT_EQ(ex.values(), before) << "a rejected vector changed nothing";
  }
  EXPECT_THROW(ex.set({"AT"}, {0.1, 0.2}), Error);  // size mismatch
  EXPECT_EQ(ex.values(), before);
}

}  // namespace
}  // namespace tessera::muscle
