// Excitation inputs: piecewise-linear timelines ("input probes") and per-muscle / per-group drives.
//
// A Timeline holds knots (t_s, value) with non-decreasing times; between knots the value is linearly
// interpolated, outside it is held at the first/last value. A timeline can be translated and stretched
// in time (spec §7). Excitations keeps one excitation e ∈ [0, 1] per muscle; setting a group name sets
// every member (a group is a named list of muscle indices, e.g. "closers" or the bilateral pair "AT").
#pragma once

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

namespace tessera::muscle {

class Timeline {
 public:
  struct Knot {
    double time_s;
    double value;
  };
  Timeline() = default;
  // Throws tessera::Error (field `field`, element = knot index) on decreasing times or values outside
  // [lo, hi].
  Timeline(std::vector<Knot> knots, const std::string& field, double lo = 0.0, double hi = 1.0);

  double at(double time_s) const;
  Timeline shifted(double offset_s) const;                  // t → t + offset
  Timeline stretched(double factor, double about_s) const;  // t → about + factor (t − about), factor > 0
  const std::vector<Knot>& knots() const { return knots_; }
  bool empty() const { return knots_.empty(); }

 private:
  std::vector<Knot> knots_;
};

struct Group {
  std::string name;
  std::vector<int> members;  // muscle indices
};

class Excitations {
 public:
  Excitations(std::vector<std::string> muscle_names, std::vector<Group> groups);

  // Sets muscle `name` or every member of group `name`. Throws tessera::Error (field = name) if the name is
  // unknown or the value is outside [0, 1].
  void set(const std::string& name, double excitation);
  // Named excitation vector, all or nothing: names[i] (muscle, pair or group) ← values[i], in order (a
  // later name overrides an earlier one for the muscles they share). Throws tessera::Error (field = the
  // name, element = i) on a size mismatch, an unknown name or a value outside [0, 1]; then nothing changes.
  void set(const std::vector<std::string>& names, const std::vector<double>& values);
  void set_all(double excitation);
  bool knows(const std::string& name) const;
  // Muscle indices that `name` addresses (one muscle, or a group's members).
  std::vector<int> resolve(const std::string& name) const;

  const Eigen::VectorXd& values() const { return values_; }
  const std::vector<std::string>& muscle_names() const { return names_; }
  const std::vector<Group>& groups() const { return groups_; }

 private:
  std::vector<std::string> names_;
  std::vector<Group> groups_;
  Eigen::VectorXd values_;
};

}  // namespace tessera::muscle
