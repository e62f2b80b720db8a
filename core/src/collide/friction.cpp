#include "tessera/collide/friction.hpp"

#include <cmath>
#include <string>

#include "tessera/common/error.hpp"

namespace tessera::collide {

FrictionState make_friction_state(int num_nodes) {
  if (num_nodes < 0) throw Error("negative node count", {"", 0, "num_nodes", -1});
  FrictionState s;
  s.tangential_force_N.setZero(3, num_nodes);
  s.work_density_J_m2.setZero(num_nodes);
  s.slipping.assign(num_nodes, 0);
  return s;
}

void step_coulomb_friction(const CoulombFrictionModel& model, const Eigen::Matrix3Xd& normal,
                           const Eigen::VectorXd& normal_force_N, const Eigen::Matrix3Xd& slip_increment_m,
                           const Eigen::VectorXd& area_m2, FrictionState* state) {
  if (!(model.friction_coefficient >= 0.0) || !std::isfinite(model.friction_coefficient))
    throw Error("friction coefficient must be finite and >= 0", {"", 0, "friction_coefficient", -1});
  if (!(model.tangential_stiffness_N_m > 0.0) || !std::isfinite(model.tangential_stiffness_N_m))
    throw Error("tangential stiffness must be finite and > 0", {"", 0, "tangential_stiffness_N_m", -1});
  const long n = state->tangential_force_N.cols();
  if (normal.cols() != n || normal_force_N.size() != n || slip_increment_m.cols() != n || area_m2.size() != n)
    throw Error("friction inputs do not have " + std::to_string(n) + " nodes", {"", 0, "friction", -1});
  for (long i = 0; i < n; ++i) {
    const double N = normal_force_N[i];
    if (!std::isfinite(N) || N < 0.0) throw Error("normal force must be finite and >= 0", {"", 0, "normal_force_N", i});
    Eigen::Ref<Eigen::Vector3d> t = state->tangential_force_N.col(i);
    if (N == 0.0) {
      t.setZero();
      state->slipping[i] = 0;
      continue;
    }
    if (!normal.col(i).allFinite() || !slip_increment_m.col(i).allFinite())
      throw Error("non-finite normal or slip increment", {"", 0, "slip_increment_m", i});
    if (!(area_m2[i] > 0.0) || !std::isfinite(area_m2[i]))
      throw Error("contact area must be finite and > 0", {"", 0, "area_m2", i});
    const Eigen::Vector3d nrm = normal.col(i).normalized();
    const Eigen::Vector3d dg = slip_increment_m.col(i) - slip_increment_m.col(i).dot(nrm) * nrm;
    const Eigen::Vector3d t_old = t - t.dot(nrm) * nrm;   // previous force on the current tangent plane
    const Eigen::Vector3d trial = t_old - model.tangential_stiffness_N_m * dg;
    const double trial_norm = trial.norm(), limit = model.friction_coefficient * N;
    if (trial_norm <= limit) {
      t = trial;
      state->slipping[i] = 0;
      continue;
    }
    t = limit * trial / trial_norm;
    state->slipping[i] = 1;
    const double slip_m = (trial_norm - limit) / model.tangential_stiffness_N_m;
    state->work_density_J_m2[i] += limit * slip_m / area_m2[i];
  }
}

}  // namespace tessera::collide
