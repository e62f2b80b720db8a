// Builds a distension-fluid engine from a scene-file block (slot "fluid").
//
//   fluid: {type: stable_fluids, rate: fluid, domain_min_m: [...], domain_max_m: [...],
//           spacing_m: 1.0e-3, cavity_shape: ellipsoid, pressure_solver: jacobi, ...}
//
// Every parameter is read through scene::Params (SI names, ranges checked) and finish() rejects
// unknown keys. The cavity is the box or the inscribed ellipsoid of [domain_min_m, domain_max_m] until
// the first set_wall() hands over the tissue's cavity surface.
#pragma once

#include <memory>
#include <string>

#include "tessera/fluid/distension_fluid.hpp"
#include "tessera/fluid/stable_fluids.hpp"
#include "tessera/scene/params.hpp"

namespace tessera::fluid {

// The model a `stable_fluids` block describes (also used by make_fluid).
StableFluidsModel read_stable_fluids_model(const scene::Params& params);

// type: "stable_fluids". Throws tessera::Error for an unknown type or a bad parameter.
std::unique_ptr<DistensionFluid> make_fluid(const std::string& type, const scene::Params& params);

}  // namespace tessera::fluid
