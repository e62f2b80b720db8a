#include "tessera/muscle/excitation.hpp"

#include <algorithm>
#include <cmath>

#include "tessera/common/error.hpp"

namespace tessera::muscle {

Timeline::Timeline(std::vector<Knot> knots, const std::string& field, double lo, double hi)
    : knots_(std::move(knots)) {
  for (std::size_t i = 0; i < knots_.size(); ++i) {
    ErrorContext c;
    c.field = field;
    c.element = static_cast<long>(i);
    const Knot& k = knots_[i];
    if (!std::isfinite(k.time_s) || (i > 0 && k.time_s < knots_[i - 1].time_s))
      throw Error("knot times must be finite and non-decreasing", c);
    if (!(k.value >= lo && k.value <= hi))
      throw Error("value " + std::to_string(k.value) + " is outside [" + std::to_string(lo) + ", " +
                      std::to_string(hi) + "]",
                  c);
  }
}

double Timeline::at(double time_s) const {
  if (knots_.empty()) return 0.0;
  if (time_s <= knots_.front().time_s) return knots_.front().value;
  if (time_s >= knots_.back().time_s) return knots_.back().value;
  const auto hi = std::upper_bound(knots_.begin(), knots_.end(), time_s,
                                   [](double t, const Knot& k) { return t < k.time_s; });
  const auto lo = hi - 1;
  const double w = (time_s - lo->time_s) / (hi->time_s - lo->time_s);
  return lo->value + w * (hi->value - lo->value);
}

Timeline Timeline::shifted(double offset_s) const {
  Timeline out = *this;
  for (Knot& k : out.knots_) k.time_s += offset_s;
  return out;
}

Timeline Timeline::stretched(double factor, double about_s) const {
  if (!(factor > 0.0 && std::isfinite(factor))) throw Error("stretch factor must be > 0");
  Timeline out = *this;
  for (Knot& k : out.knots_) k.time_s = about_s + factor * (k.time_s - about_s);
  return out;
}

Excitations::Excitations(std::vector<std::string> muscle_names, std::vector<Group> groups)
    : names_(std::move(muscle_names)), groups_(std::move(groups)), values_(Eigen::VectorXd::Zero(names_.size())) {
  for (const Group& g : groups_)
    for (int m : g.members)
      if (m < 0 || m >= static_cast<int>(names_.size())) {
        ErrorContext c;
        c.field = g.name;
        c.element = m;
        throw Error("group member is not a muscle index", c);
      }
}

bool Excitations::knows(const std::string& name) const {
  return std::find(names_.begin(), names_.end(), name) != names_.end() ||
         std::any_of(groups_.begin(), groups_.end(), [&](const Group& g) { return g.name == name; });
}

std::vector<int> Excitations::resolve(const std::string& name) const {
  const auto it = std::find(names_.begin(), names_.end(), name);
  if (it != names_.end()) return {static_cast<int>(it - names_.begin())};
  for (const Group& g : groups_)
    if (g.name == name) return g.members;
  ErrorContext c;
  c.field = name;
  throw Error("no muscle or muscle group of this name", c);
}

void Excitations::set(const std::string& name, double excitation) {
  if (!(excitation >= 0.0 && excitation <= 1.0)) {
    ErrorContext c;
    c.field = name;
    throw Error("excitation " + std::to_string(excitation) + " is outside [0, 1]", c);
  }
  for (int m : resolve(name)) values_[m] = excitation;
}

void Excitations::set(const std::vector<std::string>& names, const std::vector<double>& values) {
  if (names.size() != values.size())
    throw Error(std::to_string(names.size()) + " names for " + std::to_string(values.size()) + " values");
  Excitations next = *this;
  for (std::size_t i = 0; i < names.size(); ++i) {
    try {
      next.set(names[i], values[i]);
    } catch (const Error& e) {
      ErrorContext c = e.context();
      c.element = static_cast<long>(i);
      throw Error(e.message(), c);
    }
  }
  values_ = next.values_;
}

void Excitations::set_all(double excitation) {
  if (!(excitation >= 0.0 && excitation <= 1.0)) throw Error("excitation is outside [0, 1]");
  values_.setConstant(excitation);
}

}  // namespace tessera::muscle
