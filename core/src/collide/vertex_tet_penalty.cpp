#include "tessera/collide/vertex_tet_penalty.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "tessera/common/error.hpp"

namespace tessera::collide {

void compute_vertex_tet_penalty(const VertexTetPenaltyModel& model, const std::vector<VertexTetContact>& contacts,
                                const std::vector<const Eigen::Matrix3Xd*>& positions_m,
                                const std::vector<const Eigen::Matrix3Xd*>& velocities_m_s,
                                const std::vector<const CollisionTopology*>& objects,
                                std::vector<Eigen::Matrix3Xd>* forces_N) {
  if (!(model.stiffness_N_m >= 0.0) || !std::isfinite(model.stiffness_N_m))
    throw Error("stiffness must be finite and >= 0", {"", 0, "stiffness_N_m", -1});
  if (!(model.damping_N_s_m >= 0.0) || !std::isfinite(model.damping_N_s_m))
    throw Error("damping must be finite and >= 0", {"", 0, "damping_N_s_m", -1});
  if (positions_m.size() != objects.size() || velocities_m_s.size() != objects.size())
    throw Error("positions, velocities and objects differ in number", {"", 0, "objects", -1});
  forces_N->resize(objects.size());
  for (std::size_t o = 0; o < objects.size(); ++o) {
    if (velocities_m_s[o]->cols() != objects[o]->num_nodes || positions_m[o]->cols() != objects[o]->num_nodes)
      throw Error("positions or velocities do not match the node count", {"", 0, "object " + std::to_string(o), -1});
    (*forces_N)[o].setZero(3, objects[o]->num_nodes);
  }
  for (std::size_t i = 0; i < contacts.size(); ++i) {
    const VertexTetContact& c = contacts[i];
    const Eigen::Vector3d& n = c.direction;
    const Eigen::Vector3d v_p = velocities_m_s[c.vertex_object]->col(c.vertex);
    Eigen::Vector3d v_tet = Eigen::Vector3d::Zero();
    for (int k = 0; k < 4; ++k)
      v_tet += c.barycentric[k] * velocities_m_s[c.tet_object]->col(objects[c.tet_object]->tets(k, c.tet));
    const double magnitude = std::max(0.0, model.stiffness_N_m * c.depth_m - model.damping_N_s_m * (v_p - v_tet).dot(n));
    if (!std::isfinite(magnitude)) throw Error("non-finite contact force", {"", 0, "contacts", static_cast<long>(i)});
    const Eigen::Vector3d f = magnitude * n;
    (*forces_N)[c.vertex_object].col(c.vertex) += f;
    for (int k = 0; k < 4; ++k)
      (*forces_N)[c.tet_object].col(objects[c.tet_object]->tets(k, c.tet)) -= c.barycentric[k] * f;
  }
}

}  // namespace tessera::collide
