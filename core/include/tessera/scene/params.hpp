// tessera::scene::Params — a typed, range-checked view of one parameter block of a scene file.
//
// A component factory reads every key it understands through Params; finish() then rejects any key it
// did not read. Each failure (missing key, wrong type, value out of range, unknown key) is an Error
// naming the scene file, the 1-based line of the offending value and the dotted key path, e.g.
//   data/scenes/tissue_probe.yaml:14: field 'components.tissue.poisson_ratio': 0.7 is outside [0, 0.5)
// Units are SI and appear in the key names (young_modulus_Pa, radius_m, rate_Hz).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace YAML {
class Node;
}

namespace tessera::scene {

// Closed or half-open numeric interval for range checks.
struct Range {
  double lo = -1e300, hi = 1e300;
  bool lo_open = false, hi_open = false;

  static Range any() { return {}; }
  static Range positive() { return {0.0, 1e300, true, false}; }       // (0, ∞)
  static Range non_negative() { return {0.0, 1e300, false, false}; }  // [0, ∞)
  static Range closed(double a, double b) { return {a, b, false, false}; }
  static Range half_open(double a, double b) { return {a, b, false, true}; }  // [a, b)
  bool contains(double v) const;
  std::string str() const;
};

class Params {
 public:
  // `node` must be a YAML map; `file` is the scene path (for messages and relative paths); `path` is
  // the dotted key path of this block inside the file.
  Params(const YAML::Node& node, std::filesystem::path file, std::string path);
  ~Params();
  Params(Params&&) noexcept;
  Params& operator=(Params&&) noexcept;

  bool has(const std::string& key) const;

  double number(const std::string& key, Range range = Range::any()) const;
  double number(const std::string& key, double fallback, Range range = Range::any()) const;
  int integer(const std::string& key, Range range = Range::any()) const;
  int integer(const std::string& key, int fallback, Range range = Range::any()) const;
  bool boolean(const std::string& key, bool fallback) const;
  std::string text(const std::string& key) const;
  std::string text(const std::string& key, const std::string& fallback) const;
  // One of `options`; the error lists them.
  std::string choice(const std::string& key, const std::vector<std::string>& options,
                     const std::string& fallback) const;
  Eigen::Vector3d vec3(const std::string& key) const;
  Eigen::Vector3d vec3(const std::string& key, const Eigen::Vector3d& fallback) const;
  std::vector<double> numbers(const std::string& key) const;  // a YAML sequence of numbers
  // A file path, resolved relative to the scene file's directory; must exist.
  std::filesystem::path file(const std::string& key) const;
  // A nested map block; the child is checked by its own finish().
  Params child(const std::string& key) const;
  std::vector<std::string> keys() const;  // in file order

  // Throws on the first key that no accessor read (a typo, or a parameter this component lacks).
  void finish() const;
  // Throws an Error located at `key` (or at the block itself when `key` is empty).
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;

  const std::filesystem::path& scene_file() const;
  const std::string& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tessera::scene
