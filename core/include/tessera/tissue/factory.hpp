// Tissue factory: builds a DeformableBody from one scene-file block.
//
//   tissue: {type: corotational_fem, box: {origin_m: [0,0,0], size_m: [0.04,0.04,0.02], cells: [8,8,4]},
//            young_modulus_Pa: 5000, poisson_ratio: 0.45, density_kg_m3: 1000,
//            rayleigh_alpha_1_s: 1.0, rayleigh_beta_s: 0.01, gravity_m_s2: [0,0,-9.81],
//            fixed_below_z_m: 0.0005, integrator: implicit_euler, solver: ldlt}
//
// Every key is read through scene::Params (SI names, range-checked) and params.finish() rejects the
// rest, so a typo or a key the chosen type does not use is an Error naming file, line and key.
// The keys each type accepts are listed in core/src/tissue/factory.cpp next to their ranges.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "tessera/scene/params.hpp"
#include "tessera/tissue/deformable_body.hpp"

namespace tessera::tissue {

// linear_fem, corotational_fem, neo_hookean_fem, yeoh_fem.
std::vector<std::string> tissue_types();

// Throws tessera::Error for an unknown type or a bad/unknown parameter.
std::unique_ptr<DeformableBody> make_tissue(const std::string& type, const scene::Params& params);

}  // namespace tessera::tissue
