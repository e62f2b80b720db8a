#include "tessera/fluid/distension_fluid.hpp"

#include "tessera/common/error.hpp"

namespace tessera::fluid {

Eigen::Matrix3Xd DistensionFluid::wall_forces_N(const Eigen::Matrix3Xd& positions_m,
                                                const Eigen::Matrix3Xi& triangles) const {
  return pressure_forces_N(wall_pressures_Pa(positions_m, triangles), positions_m, triangles);
}

Eigen::Matrix3Xd pressure_forces_N(const Eigen::VectorXd& pressure_Pa, const Eigen::Matrix3Xd& positions_m,
                                   const Eigen::Matrix3Xi& triangles) {
  if (pressure_Pa.size() != triangles.cols())
    throw Error("need one pressure per triangle (" + std::to_string(triangles.cols()) + "), got " +
                    std::to_string(pressure_Pa.size()),
                {"", 0, "pressure_Pa", -1});
  const int nv = static_cast<int>(positions_m.cols());
  Eigen::Matrix3Xd f = Eigen::Matrix3Xd::Zero(3, nv);
  for (int t = 0; t < triangles.cols(); ++t) {
    for (int c = 0; c < 3; ++c)
      if (triangles(c, t) < 0 || triangles(c, t) >= nv)
        throw Error("triangle node index out of range", {"", 0, "triangles", t});
    const Eigen::Vector3d a = positions_m.col(triangles(0, t)), b = positions_m.col(triangles(1, t)),
                          c = positions_m.col(triangles(2, t));
    const Eigen::Vector3d F = pressure_Pa[t] * (b - a).cross(c - a) / 6.0;  // p A n̂ / 3
    for (int q = 0; q < 3; ++q) f.col(triangles(q, t)) += F;
  }
  return f;
}

}  // namespace tessera::fluid
