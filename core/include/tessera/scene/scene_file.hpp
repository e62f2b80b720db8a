// A scene file (data/scenes/*.yaml): the components a scene is made of and its loop rates.
//
//   scene: tissue_probe                # name
//   description: ...                   # optional
//   world_frame: world                 # optional, default "world"
//   rates_Hz: {main: 500, haptic: 1000}   # rate groups; "main" is required
//   components:
//     tissue: {type: corotational_fem, rate: main, young_modulus_Pa: 5000, ...}
//     tool:   {type: sphere_tool, rate: haptic, radius_m: 0.004}
//
// Each component block is keyed by its slot (one of kSlots), names a registered `type`, the rate
// group that steps it (`rate`, default "main") and the type's own parameters, which the type's factory
// reads and checks through Params. Loading checks the file's structure; the factories check the rest
// when the scene is built (tessera::world), before anything runs.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "tessera/scene/params.hpp"

namespace tessera::scene {

// The slots a scene may fill, in build order.
inline const std::vector<std::string> kSlots = {"tissue", "tool", "contact", "collision", "fluid", "renderer"};

struct RateGroupSpec {
  std::string name;
  double rate_Hz = 0.0;
};

struct ComponentSpec {
  std::string slot;        // e.g. "tissue"
  std::string type;        // e.g. "corotational_fem"
  std::string rate_group;  // e.g. "main"
  Params params;           // the block; "type" and "rate" are already read
};

struct SceneFile {
  std::filesystem::path file;
  std::string name;
  std::string description;
  std::string world_frame = "world";
  std::vector<RateGroupSpec> rates;
  std::vector<ComponentSpec> components;  // in kSlots order

  const ComponentSpec* find(const std::string& slot) const;
  double rate_Hz(const std::string& group) const;  // throws if the group does not exist
};

// Parses and structurally checks a scene file; throws tessera::Error with file, line and key.
SceneFile load_scene_file(const std::filesystem::path& file);

}  // namespace tessera::scene
