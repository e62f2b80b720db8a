// Isotropic elastic laws of the tissue FEM, as functions of the deformation gradient F.
//
// Each law gives the strain-energy density Ψ(F) [J/m³], the first Piola–Kirchhoff stress
// P = ∂Ψ/∂F [Pa] and the tangent T = ∂vec(P)/∂vec(F) (9×9, vec = column-major). Element forces are
// f_a = −V P ∇N_a and the element stiffness is K_ab = V Σ ∇N_a,j T_(ij),(kl) ∇N_b,l.
//   linear        small strain ε = sym(F − I): Ψ = μ ε:ε + λ/2 tr²ε (the tongue paper's LSD);
//   corotational  F = R S (polar decomposition with reflection fix): Ψ = μ‖S − I‖² + λ/2 tr²(S − I),
//                 P = R (2μ(S − I) + λ tr(S − I) I) — the stiffness-warped force of Müller & Gross,
//                 "Interactive virtual materials", GI 2004 (the paper's WRP). Tangent: "warped"
//                 (dR/dF neglected, T = R C Rᵀ, what eq. 3 of the tongue paper uses) or "consistent"
//                 (with dR/dF: McAdams et al., "Efficient elasticity for character skinning", 2011);
//   neo_hookean   compressible Neo-Hookean (Bonet & Wood, Nonlinear Continuum Mechanics, eq. 6.27):
//                 Ψ = μ/2 (I₁ − 3) − μ ln J + λ/2 ln² J;
//   yeoh          the tongue reference's two-constant law (spec tongue-fem-stiffness-warping §4):
//                 Ψ = C₁(Ī₁ − 3) + C₂(Ī₁ − 3)² + κ/2 (J − 1)², Ī₁ = J^(−2/3) I₁, κ = 2μ₀(1+ν)/(3(1−2ν)),
//                 μ₀ = 2C₁.
// The hyperelastic laws are undefined for J ≤ 0: their functions report it (valid = false).
#pragma once

#include <Eigen/Core>
#include <string>

namespace tessera::tissue {

enum class MaterialLaw { kLinear, kCorotational, kNeoHookean, kYeoh };
enum class CorotationalTangent { kWarped, kConsistent };

struct Material {
  MaterialLaw law = MaterialLaw::kCorotational;
  double young_modulus_Pa = 1e4;  // linear, corotational, neo_hookean
  double poisson_ratio = 0.45;    // all laws, in [0, 0.5)
  double c1_Pa = 0.0;             // yeoh
  double c2_Pa = 0.0;             // yeoh
  CorotationalTangent tangent = CorotationalTangent::kWarped;

  // Lamé constants: λ = Eν/((1+ν)(1−2ν)), μ = E/(2(1+ν)); for yeoh μ = 2C₁ and λ from κ = λ + 2μ/3.
  double lambda_Pa() const;
  double mu_Pa() const;
  // Throws Error if a constant is out of range.
  void validate() const;
};

std::string material_law_name(MaterialLaw law);

using Tangent9 = Eigen::Matrix<double, 9, 9>;

struct StressResult {
  bool valid = true;            // false if J ≤ 0 for a hyperelastic law
  double energy_density = 0.0;  // Ψ [J/m³]
  Eigen::Matrix3d P;            // first Piola–Kirchhoff stress [Pa]
  Eigen::Matrix3d R;            // polar rotation (corotational), identity otherwise
};

// Polar decomposition F = R S, det R = +1. For well-conditioned det F > 0 by Higham's Newton
// iteration with determinant scaling, X ← ½(ζX + ζ⁻¹X⁻ᵀ), ζ = |det X|^(−1/3) (Higham, "Computing the
// polar decomposition — with applications", SIAM J. Sci. Stat. Comput. 7, 1986; Byers & Xu 2008),
// which converges quadratically to machine precision; otherwise (inverted or nearly flat elements) by
// SVD with the reflection fix: if det(U Vᵀ) < 0 the column of U of the smallest singular value is
// negated, so det R = +1 also for inverted elements (S then has a negative eigenvalue).
Eigen::Matrix3d polar_rotation(const Eigen::Matrix3d& F);
void polar_decomposition(const Eigen::Matrix3d& F, Eigen::Matrix3d& R, Eigen::Matrix3d& S);

StressResult stress(const Material& m, const Eigen::Matrix3d& F);
// ∂vec(P)/∂vec(F) at F (for corotational with the tangent chosen in `m`). `R` from stress().
Tangent9 tangent(const Material& m, const Eigen::Matrix3d& F, const Eigen::Matrix3d& R);

}  // namespace tessera::tissue
