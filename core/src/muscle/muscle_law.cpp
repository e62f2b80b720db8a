#include "tessera/muscle/muscle_law.hpp"

#include <cmath>

#include "tessera/common/error.hpp"

namespace tessera::muscle {
namespace {

constexpr double kPi = 3.14159265358979323846;

[[noreturn]] void fail(const std::string& field, const std::string& message) {
  ErrorContext c;
  c.field = field;
  throw Error(message, c);
}

// Normalised fibre length with a rigid tendon (spec §5.2) and its derivative d ℓ̃ / d l.
struct FibreLength {
  double value, per_m;
};
FibreLength fibre_length(const MuscleParams& p, double length_m) {
  const double fibre_opt_m = (1.0 - p.tendon_ratio) * p.optimal_length_m;
  return {(length_m - p.tendon_ratio * p.optimal_length_m) / fibre_opt_m, 1.0 / fibre_opt_m};
}

Tension peck(const MuscleParams& p, double a, double l, double /*rate*/, double s) {
  Tension t;
  const FibreLength fl = fibre_length(p, l);
  if (fl.value > 0.5 && fl.value < 1.5) {
    t.force_N += p.max_force_N * a * 0.5 * (1.0 + std::cos(2.0 * kPi * fl.value));
    t.dforce_dlength_N_per_m += -p.max_force_N * a * kPi * std::sin(2.0 * kPi * fl.value) * fl.per_m;
  }
  const double span_m = p.max_length_m - p.optimal_length_m;
  const double passive_N = p.passive_fraction * s * p.max_force_N;
  if (l >= p.max_length_m) {
    t.force_N += passive_N;
  } else if (l > p.optimal_length_m) {
    t.force_N += passive_N * (l - p.optimal_length_m) / span_m;
    t.dforce_dlength_N_per_m += passive_N / span_m;
  }
  return t;
}

Tension zajac(const MuscleParams& p, double a, double l, double rate, double s) {
  const FibreLength fl = fibre_length(p, l);
  // Gaussian active force–length.
  constexpr double kWidth = 0.45;
  const double x = (fl.value - 1.0) / kWidth;
  const double f_l = std::exp(-x * x);
  const double df_l = f_l * (-2.0 * x / kWidth) * fl.per_m;
  // Hill force–velocity; ṽ = fibre shortening speed / v_max.
  const double v_scale = p.max_fibre_speed_per_s * (1.0 - p.tendon_ratio) * p.optimal_length_m;
  const double v = -rate / v_scale;
  double f_v, df_v_dv;
  if (v >= 1.0) {
    f_v = 0.0, df_v_dv = 0.0;
  } else if (v >= 0.0) {
    const double den = 1.0 + v / 0.25;
    f_v = (1.0 - v) / den;
    df_v_dv = (-den - (1.0 - v) / 0.25) / (den * den);
  } else {
    const double u = -v, den = 1.0 + u / 0.08;
    f_v = 1.4 - 0.4 / den;
    df_v_dv = -(0.4 / 0.08) / (den * den);  // d/dv = −d/du
  }
  const double df_v = df_v_dv * (-1.0 / v_scale);
  // Exponential passive element, φ_p at l_max.
  constexpr double kShape = 4.0;
  const double max_fibre = fibre_length(p, p.max_length_m).value;
  double f_pe = 0.0, df_pe = 0.0;
  if (fl.value > 1.0) {
    const double k = kShape / (max_fibre - 1.0);
    const double e = std::exp(k * (fl.value - 1.0));
    const double norm = p.passive_fraction * s / (std::exp(kShape) - 1.0);
    f_pe = norm * (e - 1.0);
    df_pe = norm * e * k * fl.per_m;
  }
  const double c = std::cos(p.pennation_rad) * p.max_force_N;
  Tension t;
  t.force_N = c * (a * f_l * f_v + f_pe);
  t.dforce_dlength_N_per_m = c * (a * df_l * f_v + df_pe);
  t.dforce_drate_Ns_per_m = c * a * f_l * df_v;
  return t;
}

Tension linear(const MuscleParams& p, double a, double l, double /*rate*/, double s) {
  Tension t;
  t.force_N = p.max_force_N * a;
  if (l > p.optimal_length_m) {
    const double k = p.passive_fraction * s * p.max_force_N / (p.max_length_m - p.optimal_length_m);
    t.force_N += k * (l - p.optimal_length_m);
    t.dforce_dlength_N_per_m = k;
  }
  return t;
}

}  // namespace

Law parse_law(const std::string& name, const std::string& field) {
  if (name == "peck") return Law::kPeck;
  if (name == "zajac") return Law::kZajac;
  if (name == "linear") return Law::kLinear;
  fail(field, "'" + name + "' is not one of: peck, zajac, linear");
}

const char* law_name(Law law) {
  switch (law) {
    case Law::kPeck: return "peck";
    case Law::kZajac: return "zajac";
    case Law::kLinear: return "linear";
  }
  return "peck";
}

void validate(const MuscleParams& p, const std::string& field) {
  auto finite_pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!(std::isfinite(p.max_force_N) && p.max_force_N >= 0.0)) fail(field + ".max_force_N", "must be ≥ 0");
  if (!finite_pos(p.optimal_length_m)) fail(field + ".optimal_length_m", "must be > 0");
  if (!(std::isfinite(p.max_length_m) && p.max_length_m > p.optimal_length_m))
    fail(field + ".max_length_m", "must exceed optimal_length_m");
  if (!(p.tendon_ratio >= 0.0 && p.tendon_ratio < 1.0)) fail(field + ".tendon_ratio", "must lie in [0, 1)");
  if (!(p.passive_fraction >= 0.0 && std::isfinite(p.passive_fraction)))
    fail(field + ".passive_fraction", "must be ≥ 0");
  if (!(p.damping_Ns_per_m >= 0.0 && std::isfinite(p.damping_Ns_per_m))) fail(field + ".damping_Ns_per_m", "must be ≥ 0");
  if (!finite_pos(p.activation_time_s)) fail(field + ".activation_time_s", "must be > 0");
  if (!finite_pos(p.deactivation_time_s)) fail(field + ".deactivation_time_s", "must be > 0");
  if (!(std::fabs(p.pennation_rad) < kPi / 2)) fail(field + ".pennation_rad", "must lie in (−π/2, π/2)");
  if (!finite_pos(p.max_fibre_speed_per_s)) fail(field + ".max_fibre_speed_per_s", "must be > 0");
}

Tension tension(const MuscleParams& p, double activation, double length_m, double lengthening_rate_m_per_s,
                double passive_scale) {
  Tension t;
  switch (p.law) {
    case Law::kPeck: t = peck(p, activation, length_m, lengthening_rate_m_per_s, passive_scale); break;
    case Law::kZajac: t = zajac(p, activation, length_m, lengthening_rate_m_per_s, passive_scale); break;
    case Law::kLinear: t = linear(p, activation, length_m, lengthening_rate_m_per_s, passive_scale); break;
  }
  t.force_N += p.damping_Ns_per_m * lengthening_rate_m_per_s;
  t.dforce_drate_Ns_per_m += p.damping_Ns_per_m;
  return t;
}

double activation_rate_per_s(const MuscleParams& p, double excitation, double activation) {
  return (excitation - activation) *
         (excitation / p.activation_time_s + (1.0 - excitation) / p.deactivation_time_s);
}

}  // namespace tessera::muscle
