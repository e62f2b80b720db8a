#include "tessera/rigid/jaw_model.hpp"

#include <urdf_parser/urdf_parser.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <functional>
#include <map>
#include <sstream>

#include "tessera/common/error.hpp"
#include "tessera/scene/params.hpp"

namespace tessera::rigid {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Isometry3d to_eigen(const urdf::Pose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).toRotationMatrix();
  T.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return T;
}

[[noreturn]] void fail_file(const std::filesystem::path& file, const std::string& field, const std::string& msg) {
  ErrorContext c;
  c.file = file.string();
  c.field = field;
  throw Error(msg, c);
}

Eigen::Vector3d mirrored(const Eigen::Vector3d& p) { return {-p.x(), p.y(), p.z()}; }

}  // namespace

int JawModel::body(const std::string& name) const {
  for (std::size_t i = 0; i < bodies.size(); ++i)
    if (bodies[i].name == name) return static_cast<int>(i);
  ErrorContext c;
  c.field = name;
  throw Error("no body of this name", c);
}

int JawModel::muscle(const std::string& name) const {
  for (std::size_t i = 0; i < muscles.size(); ++i)
    if (muscles[i].name == name) return static_cast<int>(i);
  ErrorContext c;
  c.field = name;
  throw Error("no muscle of this name", c);
}

std::vector<std::string> JawModel::muscle_names() const {
  std::vector<std::string> out;
  for (const MuscleElement& m : muscles) out.push_back(m.name);
  return out;
}

std::filesystem::path jaw_data_dir() { return std::filesystem::path(TESSERA_DATA_DIR) / "jaw"; }

JawModel load_default_jaw_model() {
  return load_jaw_model(jaw_data_dir() / "jaw.urdf", jaw_data_dir() / "jaw_muscles.yaml");
}

JawModel load_jaw_model(const std::filesystem::path& urdf_file, const std::filesystem::path& muscles_file) {
  JawModel model;
  // ---- Bodies and joints from the URDF (urdfdom). -------------------------------------------------
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDFFile(urdf_file.string());
  if (!urdf) fail_file(urdf_file, "", "not a valid URDF (urdfdom could not parse it)");
  const urdf::LinkConstSharedPtr root = urdf->getRoot();
  std::vector<urdf::LinkSharedPtr> links;
  urdf->getLinks(links);
  std::map<std::string, Eigen::Isometry3d> T_skull_link;  // link frames in S at the reference pose
  std::function<void(const urdf::LinkConstSharedPtr&, const Eigen::Isometry3d&)> walk =
      [&](const urdf::LinkConstSharedPtr& link, const Eigen::Isometry3d& T) {
        T_skull_link[link->name] = T;
        for (const urdf::LinkSharedPtr& child : link->child_links)
          walk(child, T * to_eigen(child->parent_joint->parent_to_joint_origin_transform));
      };
  walk(root, Eigen::Isometry3d::Identity());

  for (const urdf::LinkSharedPtr& link : links) {
    if (link == root) continue;
    const urdf::JointConstSharedPtr joint = link->parent_joint;
    const std::string field = "link " + link->name;
    Body b;
    b.name = link->name;
    b.T_skull_link = T_skull_link.at(link->name);
    if (joint->type == urdf::Joint::FIXED && link->getParent() == root) {
      b.fixed = true;
      model.bodies.push_back(b);
      model.mass_properties.emplace_back();
      continue;
    }
    if (joint->type != urdf::Joint::FLOATING && joint->type != urdf::Joint::REVOLUTE)
      fail_file(urdf_file, field, "joints must be fixed/floating to the root or revolute between bodies");
    if (!link->inertial || !(link->inertial->mass > 0.0)) fail_file(urdf_file, field, "needs <inertial><mass> > 0");
    if (!link->visual || !link->visual->geometry || link->visual->geometry->type != urdf::Geometry::MESH)
      fail_file(urdf_file, field, "needs a <visual> mesh (a closed surface) for its mass properties");
    const auto& mesh = static_cast<const urdf::Mesh&>(*link->visual->geometry);
    if (mesh.scale.x != mesh.scale.y || mesh.scale.x != mesh.scale.z || !(mesh.scale.x > 0.0))
      fail_file(urdf_file, field, "mesh scale must be uniform and positive");
    const std::filesystem::path mesh_file = urdf_file.parent_path() / mesh.filename;
    mesh::TriMesh surface = read_obj(mesh_file.string(), mesh.scale.x);
    const Eigen::Isometry3d T_skull_mesh = T_skull_link.at(link->name) * to_eigen(link->visual->origin);
    for (int i = 0; i < surface.num_vertices(); ++i) surface.positions_m.col(i) = T_skull_mesh * surface.positions_m.col(i);
    const MassProperties mp = mass_properties(surface, link->inertial->mass, mesh_file.string());
    b.mass_kg = mp.mass_kg;
    b.principal_inertia_kg_m2 = mp.principal_kg_m2;
    b.T_skull_body.linear() = mp.R_mesh_principal;
    b.T_skull_body.translation() = mp.centroid_m;
    model.bodies.push_back(b);
    model.mass_properties.push_back(mp);
  }
  for (const urdf::LinkSharedPtr& link : links) {
    if (link == root || link->parent_joint->type != urdf::Joint::REVOLUTE) continue;
    const urdf::JointConstSharedPtr joint = link->parent_joint;
    Hinge h;
    h.name = joint->name;
    h.body_a = model.body(link->getParent()->name);
    h.body_b = model.body(link->name);
    if (model.bodies[h.body_a].fixed) fail_file(urdf_file, "joint " + joint->name, "revolute parent must be a dynamic body");
    const Eigen::Isometry3d& T = T_skull_link.at(link->name);
    h.pivot_skull_m = T.translation();
    h.axis_skull = (T.linear() * Eigen::Vector3d(joint->axis.x, joint->axis.y, joint->axis.z)).normalized();
    model.hinges.push_back(h);
  }

  // ---- Force elements and constraints from the YAML. -------------------------------------------------
  YAML::Node doc;
  try {
    doc = YAML::LoadFile(muscles_file.string());
  } catch (const YAML::Exception& e) {
    ErrorContext c;
    c.file = muscles_file.string();
    c.line = e.mark.line >= 0 ? e.mark.line + 1 : 0;
    throw Error(e.msg, c);
  }
  const scene::Params root_p(doc, muscles_file, "");
  model.gravity_m_per_s2 = root_p.vec3("gravity_m_per_s2");
  model.head_pivot_skull_m = root_p.vec3("head_pivot_m");

  auto attachment = [&](const scene::Params& p, const std::string& key) {
    const scene::Params a = p.child(key);
    Attachment out;
    const std::string body = a.text("body");
    bool found = false;
    for (std::size_t i = 0; i < model.bodies.size(); ++i)
      if (model.bodies[i].name == body) out.body = static_cast<int>(i), found = true;
    if (!found) a.fail("body", "no body '" + body + "' in " + urdf_file.filename().string());
    out.point_body_m = a.vec3("point_m");  // in S for now
    a.finish();
    return out;
  };
  // S point → body frame (ground bodies keep S).
  auto to_body = [&](Attachment a) {
    a.point_body_m = model.bodies[a.body].T_skull_body.inverse() * a.point_body_m;
    return a;
  };
  auto mirror = [&](Attachment a) {
    a.point_body_m = mirrored(a.point_body_m);
    return a;
  };

  const int mandible = model.body("mandible"), hyoid = model.body("hyoid");
  const scene::Params marks = root_p.child("landmarks");
  const Eigen::Vector3d condyle_r = marks.vec3("condyle_right_m");
  model.upper_incisor_skull_m = marks.vec3("upper_incisor_m");
  model.lower_incisor = to_body({mandible, model.upper_incisor_skull_m});
  model.hyoid_tip = to_body({hyoid, marks.vec3("hyoid_tip_m")});
  model.menton = to_body({mandible, marks.vec3("menton_m")});
  marks.finish();

  const scene::Params tmj = root_p.child("tmj");
  const double incline = tmj.number("incline_deg", scene::Range::closed(0.0, 89.0)) * kPi / 180.0;
  tmj.finish();
  const Eigen::Vector3d n_tmj(0.0, std::sin(incline), std::cos(incline));  // ⟂ x and (0, cos, −sin)
  model.planes.push_back({"tmj_right", to_body({mandible, condyle_r}), condyle_r, n_tmj, false});
  model.planes.push_back({"tmj_left", to_body({mandible, mirrored(condyle_r)}), mirrored(condyle_r), n_tmj, false});
  // Posterior stop of each condyle: it may slide forward-down the eminence from its reference (fossa)
  // position but not behind it (the postglenoid process), a unilateral row along the condylar path.
  const Eigen::Vector3d path_tmj(0.0, std::cos(incline), -std::sin(incline));
  model.planes.push_back({"fossa_right", to_body({mandible, condyle_r}), condyle_r, path_tmj, true});
  model.planes.push_back({"fossa_left", to_body({mandible, mirrored(condyle_r)}), mirrored(condyle_r), path_tmj, true});
  // Dental contact: unilateral rows of lower-tooth points against the occlusal plane through the upper
  // mid-incisor (spec §3.2), the incisor ("bite") and optionally one first-molar cusp per side (N-point
  // contact, §3.3 reduced to the points that touch at intercuspal position). A molar point is given by its
  // (x, y) in S and lies on the plane in the reference (teeth together) posture.
  const scene::Params bite = root_p.child("bite");
  const double tilt = bite.number("tilt_deg", scene::Range::closed(-45.0, 45.0)) * kPi / 180.0;
  const Eigen::Vector3d n_bite(0.0, -std::sin(tilt), -std::cos(tilt));
  model.planes.push_back({"bite", model.lower_incisor, model.upper_incisor_skull_m, n_bite, true});
  if (bite.has("molar_xy_m")) {
    const std::vector<double> xy = bite.numbers("molar_xy_m");
    if (xy.size() != 2 || !(xy[0] > 0.0)) bite.fail("molar_xy_m", "expected [x > 0 (right side), y] in metres");
    const Eigen::Vector3d& o = model.upper_incisor_skull_m;
    const Eigen::Vector3d molar(xy[0], xy[1], o.z() - n_bite.y() * (xy[1] - o.y()) / n_bite.z());  // n̂ᵀ(p − o) = 0
    model.planes.push_back({"bite_molar_right", to_body({mandible, molar}), molar, n_bite, true});
    model.planes.push_back({"bite_molar_left", to_body({mandible, mirrored(molar)}), mirrored(molar), n_bite, true});
  }
  bite.finish();

  const scene::Params damping = root_p.child("damping");
  for (const std::string& name : damping.keys()) {
    const scene::Params d = damping.child(name);
    int b = -1;
    for (std::size_t i = 0; i < model.bodies.size(); ++i)
      if (model.bodies[i].name == name && !model.bodies[i].fixed) b = static_cast<int>(i);
    if (b < 0) damping.fail(name, "no dynamic body of this name");
    model.bodies[b].linear_damping_per_s = d.number("linear_per_s", scene::Range::non_negative());
    model.bodies[b].angular_damping_per_s = d.number("angular_per_s", scene::Range::non_negative());
    d.finish();
  }
  model.bodies[model.body("skull")].follows_head = true;
  model.bodies[mandible].follows_head = true;

  const scene::Params defaults = root_p.child("muscle_defaults");
  const muscle::Law default_law =
      muscle::parse_law(defaults.choice("law", {"peck", "zajac", "linear"}, "peck"), "muscle_defaults.law");
  const double default_passive = defaults.number("passive_fraction", scene::Range::non_negative());
  const double default_damping = defaults.number("damping_Ns_per_m", scene::Range::non_negative());
  defaults.finish();

  std::map<std::string, std::vector<int>> pairs;  // pair name → muscle indices
  const scene::Params muscles = root_p.child("muscles");
  for (const std::string& name : muscles.keys()) {
    const scene::Params m = muscles.child(name);
    MuscleElement base;
    base.origin = attachment(m, "origin");
    base.insertion = attachment(m, "insertion");
    base.params.law = muscle::parse_law(m.choice("law", {"peck", "zajac", "linear"}, muscle::law_name(default_law)),
                                        "muscles." + name + ".law");
    base.params.max_force_N = m.number("max_force_N", scene::Range::non_negative());
    base.params.tendon_ratio = m.number("tendon_ratio", scene::Range::half_open(0.0, 1.0));
    const double ratio = m.number("length_ratio", scene::Range{1.0, 1e300, true, false});
    base.params.passive_fraction = m.number("passive_fraction", default_passive, scene::Range::non_negative());
    base.params.damping_Ns_per_m = m.number("damping_Ns_per_m", default_damping, scene::Range::non_negative());
    const bool bilateral = m.boolean("mirror", true);
    m.finish();
    std::vector<std::pair<std::string, MuscleElement>> sides;
    if (bilateral) {
      MuscleElement l = base;
      l.origin = mirror(l.origin);
      l.insertion = mirror(l.insertion);
      sides = {{"r_" + name, base}, {"l_" + name, l}};
    } else {
      sides = {{name, base}};
    }
    for (auto& [side_name, e] : sides) {
      e.name = side_name;
      const double length = (e.origin.point_body_m - e.insertion.point_body_m).norm();  // in S
      if (!(length > 1e-6)) muscles.fail(name, "origin and insertion coincide (zero-length muscle)");
      e.params.optimal_length_m = length;
      e.params.max_length_m = ratio * length;
      muscle::validate(e.params, "muscles." + name);
      e.origin = to_body(e.origin);
      e.insertion = to_body(e.insertion);
      pairs[name].push_back(static_cast<int>(model.muscles.size()));
      model.muscles.push_back(e);
    }
  }
  for (const auto& [name, members] : pairs)
    if (members.size() == 2) model.groups.push_back({name, members});

  const scene::Params membranes = root_p.child("membranes");
  const double k = membranes.number("stiffness_N_per_m", scene::Range::positive());
  const double c = membranes.number("damping_Ns_per_m", scene::Range::non_negative());
  const scene::Params strands = membranes.child("strands");
  for (const std::string& name : strands.keys()) {
    const scene::Params s = strands.child(name);
    Strand r{"r_" + name, attachment(s, "a"), attachment(s, "b"), s.number("stiffness_N_per_m", k, scene::Range::positive()),
             s.number("damping_Ns_per_m", c, scene::Range::non_negative()), 0.0, false};
    s.finish();
    Strand l{"l_" + name, mirror(r.a), mirror(r.b), r.stiffness_N_per_m, r.damping_Ns_per_m, 0.0, false};
    for (Strand* st : {&r, &l}) {
      st->rest_length_m = (st->a.point_body_m - st->b.point_body_m).norm();
      if (!(st->rest_length_m > 1e-6)) strands.fail(name, "strand end points coincide");
      st->a = to_body(st->a);
      st->b = to_body(st->b);
      model.strands.push_back(*st);
    }
  }
  membranes.finish();
  // Ligaments: tension-only strands, slack until stretched to slack_ratio × their reference length.
  if (root_p.has("ligaments")) {
    const scene::Params ligaments = root_p.child("ligaments");
    for (const std::string& name : ligaments.keys()) {
      const scene::Params s = ligaments.child(name);
      Strand r{"r_" + name, attachment(s, "a"), attachment(s, "b"), s.number("stiffness_N_per_m", scene::Range::positive()),
               s.number("damping_Ns_per_m", 0.0, scene::Range::non_negative()), 0.0, true};
      const double slack_ratio = s.number("slack_ratio", scene::Range::closed(1.0, 5.0));
      s.finish();
      Strand l{"l_" + name, mirror(r.a), mirror(r.b), r.stiffness_N_per_m, r.damping_Ns_per_m, 0.0, true};
      for (Strand* st : {&r, &l}) {
        st->rest_length_m = slack_ratio * (st->a.point_body_m - st->b.point_body_m).norm();
        if (!(st->rest_length_m > 1e-6)) ligaments.fail(name, "ligament end points coincide");
        st->a = to_body(st->a);
        st->b = to_body(st->b);
        model.strands.push_back(*st);
      }
    }
  }

  // Muscle length limits: beyond l_max a listed muscle's fibres are at their maximal length (the spec's
  // Peck passive ramp ends there, f_P = 1) and the muscle–tendon unit stretches only in its tendon. Each
  // limit is a tension-only strand along the muscle, slack up to l_max, of the tendon's stiffness
  // k = F_max / (ε₀ r_t l_opt), ε₀ the tendon strain at F_max (3.3 %, Zajac 1989, Crit. Rev. Biomed. Eng.
  // 17). Only muscles with a tendon (r_t > 0) can be listed.
  if (root_p.has("muscle_length_limits")) {
    const scene::Params lim = root_p.child("muscle_length_limits");
    const double strain = lim.number("tendon_strain_at_max_force", scene::Range{0.0, 1.0, true, false});  // (0, 1]
    const double c_lim = lim.number("damping_Ns_per_m", 0.0, scene::Range::non_negative());
    std::istringstream list(lim.text("muscles"));
    std::string member;
    while (list >> member) {
      const auto it = pairs.find(member);
      if (it == pairs.end()) lim.fail("muscles", "'" + member + "' is not a muscle of this file");
      for (int i : it->second) {
        const MuscleElement& e = model.muscles[i];
        if (!(e.params.tendon_ratio > 0.0)) lim.fail("muscles", "'" + member + "' has no tendon (tendon_ratio 0)");
        const double k_tendon = e.params.max_force_N / (strain * e.params.tendon_ratio * e.params.optimal_length_m);
        model.strands.push_back({e.name + "_limit", e.origin, e.insertion, k_tendon, c_lim, e.params.max_length_m, true});
      }
    }
    lim.finish();
  }

  const scene::Params groups = root_p.child("groups");
  for (const std::string& name : groups.keys()) {
    std::istringstream list(groups.text(name));
    muscle::Group g{name, {}};
    std::string member;
    while (list >> member) {
      const auto it = pairs.find(member);
      if (it == pairs.end()) groups.fail(name, "'" + member + "' is not a muscle of this file");
      g.members.insert(g.members.end(), it->second.begin(), it->second.end());
    }
    model.groups.push_back(g);
  }
  root_p.finish();
  return model;
}

}  // namespace tessera::rigid
