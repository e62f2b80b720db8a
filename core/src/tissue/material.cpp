#include "tessera/tissue/material.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "tessera/common/error.hpp"

namespace tessera::tissue {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d s;
  s << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return s;
}

Eigen::Matrix3d cofactor(const Eigen::Matrix3d& F) {
  Eigen::Matrix3d H;
  H.col(0) = F.col(1).cross(F.col(2));
  H.col(1) = F.col(2).cross(F.col(0));
  H.col(2) = F.col(0).cross(F.col(1));
  return H;
}

Eigen::Map<const Eigen::Matrix<double, 9, 1>> vec(const Eigen::Matrix3d& A) {
  return Eigen::Map<const Eigen::Matrix<double, 9, 1>>(A.data());
}

// Derivatives of Ψ(I₁, J) for the hyperelastic laws.
struct InvariantDerivs {
  double W = 0, W1 = 0, WJ = 0, W11 = 0, W1J = 0, WJJ = 0;
};

InvariantDerivs invariant_derivs(const Material& m, double I1, double J) {
  InvariantDerivs d;
  const double mu = m.mu_Pa(), lambda = m.lambda_Pa();
  if (m.law == MaterialLaw::kNeoHookean) {
    const double lnJ = std::log(J);
    d.W = 0.5 * mu * (I1 - 3.0) - mu * lnJ + 0.5 * lambda * lnJ * lnJ;
    d.W1 = 0.5 * mu;
    d.WJ = (lambda * lnJ - mu) / J;
    d.WJJ = (lambda + mu - lambda * lnJ) / (J * J);
    return d;
  }
  // Yeoh-type: Ψ(Ī₁, J) with Ī₁ = I₁ J^(−2/3); chain rule to (I₁, J).
  const double kappa = lambda + 2.0 * mu / 3.0;
  const double Jm23 = std::pow(J, -2.0 / 3.0);
  const double I1b = I1 * Jm23;
  const double y = I1b - 3.0;
  const double P1 = m.c1_Pa + 2.0 * m.c2_Pa * y, P11 = 2.0 * m.c2_Pa;
  const double PJ = kappa * (J - 1.0), PJJ = kappa;
  const double dIb_dJ = -2.0 / 3.0 * I1b / J;           // ∂Ī₁/∂J
  const double d2Ib_dJ2 = 10.0 / 9.0 * I1b / (J * J);   // ∂²Ī₁/∂J²
  const double d2Ib_dI1dJ = -2.0 / 3.0 * Jm23 / J;      // ∂²Ī₁/∂I₁∂J
  d.W = m.c1_Pa * y + m.c2_Pa * y * y + 0.5 * kappa * (J - 1.0) * (J - 1.0);
  d.W1 = P1 * Jm23;
  d.WJ = P1 * dIb_dJ + PJ;
  d.W11 = P11 * Jm23 * Jm23;
  d.W1J = P11 * Jm23 * dIb_dJ + P1 * d2Ib_dI1dJ;
  d.WJJ = P11 * dIb_dJ * dIb_dJ + P1 * d2Ib_dJ2 + PJJ;
  return d;
}

// dP for the corotational law at F = R S in direction dF.
Eigen::Matrix3d corotational_dP(const Material& m, const Eigen::Matrix3d& F, const Eigen::Matrix3d& R,
                                const Eigen::Matrix3d& dF) {
  const double mu = m.mu_Pa(), lambda = m.lambda_Pa();
  const Eigen::Matrix3d RtdF = R.transpose() * dF;
  if (m.tangent == CorotationalTangent::kWarped) {
    // dP = R (2μ sym(RᵀdF) + λ tr(RᵀdF) I)
    return R * (mu * (RtdF + RtdF.transpose()) + lambda * RtdF.trace() * Eigen::Matrix3d::Identity());
  }
  // dP = 2μ(dF − dR) + λ tr(RᵀdF) R + λ tr(S − I) dR, dR = R [w]×, (tr S I − S) w = axial(RᵀdF − dFᵀR).
  const Eigen::Matrix3d S = R.transpose() * F;
  const Eigen::Matrix3d A = RtdF - RtdF.transpose();
  const Eigen::Vector3d a(A(2, 1), A(0, 2), A(1, 0));
  const Eigen::Matrix3d G = S.trace() * Eigen::Matrix3d::Identity() - S;
  const Eigen::Vector3d w = G.fullPivLu().solve(a);
  const Eigen::Matrix3d dR = R * skew(w);
  return 2.0 * mu * (dF - dR) + lambda * RtdF.trace() * R + lambda * (S.trace() - 3.0) * dR;
}

}  // namespace

double Material::mu_Pa() const {
  if (law == MaterialLaw::kYeoh) return 2.0 * c1_Pa;
  return young_modulus_Pa / (2.0 * (1.0 + poisson_ratio));
}

double Material::lambda_Pa() const {
  if (law == MaterialLaw::kYeoh) {
    const double mu = mu_Pa();
    const double kappa = 2.0 * mu * (1.0 + poisson_ratio) / (3.0 * (1.0 - 2.0 * poisson_ratio));
    return kappa - 2.0 * mu / 3.0;
  }
  return young_modulus_Pa * poisson_ratio / ((1.0 + poisson_ratio) * (1.0 - 2.0 * poisson_ratio));
}

void Material::validate() const {
  if (!(poisson_ratio >= 0.0 && poisson_ratio < 0.5))
    throw Error("poisson_ratio must be in [0, 0.5)", {"", 0, "poisson_ratio", -1});
  if (law == MaterialLaw::kYeoh) {
    if (!(c1_Pa > 0.0) || !(c2_Pa >= 0.0) || !std::isfinite(c1_Pa + c2_Pa))
      throw Error("yeoh needs c1_Pa > 0 and c2_Pa >= 0", {"", 0, "c1_Pa", -1});
  } else if (!(young_modulus_Pa > 0.0) || !std::isfinite(young_modulus_Pa)) {
    throw Error("young_modulus_Pa must be positive and finite", {"", 0, "young_modulus_Pa", -1});
  }
}

std::string material_law_name(MaterialLaw law) {
  switch (law) {
    case MaterialLaw::kLinear: return "linear";
    case MaterialLaw::kCorotational: return "corotational";
    case MaterialLaw::kNeoHookean: return "neo_hookean";
    case MaterialLaw::kYeoh: return "yeoh";
  }
  return "";
}

Eigen::Matrix3d polar_rotation(const Eigen::Matrix3d& F) {
  const double scale = F.squaredNorm() / 3.0;
  const double det = F.determinant();
  if (det > 1e-6 * scale * std::sqrt(scale)) {
    Eigen::Matrix3d X = F;
    bool scaled = true;
    for (int k = 0; k < 30; ++k) {
      const Eigen::Matrix3d H = cofactor(X);  // X⁻ᵀ = cof(X) / det X
      const double d = X.col(0).dot(H.col(0));
      const double zeta = scaled ? std::cbrt(1.0 / d) : 1.0;
      const Eigen::Matrix3d Xn = 0.5 * (zeta * X + H / (zeta * d));
      const double change = (Xn - X).squaredNorm();
      X = Xn;
      // The iteration converges quadratically: the error of X is now of order ‖ΔX‖², i.e. `change`.
      if (change < 1e-20) return X;
      // Close to R the unscaled iteration is already quadratic; scaling then only costs a cube root.
      if (change < 1e-6) scaled = false;
    }
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(F, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU();
  if ((U * svd.matrixV().transpose()).determinant() < 0.0) U.col(2) = -U.col(2);  // index 2: smallest σ
  return U * svd.matrixV().transpose();
}

void polar_decomposition(const Eigen::Matrix3d& F, Eigen::Matrix3d& R, Eigen::Matrix3d& S) {
  R = polar_rotation(F);
  const Eigen::Matrix3d RtF = R.transpose() * F;
  S = 0.5 * (RtF + RtF.transpose());
}

StressResult stress(const Material& m, const Eigen::Matrix3d& F) {
  StressResult r;
  r.R.setIdentity();
  const double mu = m.mu_Pa(), lambda = m.lambda_Pa();
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  switch (m.law) {
    case MaterialLaw::kLinear: {
      const Eigen::Matrix3d eps = 0.5 * (F + F.transpose()) - I;
      r.P = 2.0 * mu * eps + lambda * eps.trace() * I;
      r.energy_density = mu * eps.squaredNorm() + 0.5 * lambda * eps.trace() * eps.trace();
      return r;
    }
    case MaterialLaw::kCorotational: {
      Eigen::Matrix3d S;
      polar_decomposition(F, r.R, S);
      const Eigen::Matrix3d E = S - I;
      r.P = r.R * (2.0 * mu * E + lambda * E.trace() * I);
      r.energy_density = mu * E.squaredNorm() + 0.5 * lambda * E.trace() * E.trace();
      return r;
    }
    case MaterialLaw::kNeoHookean:
    case MaterialLaw::kYeoh: {
      const double J = F.determinant();
      if (!(J > 0.0)) {
        r.valid = false;
        r.P.setZero();
        return r;
      }
      const InvariantDerivs d = invariant_derivs(m, F.squaredNorm(), J);
      r.P = 2.0 * d.W1 * F + d.WJ * cofactor(F);
      r.energy_density = d.W;
      return r;
    }
  }
  return r;
}

Tangent9 tangent(const Material& m, const Eigen::Matrix3d& F, const Eigen::Matrix3d& R) {
  Tangent9 T;
  switch (m.law) {
    case MaterialLaw::kLinear:
    case MaterialLaw::kCorotational:
      for (int k = 0; k < 9; ++k) {
        Eigen::Matrix3d dF = Eigen::Matrix3d::Zero();
        dF(k % 3, k / 3) = 1.0;
        const Eigen::Matrix3d dP =
            m.law == MaterialLaw::kLinear
                ? Eigen::Matrix3d(m.mu_Pa() * (dF + dF.transpose()) + m.lambda_Pa() * dF.trace() * Eigen::Matrix3d::Identity())
                : corotational_dP(m, F, R, dF);
        T.col(k) = vec(dP);
      }
      return T;
    case MaterialLaw::kNeoHookean:
    case MaterialLaw::kYeoh: {
      // T = 2W₁ I + 4W₁₁ f fᵀ + 2W₁J (f hᵀ + h fᵀ) + W_JJ h hᵀ + W_J ∂vec(H)/∂vec(F), f = vec F, h = vec cof F,
      // with dh₀ = [f₁]× df₂ − [f₂]× df₁ and cyclic (columns of the cofactor are cross products).
      const double J = F.determinant();
      const InvariantDerivs d = invariant_derivs(m, F.squaredNorm(), J);
      const Eigen::Matrix3d H = cofactor(F);
      const Eigen::Matrix<double, 9, 1> f = vec(F), h = vec(H);
      T = 2.0 * d.W1 * Tangent9::Identity() + 4.0 * d.W11 * f * f.transpose() +
          2.0 * d.W1J * (f * h.transpose() + h * f.transpose()) + d.WJJ * h * h.transpose();
      Tangent9 KH = Tangent9::Zero();
      KH.block<3, 3>(0, 3) = -skew(F.col(2));
      KH.block<3, 3>(0, 6) = skew(F.col(1));
      KH.block<3, 3>(3, 0) = skew(F.col(2));
      KH.block<3, 3>(3, 6) = -skew(F.col(0));
      KH.block<3, 3>(6, 0) = -skew(F.col(1));
      KH.block<3, 3>(6, 3) = skew(F.col(0));
      T += d.WJ * KH;
      return T;
    }
  }
  return T;
}

}  // namespace tessera::tissue
