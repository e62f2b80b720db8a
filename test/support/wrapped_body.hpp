// Test support: a tissue model that forwards every call to another, for tests that hold up or record
// its steps (before_step() runs on the thread that steps it, before the inner step).
#pragma once

#include <memory>
#include <string_view>
#include <utility>
#include <vector>

#include "tessera/tissue/deformable_body.hpp"

namespace tessera::test {

class WrappedBody : public tissue::DeformableBody {
 public:
  explicit WrappedBody(std::unique_ptr<tissue::DeformableBody> inner) : inner_(std::move(inner)) {}
  tissue::StepReport step(double dt_s) override {
    before_step(dt_s);
    return inner_->step(dt_s);
  }
  void reset() override { inner_->reset(); }
  const Eigen::Matrix3Xd& positions_m() const override { return inner_->positions_m(); }
  const Eigen::Matrix3Xd& velocities_m_s() const override { return inner_->velocities_m_s(); }
  const mesh::TetMesh& rest_mesh() const override { return inner_->rest_mesh(); }
  void set_external_forces(const Eigen::Matrix3Xd& f) override { inner_->set_external_forces(f); }
  void set_external_stiffness(const std::vector<int>& n, const std::vector<Eigen::Matrix3d>& k,
                              const std::vector<Eigen::Matrix3d>& d) override {
    inner_->set_external_stiffness(n, k, d);
  }
  Eigen::MatrixXd static_compliance_m_N(const std::vector<int>& nodes) override { return inner_->static_compliance_m_N(nodes); }
  const Eigen::Matrix3Xi& surface_triangles() const override { return inner_->surface_triangles(); }
  const std::vector<int>& surface_nodes() const override { return inner_->surface_nodes(); }
  double kinetic_energy_J() const override { return inner_->kinetic_energy_J(); }
  double elastic_energy_J() const override { return inner_->elastic_energy_J(); }

 protected:
  virtual void before_step(double dt_s) = 0;

 private:
  std::unique_ptr<tissue::DeformableBody> inner_;
};

}  // namespace tessera::test
