// Test support: a shipped scene (data/scenes/) with one edit, as a temporary file.
#pragma once

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "temp_file.hpp"

namespace tessera::test {

// data/scenes/<scene_name>.yaml with the first occurrence of `replace` changed to `with`, written to
// <tmp>/<folder>/<name>; its mesh path ../meshes/<mesh_name> is made absolute so the copy loads from
// there. A missing edit target is a std::runtime_error naming it.
inline std::filesystem::path shipped_scene_with(const std::string& scene_name, const std::string& mesh_name,
                                                const std::string& folder, const std::string& name,
                                                const std::string& replace, const std::string& with) {
  const std::filesystem::path data(TESSERA_DATA_DIR);
  std::ifstream in(data / "scenes" / (scene_name + ".yaml"));
  std::stringstream text;
  text << in.rdbuf();
  std::string scene = text.str();
  for (const auto& [from, to] : {std::pair<std::string, std::string>{replace, with},
                                 {"../meshes/" + mesh_name, (data / "meshes" / mesh_name).string()}}) {
    const std::size_t at = scene.find(from);
    if (at == std::string::npos) throw std::runtime_error(scene_name + ".yaml has no '" + from + "'");
    scene.replace(at, from.size(), to);
  }
  return write_temp_file(folder, name, scene);
}

// The probe scene (data/scenes/tissue_probe.yaml) with one edit.
inline std::filesystem::path probe_scene_with(const std::string& folder, const std::string& name,
                                              const std::string& replace, const std::string& with) {
  return shipped_scene_with("tissue_probe", "soft_block.msh", folder, name, replace, with);
}

}  // namespace tessera::test
