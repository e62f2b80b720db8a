#include "tessera/rigid/jaw_task.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>

#include "tessera/common/error.hpp"
#include "tessera/scene/params.hpp"

namespace tessera::rigid {

JawTask load_jaw_task(const std::filesystem::path& file) {
  YAML::Node doc;
  try {
    doc = YAML::LoadFile(file.string());
  } catch (const YAML::Exception& e) {
    ErrorContext c;
    c.file = file.string();
    c.line = e.mark.line >= 0 ? e.mark.line + 1 : 0;
    throw Error(e.msg, c);
  }
  const scene::Params p(doc, file, "");
  JawTask t;
  t.name = p.text("task");
  t.duration_s = p.number("duration_s", scene::Range::positive());
  t.dt_s = p.number("dt_s", scene::Range::closed(1e-6, 0.1));
  t.sample_rate_Hz = p.number("sample_rate_Hz", 200.0, scene::Range::positive());
  t.options.solver = parse_solver(p.choice("solver", {"pgs", "dantzig", "lemke", "rk4", "implicit"}, "dantzig"), "solver");
  t.options.max_substep_s = p.number("max_substep_s", t.options.max_substep_s, scene::Range::positive());
  t.options.head_rotation_rad = p.number("head_rotation_deg", 0.0, scene::Range::closed(-45.0, 45.0)) * M_PI / 180.0;
  t.options.activation_dynamics = p.boolean("activation_dynamics", false);
  if (p.has("passive_scale")) {
    const scene::Params s = p.child("passive_scale");
    for (const std::string& k : s.keys()) t.passive_scale.emplace_back(k, s.number(k, scene::Range::non_negative()));
    s.finish();
  }
  const scene::Params ex = p.child("excitation");
  for (const std::string& k : ex.keys()) {
    const std::vector<double> v = ex.numbers(k);
    if (v.size() < 2 || v.size() % 2 != 0) ex.fail(k, "expected a flat knot list t0, e0, t1, e1, …");
    std::vector<muscle::Timeline::Knot> knots;
    for (std::size_t i = 0; i < v.size(); i += 2) knots.push_back({v[i], v[i + 1]});
    try {
      t.excitation.emplace_back(k, muscle::Timeline(knots, "excitation." + k));
    } catch (const Error& e) {
      ex.fail(k, e.message() + " (knot " + std::to_string(e.context().element) + ")");
    }
  }
  ex.finish();
  p.finish();
  return t;
}

std::vector<TaskSample> run_jaw_task(const JawModel& model, const JawTask& task) {
  JawSimulator sim(model, task.options);
  for (const auto& [name, s] : task.passive_scale) sim.set_passive_scale(name, s);
  std::vector<TaskSample> out;
  const int bite = [&] {
    for (std::size_t k = 0; k < model.planes.size(); ++k)
      if (model.planes[k].name == "bite") return static_cast<int>(k);
    return -1;
  }();
  auto sample = [&] {
    TaskSample s;
    s.time_s = sim.time_s();
    s.incisor_skull_m = sim.lower_incisor_skull_m();
    s.hyoid_tip_world_m = sim.hyoid_tip_world_m();
    s.hyoid_tip_skull_m = sim.T_world_skull().inverse() * s.hyoid_tip_world_m;
    const int th = model.body("thyroid"), cr = model.body("cricoid");
    const double m_th = model.bodies[th].mass_kg, m_cr = model.bodies[cr].mass_kg;
    s.larynx_world_m = (m_th * sim.state().bodies[th].position_m + m_cr * sim.state().bodies[cr].position_m) / (m_th + m_cr);
    s.menton_z_skull_m = (sim.T_world_skull().inverse() * sim.point_world(model.menton)).z();
    s.gap_m = sim.interincisal_gap_m();
    s.bite_distance_m = sim.bite_distance_m();
    s.bite_force_N = bite >= 0 ? sim.constraint_reactions()[bite].force_N.norm() : 0.0;
    s.constraint_violation_m = sim.constraint_violation_m();
    out.push_back(s);
  };
  const long steps = std::lround(task.duration_s / task.dt_s);
  const long every = std::max(1L, std::lround(1.0 / (task.sample_rate_Hz * task.dt_s)));
  sample();
  for (long i = 0; i < steps; ++i) {
    const double t = sim.time_s();
    for (const auto& [name, timeline] : task.excitation) sim.excitations().set(name, timeline.at(t));
    sim.step(task.dt_s);
    if ((i + 1) % every == 0) sample();
  }
  return out;
}

void write_task_csv(const std::filesystem::path& file, const std::vector<TaskSample>& samples) {
  std::ofstream f(file);
  if (!f) {
    ErrorContext c;
    c.file = file.string();
    throw Error("cannot write CSV", c);
  }
  f << "t_s,incisor_x_m,incisor_y_m,incisor_z_m,hyoid_x_m,hyoid_y_m,hyoid_z_m,hyoid_skull_y_m,hyoid_skull_z_m,"
       "larynx_y_m,larynx_z_m,menton_skull_z_m,gap_m,bite_distance_m,bite_force_N,constraint_violation_m\n";
  f.precision(9);
  for (const TaskSample& s : samples)
    f << s.time_s << ',' << s.incisor_skull_m.x() << ',' << s.incisor_skull_m.y() << ',' << s.incisor_skull_m.z() << ','
      << s.hyoid_tip_world_m.x() << ',' << s.hyoid_tip_world_m.y() << ',' << s.hyoid_tip_world_m.z() << ','
      << s.hyoid_tip_skull_m.y() << ',' << s.hyoid_tip_skull_m.z() << ',' << s.larynx_world_m.y() << ','
      << s.larynx_world_m.z() << ',' << s.menton_z_skull_m << ',' << s.gap_m << ','
      << s.bite_distance_m << ',' << s.bite_force_N << ',' << s.constraint_violation_m << '\n';
}

}  // namespace tessera::rigid
