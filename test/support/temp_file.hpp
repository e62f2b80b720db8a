// Test support: writes a text fixture to a fresh file under the system temp folder.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

namespace tessera::test {

// Writes `text` to <tmp>/<folder>/<name> and returns the path.
inline std::filesystem::path write_temp_file(const std::string& folder, const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / folder;
  std::filesystem::create_directories(dir);
  const auto path = dir / name;
  std::ofstream(path) << text;
  return path;
}

}  // namespace tessera::test
