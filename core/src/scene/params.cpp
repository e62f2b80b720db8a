#include "tessera/scene/params.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <sstream>
#include <utility>

#include "tessera/common/error.hpp"

namespace tessera::scene {

bool Range::contains(double v) const {
  if (!std::isfinite(v)) return false;
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::string Range::str() const {
  std::ostringstream s;
  s << (lo_open ? '(' : '[');
  if (lo <= -1e300) s << "-inf"; else s << lo;
  s << ", ";
  if (hi >= 1e300) s << "inf"; else s << hi;
  s << (hi_open ? ')' : ']');
  return s.str();
}

struct Params::Impl {
  YAML::Node node;
  std::filesystem::path file;
  std::string path;
  mutable std::set<std::string> read;

  std::string key_path(const std::string& key) const { return key.empty() ? path : path.empty() ? key : path + "." + key; }

  [[noreturn]] void fail_at(const YAML::Node& at, const std::string& key, const std::string& msg) const {
    ErrorContext c;
    c.file = file.string();
    c.line = at.IsDefined() && at.Mark().line >= 0 ? at.Mark().line + 1 : 0;
    c.field = key_path(key);
    throw Error(msg, c);
  }

  // The key node of `key` (its mark is the line the key is written on), or the block if absent.
  YAML::Node key_node(const std::string& key) const {
    for (const auto& kv : node)
      if (kv.first.Scalar() == key) return kv.first;
    return node;
  }

  // The value node of `key`, marked as read; throws if missing.
  YAML::Node get(const std::string& key) const {
    read.insert(key);
    YAML::Node v = std::as_const(node)[key];
    if (!v.IsDefined() || v.IsNull()) fail_at(node, key, "required parameter is missing");
    return v;
  }

  double as_number(const YAML::Node& v, const std::string& key, Range range) const {
    if (!v.IsScalar()) fail_at(v, key, "expected a number");
    double x;
    try {
      x = v.as<double>();
    } catch (const YAML::Exception&) {
      fail_at(v, key, "expected a number, got '" + v.Scalar() + "'");
    }
    if (!range.contains(x)) {
      std::ostringstream m;
      m << v.Scalar() << " is outside " << range.str();
      fail_at(v, key, m.str());
    }
    return x;
  }
};

Params::Params(const YAML::Node& node, std::filesystem::path file, std::string path)
    : impl_(std::make_unique<Impl>()) {
  impl_->node = node;
  impl_->file = std::move(file);
  impl_->path = std::move(path);
  if (!node.IsMap()) impl_->fail_at(node, "", "expected a map of parameters");
}

Params::~Params() = default;
Params::Params(Params&&) noexcept = default;
Params& Params::operator=(Params&&) noexcept = default;

bool Params::has(const std::string& key) const {
  YAML::Node v = std::as_const(impl_->node)[key];
  return v.IsDefined() && !v.IsNull();
}

double Params::number(const std::string& key, Range range) const {
  return impl_->as_number(impl_->get(key), key, range);
}

double Params::number(const std::string& key, double fallback, Range range) const {
  impl_->read.insert(key);
  return has(key) ? number(key, range) : fallback;
}

int Params::integer(const std::string& key, Range range) const {
  YAML::Node v = impl_->get(key);
  const double x = impl_->as_number(v, key, range);
  if (x != std::floor(x) || std::fabs(x) > 2e9) impl_->fail_at(v, key, "expected an integer, got '" + v.Scalar() + "'");
  return static_cast<int>(x);
}

int Params::integer(const std::string& key, int fallback, Range range) const {
  impl_->read.insert(key);
  return has(key) ? integer(key, range) : fallback;
}

bool Params::boolean(const std::string& key, bool fallback) const {
  impl_->read.insert(key);
  if (!has(key)) return fallback;
  YAML::Node v = impl_->get(key);
  try {
    if (v.IsScalar()) return v.as<bool>();
  } catch (const YAML::Exception&) {
  }
  impl_->fail_at(v, key, "expected true or false, got '" + (v.IsScalar() ? v.Scalar() : std::string("a non-scalar")) + "'");
}

std::string Params::text(const std::string& key) const {
  YAML::Node v = impl_->get(key);
  if (!v.IsScalar()) impl_->fail_at(v, key, "expected a string");
  return v.Scalar();
}

std::string Params::text(const std::string& key, const std::string& fallback) const {
  impl_->read.insert(key);
  return has(key) ? text(key) : fallback;
}

std::string Params::choice(const std::string& key, const std::vector<std::string>& options,
                           const std::string& fallback) const {
  const std::string v = text(key, fallback);
  for (const auto& o : options)
    if (o == v) return v;
  std::string list;
  for (const auto& o : options) list += (list.empty() ? "" : ", ") + o;
  impl_->fail_at(impl_->key_node(key), key, "'" + v + "' is not one of: " + list);
}

Eigen::Vector3d Params::vec3(const std::string& key) const {
  YAML::Node v = impl_->get(key);
  if (!v.IsSequence() || v.size() != 3) impl_->fail_at(v, key, "expected a sequence of 3 numbers [x, y, z]");
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) out[i] = impl_->as_number(v[i], key, Range::any());
  return out;
}

Eigen::Vector3d Params::vec3(const std::string& key, const Eigen::Vector3d& fallback) const {
  impl_->read.insert(key);
  return has(key) ? vec3(key) : fallback;
}

std::vector<double> Params::numbers(const std::string& key) const {
  YAML::Node v = impl_->get(key);
  if (!v.IsSequence()) impl_->fail_at(v, key, "expected a sequence of numbers");
  std::vector<double> out;
  for (std::size_t i = 0; i < v.size(); ++i) out.push_back(impl_->as_number(v[i], key, Range::any()));
  return out;
}

std::filesystem::path Params::file(const std::string& key) const {
  YAML::Node v = impl_->get(key);
  const std::string rel = text(key);
  std::filesystem::path p(rel);
  if (p.is_relative()) p = impl_->file.parent_path() / p;
  if (!std::filesystem::exists(p)) impl_->fail_at(v, key, "file not found: " + p.string());
  return p;
}

Params Params::child(const std::string& key) const {
  YAML::Node v = impl_->get(key);
  if (!v.IsMap()) impl_->fail_at(v, key, "expected a map");
  return Params(v, impl_->file, impl_->key_path(key));
}

std::vector<std::string> Params::keys() const {
  std::vector<std::string> out;
  for (const auto& kv : impl_->node) out.push_back(kv.first.Scalar());
  return out;
}

void Params::finish() const {
  for (const auto& kv : impl_->node) {
    const std::string k = kv.first.Scalar();
    if (!impl_->read.count(k)) impl_->fail_at(kv.first, k, "unknown parameter");
  }
}

void Params::fail(const std::string& key, const std::string& message) const {
  impl_->fail_at(impl_->key_node(key), key, message);
}

const std::filesystem::path& Params::scene_file() const { return impl_->file; }
const std::string& Params::path() const { return impl_->path; }

}  // namespace tessera::scene
