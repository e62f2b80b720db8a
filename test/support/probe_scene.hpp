// Test support: the probe scene (data/scenes/tissue_probe.yaml) with one edit, as a temporary file.
#pragma once

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "temp_file.hpp"

namespace tessera::test {

// The probe scene with the first occurrence of `replace` changed to `with`, written to
// <tmp>/<folder>/<name>; its mesh path is made absolute so the copy loads from there.
inline std::filesystem::path probe_scene_with(const std::string& folder, const std::string& name,
                                              const std::string& replace, const std::string& with) {
  const std::filesystem::path data(TESSERA_DATA_DIR);
  std::ifstream in(data / "scenes/tissue_probe.yaml");
  std::stringstream text;
  text << in.rdbuf();
  std::string scene = text.str();
  for (const auto& [from, to] : {std::pair<std::string, std::string>{replace, with},
                                 {"../meshes/soft_block.msh", (data / "meshes/soft_block.msh").string()}}) {
    const std::size_t at = scene.find(from);
    if (at == std::string::npos) throw std::runtime_error("tissue_probe.yaml has no '" + from + "'");
    scene.replace(at, from.size(), to);
  }
  return write_temp_file(folder, name, scene);
}

}  // namespace tessera::test
