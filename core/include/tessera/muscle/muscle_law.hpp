// Straight-line muscle force laws: tension as a function of activation, length and lengthening rate.
//
// Three interchangeable laws (chosen per muscle, the "modular exchange" of Hannam et al. 2006):
//  - kPeck: the default. Normalised fibre length with a rigid tendon of length r_t·l_opt,
//      ℓ̃ = (l − r_t l_opt) / ((1 − r_t) l_opt),
//      f_L(ℓ̃) = ½(1 + cos 2πℓ̃) for 0.5 < ℓ̃ < 1.5, else 0,
//      f_P(l) = clamp((l − l_opt)/(l_max − l_opt), 0, 1),
//      F = F_max [a f_L(ℓ̃) + φ_p s_p f_P(l)] + d_m l̇
//    (spec jaw-larynx-rigid-muscle §5.2, after Peck, Langenbach & Hannam 2000, J. Biomech. 33).
//  - kZajac: the full Hill form of Zajac 1989 (Crit. Rev. Biomed. Eng. 17): Gaussian force–length
//      f_L = exp(−((ℓ̃ − 1)/0.45)²); Hill force–velocity of the normalised fibre shortening speed
//      ṽ = −l̇ / (v_max (1 − r_t) l_opt): f_V = (1 − ṽ)/(1 + ṽ/0.25) for 0 ≤ ṽ < 1 (0 beyond), and for
//      lengthening (u = −ṽ > 0) f_V = 1.4 − 0.4/(1 + u/0.08), the plateau 1.4 joined C¹ at ṽ = 0;
//      exponential passive f_PE = φ_p (exp(4(ℓ̃ − 1)/(ℓ̃_max − 1)) − 1)/(e⁴ − 1) for ℓ̃ > 1
//      (equal to φ_p at l_max, as in the Peck ramp); and
//      F = F_max [a f_L f_V + s_p f_PE] cos α + d_m l̇.
//  - kLinear: the cheap option, force–length–velocity independent: F = F_max a + k_p (l − l_opt)₊ + d_m l̇
//    with k_p = φ_p s_p F_max / (l_max − l_opt), a linear spring above the optimal length.
// s_p is a run-time passive-tension scale (1 by default; the wide-gape task reduces it for closers).
// Tension F is in newtons, positive when pulling the two attachment points together.
#pragma once

#include <string>

namespace tessera::muscle {

enum class Law { kPeck, kZajac, kLinear };

// Parses "peck", "zajac" or "linear"; throws tessera::Error naming `field` otherwise.
Law parse_law(const std::string& name, const std::string& field);
const char* law_name(Law law);

// Immutable parameters of one muscle (model side).
struct MuscleParams {
  Law law = Law::kPeck;
  double max_force_N = 0.0;        // F_max, maximum isometric active force
  double optimal_length_m = 0.0;   // l_opt, muscle–tendon length at optimal fibre length
  double max_length_m = 0.0;       // l_max > l_opt, where the Peck passive ramp saturates
  double tendon_ratio = 0.0;       // r_t ∈ [0, 1): tendon / (muscle + tendon) length
  double passive_fraction = 0.015; // φ_p: passive force at l_max as a fraction of F_max
  double damping_Ns_per_m = 0.0;   // d_m
  // Zajac option.
  double activation_time_s = 0.010;      // τ_act
  double deactivation_time_s = 0.040;    // τ_deact
  double pennation_rad = 0.0;            // α
  double max_fibre_speed_per_s = 10.0;   // v_max in optimal fibre lengths per second
};

// Tension and its partial derivatives (for implicit integrators and the finite-difference tests).
struct Tension {
  double force_N = 0.0;
  double dforce_dlength_N_per_m = 0.0;
  double dforce_drate_Ns_per_m = 0.0;
};

// Throws tessera::Error (field `field`) if the parameters are unusable (l_max ≤ l_opt, r_t ∉ [0,1), …).
void validate(const MuscleParams& p, const std::string& field);

// Tension of a muscle at activation a ∈ [0,1], length l > 0 and lengthening rate l̇ (m/s).
Tension tension(const MuscleParams& p, double activation, double length_m, double lengthening_rate_m_per_s,
                double passive_scale = 1.0);

// Activation dynamics of Zajac 1989 (first order): ȧ = (e − a)[e/τ_act + (1 − e)/τ_deact].
double activation_rate_per_s(const MuscleParams& p, double excitation, double activation);

}  // namespace tessera::muscle
