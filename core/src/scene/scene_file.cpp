#include "tessera/scene/scene_file.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>

#include "tessera/common/error.hpp"

namespace tessera::scene {

const ComponentSpec* SceneFile::find(const std::string& slot) const {
  for (const auto& c : components)
    if (c.slot == slot) return &c;
  return nullptr;
}

double SceneFile::rate_Hz(const std::string& group) const {
  for (const auto& r : rates)
    if (r.name == group) return r.rate_Hz;
  throw Error("no rate group '" + group + "'", {file.string(), 0, "rates_Hz", -1});
}

SceneFile load_scene_file(const std::filesystem::path& file) {
  if (!std::filesystem::is_regular_file(file)) throw Error("scene file not found", {file.string(), 0, "", -1});
  YAML::Node root;
  try {
    root = YAML::LoadFile(file.string());
  } catch (const YAML::Exception& e) {
    throw Error("YAML syntax error: " + e.msg, {file.string(), e.mark.line >= 0 ? e.mark.line + 1 : 0, "", -1});
  }
  if (!root.IsMap()) throw Error("a scene file must be a YAML map", {file.string(), 1, "", -1});

  SceneFile scene;
  scene.file = file;
  Params top(root, file, "");
  scene.name = top.text("scene");
  scene.description = top.text("description", "");
  scene.world_frame = top.text("world_frame", "world");

  const Params rates = top.child("rates_Hz");
  for (const auto& name : rates.keys()) scene.rates.push_back({name, rates.number(name, Range::positive())});
  if (!rates.has("main")) rates.fail("", "a 'main' rate group is required");
  rates.finish();

  Params components = top.child("components");
  for (const auto& slot : components.keys())
    if (std::find(kSlots.begin(), kSlots.end(), slot) == kSlots.end()) {
      std::string list;
      for (const auto& s : kSlots) list += (list.empty() ? "" : ", ") + s;
      components.fail(slot, "unknown component slot (known: " + list + ")");
    }
  for (const auto& slot : kSlots) {
    if (!components.has(slot)) continue;
    ComponentSpec c{slot, "", "", components.child(slot)};
    c.type = c.params.text("type");
    c.rate_group = c.params.text("rate", "main");
    if (!rates.has(c.rate_group)) c.params.fail("rate", "no rate group '" + c.rate_group + "' in rates_Hz");
    scene.components.push_back(std::move(c));
  }
  components.finish();
  top.finish();
  return scene;
}

}  // namespace tessera::scene
