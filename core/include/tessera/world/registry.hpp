// tessera::world::Registry — maps the component type names of scene files to factories.
//
// A factory is called only when a scene names its type, so a component the scene does not name is
// never constructed (constructed(type) counts calls, which tests use to prove it). There is no global
// registry: builtin_registry() returns a fresh one listing the toolkit's own types, and a program may
// add its own before building a scene.
#pragma once

#include <any>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "tessera/common/error.hpp"
#include "tessera/scene/scene_file.hpp"

namespace tessera::world {

struct BuildContext;  // defined in simulation.hpp: the components built so far

template <class T>
using Factory = std::function<std::unique_ptr<T>(const scene::Params&, const BuildContext&)>;

class Registry {
 public:
  // Registers `type` for `slot` (one of scene::kSlots) producing a T.
  template <class T>
  void add(const std::string& slot, const std::string& type, Factory<T> factory) {
    entries_[slot][type] = std::move(factory);
  }

  // Builds the component of `spec`; throws an Error at the spec's `type` key if the type is unknown
  // for its slot, and whatever the factory throws for bad parameters.
  template <class T>
  std::unique_ptr<T> build(const scene::ComponentSpec& spec, const BuildContext& context) const {
    const auto* f = std::any_cast<Factory<T>>(&find(spec));
    if (!f) spec.params.fail("type", "type '" + spec.type + "' does not produce a " + spec.slot + " component");
    ++constructed_[spec.type];
    std::unique_ptr<T> component = (*f)(spec.params, context);
    spec.params.finish();
    return component;
  }

  std::vector<std::string> types(const std::string& slot) const;
  int constructed(const std::string& type) const;

 private:
  const std::any& find(const scene::ComponentSpec& spec) const;

  std::map<std::string, std::map<std::string, std::any>> entries_;  // slot → type → Factory<T>
  mutable std::map<std::string, int> constructed_;
};

// The toolkit's component types (tissue models, tools, contact models, ...).
Registry builtin_registry();

}  // namespace tessera::world
