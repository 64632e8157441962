#include "sim/physics/urdf_model.hpp"

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>

#include "sim/core/format.hpp"
#include "sim/physics/mesh.hpp"

namespace tracklab {

namespace {

[[noreturn]] void fail(const std::filesystem::path& file, const std::string& what) {
  throw std::runtime_error(file.string() + ": " + what);
}

// urdfdom reports through console_bridge; collect its messages to put them in our exception.
class CaptureHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level < console_bridge::CONSOLE_BRIDGE_LOG_WARN) return;
    if (!messages.empty()) messages += "; ";
    messages += text;
  }
  std::string messages;
};

std::mutex urdfdom_mutex;  // console_bridge's handler is process-global

bool finite(const Eigen::Isometry3d& t) {
  return t.matrix().allFinite();
}

Eigen::Isometry3d to_iso(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  Eigen::Quaterniond q(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z);
  if (q.coeffs().allFinite() && q.norm() > 0)
    t.linear() = q.normalized().toRotationMatrix();
  else
    t.linear() = Eigen::Matrix3d::Constant(std::nan(""));  // caught by the finiteness check
  return t;
}

Geometry to_geometry(const urdf::GeometrySharedPtr& g, const std::filesystem::path& file,
                     const std::string& where) {
  if (!g) fail(file, where + ": no geometry");
  Geometry out;
  switch (g->type) {
    case urdf::Geometry::BOX: {
      auto b = std::static_pointer_cast<urdf::Box>(g);
      out.type = Geometry::Type::Box;
      out.size = Eigen::Vector3d(b->dim.x, b->dim.y, b->dim.z);
      break;
    }
    case urdf::Geometry::CYLINDER: {
      auto c = std::static_pointer_cast<urdf::Cylinder>(g);
      out.type = Geometry::Type::Cylinder;
      out.size = Eigen::Vector3d(c->radius, c->radius, c->length);
      break;
    }
    case urdf::Geometry::SPHERE: {
      auto s = std::static_pointer_cast<urdf::Sphere>(g);
      out.type = Geometry::Type::Sphere;
      out.size = Eigen::Vector3d::Constant(s->radius);
      break;
    }
    case urdf::Geometry::MESH: {
      auto m = std::static_pointer_cast<urdf::Mesh>(g);
      out.type = Geometry::Type::Mesh;
      out.size = Eigen::Vector3d(m->scale.x, m->scale.y, m->scale.z);
      out.mesh = m->filename;
      break;
    }
  }
  if (!out.size.allFinite() || (out.size.array() <= 0).any())
    fail(file, where + ": geometry dimensions must be finite and > 0");
  return out;
}

// Positive definite, with a relative floor so round-off on a valid tensor never trips it.

// urdfdom reads some numbers leniently ("nan" as a mass becomes 0): check every numeric
// attribute's tokens ourselves before it sees them.
void check_numbers(const std::string& xml, const std::filesystem::path& file) {
  static const std::set<std::string> numeric = {
      "xyz",    "rpy",      "value",   "ixx",      "ixy",    "ixz",   "iyy",
      "iyz",    "izz",      "size",    "radius",   "length", "lower", "upper",
      "effort", "velocity", "damping", "friction", "rgba",   "scale"};
  // Each attribute: NAME = "VALUE" (or 'VALUE'); a plain scan, no XML semantics needed.
  for (size_t eq = xml.find('='); eq != std::string::npos; eq = xml.find('=', eq + 1)) {
    size_t e = eq;
    while (e > 0 && std::isspace(static_cast<unsigned char>(xml[e - 1]))) --e;
    size_t b = e;
    while (b > 0 && (std::isalnum(static_cast<unsigned char>(xml[b - 1])) || xml[b - 1] == '_'))
      --b;
    size_t q = eq + 1;
    while (q < xml.size() && std::isspace(static_cast<unsigned char>(xml[q]))) ++q;
    if (b == e || q >= xml.size() || (xml[q] != '"' && xml[q] != '\'')) continue;
    const size_t close = xml.find(xml[q], q + 1);
    if (close == std::string::npos) return;  // malformed: urdfdom will say so
    const std::string name = xml.substr(b, e - b);
    if (!numeric.count(name)) continue;
    const std::string value = xml.substr(q + 1, close - q - 1);
    std::istringstream tokens(value);
    std::string tok;
    while (tokens >> tok) {
      char* end = nullptr;
      const double v = std::strtod(tok.c_str(), &end);
      if (end == tok.c_str() || *end != '\0' || !std::isfinite(v)) {
        const auto line = 1 + std::count(xml.begin(), xml.begin() + static_cast<long>(b), '\n');
        fail(file, "line " + std::to_string(line) + ": " + name + "=\"" + value +
                       "\": expected finite numbers");
      }
    }
  }
}

// The deepest element nesting a URDF may have: robot > link > visual > geometry > mesh is 5, a
// <gazebo> block a few more. TinyXML parses recursively, so 50 000 nested elements overflowed
// the stack: the depth is counted here, in one pass, before any parser sees the text.
constexpr int kMaxUrdfDepth = 100;

void check_depth(const std::string& xml, const std::filesystem::path& file) {
  int depth = 0;
  for (std::size_t at = xml.find('<'); at != std::string::npos; at = xml.find('<', at + 1)) {
    if (xml.compare(at, 4, "<!--") == 0) {
      at = xml.find("-->", at + 4);
    } else if (xml.compare(at, 9, "<![CDATA[") == 0) {
      at = xml.find("]]>", at + 9);
    } else if (xml.compare(at, 2, "</") == 0) {
      --depth;
      at = xml.find('>', at);
    } else if (xml.compare(at, 2, "<?") == 0 || xml.compare(at, 2, "<!") == 0) {
      at = xml.find('>', at);
    } else {
      // An element: attribute values may hold '>' only quoted, so scan to the unquoted '>'.
      char quote = 0;
      std::size_t end = at + 1;
      for (; end < xml.size(); ++end) {
        const char c = xml[end];
        if (quote) {
          if (c == quote) quote = 0;
        } else if (c == '"' || c == '\'') {
          quote = c;
        } else if (c == '>') {
          break;
        }
      }
      if (end >= xml.size()) return;  // unterminated: the parser reports it
      if (xml[end - 1] != '/' && ++depth > kMaxUrdfDepth)
        fail(file, "elements nested more than " + std::to_string(kMaxUrdfDepth) + " deep (line " +
                       std::to_string(1 + std::count(xml.begin(), xml.begin() + at, '\n')) +
                       "): not a URDF");
      at = end;
    }
    if (at == std::string::npos) return;
  }
}

// Xacro (ROS's XML macro language) is not URDF: its ${...} and $(arg ...) reach urdfdom as text.
// Refused with the first line that uses it and how to expand it. Comments are skipped and a bare
// xmlns:xacro declaration is harmless: published plain URDFs often keep both from their xacro.
void refuse_xacro(const std::string& xml, const std::filesystem::path& file) {
  std::string text = xml;  // comments blanked, newlines kept for the line numbers
  for (size_t open = text.find("<!--"); open != std::string::npos; open = text.find("<!--", open)) {
    const size_t close = text.find("-->", open + 4);
    const size_t end = close == std::string::npos ? text.size() : close + 3;
    for (size_t i = open; i < end; ++i)
      if (text[i] != '\n') text[i] = ' ';
    open = end;
  }
  for (const char* mark : {"<xacro:", "$(", "${"}) {
    const size_t at = text.find(mark);
    if (at == std::string::npos) continue;
    const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(at), '\n');
    fail(file, "line " + std::to_string(line) + ": '" + mark +
                   "': this is a xacro file, not plain URDF; expand it first with ROS's xacro "
                   "tool: `xacro " +
                   file.filename().string() +
                   " > robot.urdf` (add NAME:=VALUE "
                   "for its arguments), then load robot.urdf");
  }
}

// <gazebo reference="LINK"> blocks: mu1, mu2, kp, kd as Gazebo classic reads them. A block for
// a joint or for the whole model (no reference) holds no contact material and is skipped.
void read_gazebo(const std::string& xml, const std::filesystem::path& file, UrdfModel& model,
                 const urdf::ModelInterface& parsed) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  const TiXmlElement* robot = doc.RootElement();
  if (!robot) return;
  for (const TiXmlElement* g = robot->FirstChildElement("gazebo"); g;
       g = g->NextSiblingElement("gazebo")) {
    const char* ref = g->Attribute("reference");
    if (!ref) continue;
    const std::string where =
        "line " + std::to_string(g->Row()) + ": <gazebo reference=\"" + ref + "\">";
    const int l = model.link_index(ref);
    if (l < 0) {
      if (parsed.getJoint(ref)) continue;
      fail(file, where + ": no link (or joint) of that name");
    }
    auto number = [&](const char* tag, bool positive) -> std::optional<double> {
      const TiXmlElement* e = g->FirstChildElement(tag);
      if (!e) return std::nullopt;
      const char* text = e->GetText();
      char* end = nullptr;
      const double v = text ? std::strtod(text, &end) : std::nan("");
      while (end && std::isspace(static_cast<unsigned char>(*end))) ++end;
      if (!text || end == text || *end != '\0' || !std::isfinite(v) || v < 0 ||
          (positive && v == 0))
        fail(file, where + ": <" + tag + ">" + (text ? text : "") + "</" + tag +
                       ">: expected a finite number " + (positive ? "> 0" : ">= 0"));
      return v;
    };
    ContactParams& c = model.links[l].contact;
    const auto mu1 = number("mu1", false), mu2 = number("mu2", false);
    // Gazebo's ODE has a friction pyramid (mu1 along fdir1, mu2 across); Bullet's cone is round:
    // the smaller one, so neither direction grips more than the URDF says.
    if (mu1 && mu2)
      c.friction = std::min(*mu1, *mu2);
    else if (mu1 || mu2)
      c.friction = mu1 ? *mu1 : *mu2;
    c.stiffness = number("kp", true);
    c.damping = number("kd", false);
    if (c.damping && !c.stiffness) c.damping.reset();  // Bullet takes the pair together
  }
}

// A mesh geometry's file resolved and checked; a collision mesh's vertices read and scaled.
void resolve_mesh(Geometry& g, std::vector<Eigen::Vector3d>* points,
                  const std::filesystem::path& file,
                  const std::vector<std::filesystem::path>& search, const std::string& where) {
  if (g.type != Geometry::Type::Mesh) return;
  std::filesystem::path path;
  try {
    path = resolve_mesh_uri(g.mesh, file.parent_path(), search);
    if (points) {
      *points = load_mesh_vertices(path);
      for (auto& p : *points) p = p.cwiseProduct(g.size);
    } else {
      // A visual mesh is read as a mesh too, so that a file that is none (/etc/passwd) is refused
      // when the URDF loads, not only when a run renders it.
      load_mesh_vertices(path);
    }
  } catch (const std::runtime_error& e) {
    fail(file, where + " mesh '" + g.mesh + "': " + e.what());
  }
  g.mesh = path.string();
}

}  // namespace

bool positive_definite(const Eigen::Matrix3d& inertia) {
  if (!inertia.allFinite()) return false;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(inertia, Eigen::EigenvaluesOnly);
  const Eigen::Vector3d l = es.eigenvalues();
  return l.minCoeff() > 1e-12 * std::max(1.0, l.maxCoeff());
}

ContactParams ContactParams::merged(const ContactParams& over) const {
  ContactParams out = *this;
  if (over.friction) out.friction = over.friction;
  if (over.rolling_friction) out.rolling_friction = over.rolling_friction;
  if (over.restitution) out.restitution = over.restitution;
  if (over.stiffness) {
    out.stiffness = over.stiffness;
    out.damping = over.damping;
  }
  return out;
}

int UrdfModel::link_index(const std::string& n) const {
  for (size_t i = 0; i < links.size(); ++i)
    if (links[i].name == n) return static_cast<int>(i);
  return -1;
}

int UrdfModel::joint_index(const std::string& n) const {
  for (size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == n) return static_cast<int>(i);
  return -1;
}

double UrdfModel::total_mass() const {
  double m = 0;
  for (const auto& l : links) m += l.mass;
  return m;
}

UrdfModel load_urdf(const std::filesystem::path& file, const UrdfLoadOptions& options) {
  std::ifstream in(file);
  if (!in) fail(file, "cannot open the URDF file");
  std::stringstream buf;
  buf << in.rdbuf();
  return parse_urdf(buf.str(), file, options);
}

UrdfModel parse_urdf(const std::string& xml, const std::filesystem::path& file,
                     const UrdfLoadOptions& options) {
  check_depth(xml, file);
  refuse_xacro(xml, file);
  check_numbers(xml, file);
  const auto search = package_search_path(options.package_path);

  urdf::ModelInterfaceSharedPtr parsed;
  std::string messages;
  {
    std::lock_guard<std::mutex> lock(urdfdom_mutex);
    CaptureHandler capture;
    console_bridge::useOutputHandler(&capture);
    try {
      parsed = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      capture.messages += e.what();
    }
    console_bridge::restorePreviousOutputHandler();
    messages = capture.messages;
  }
  if (!parsed) fail(file, "not a valid URDF: " + (messages.empty() ? "urdfdom failed" : messages));
  // A closed chain makes urdfdom's links own each other (child_links are shared pointers), a
  // cycle that would never be freed (found by tests/physics/urdf_fuzz): cut them on the way out.
  struct CutCycles {
    urdf::ModelInterface& m;
    ~CutCycles() {
      for (auto& [name, link] : m.links_)
        if (link) link->child_links.clear();
    }
  } cut{*parsed};
  if (!parsed->getRoot()) fail(file, "URDF has no root link");
  // urdfdom links a child to every joint that names it, keeping the last as its parent: a link
  // with two parents would be walked (and built) once per parent. Only trees are accepted.
  std::map<std::string, const urdf::Joint*> parent_of;  // child link -> first joint into it
  for (const auto& [name, joint] : parsed->joints_) {
    if (!joint) continue;
    const auto [it, fresh] = parent_of.emplace(joint->child_link_name, joint.get());
    if (!fresh)
      fail(file, "link '" + joint->child_link_name + "' has two parents: joint '" +
                     it->second->name + "' (from '" + it->second->parent_link_name +
                     "') and joint '" + joint->name + "' (from '" + joint->parent_link_name +
                     "'); closed chains are not supported, the URDF must be a tree");
    if (joint->child_link_name == joint->parent_link_name)
      fail(file, "joint '" + joint->name + "' joins link '" + joint->parent_link_name +
                     "' to itself; the URDF must be a tree");
  }

  UrdfModel model;
  model.name = parsed->getName();
  model.file = file;

  // Depth-first from the root so every parent precedes its children (deterministic: urdfdom keeps
  // children in name order).
  std::vector<std::pair<urdf::LinkConstSharedPtr, int>> stack{{parsed->getRoot(), -1}};
  std::set<std::string> visited;  // each link once, whatever urdfdom's tree says
  while (!stack.empty()) {
    auto [link, parent_joint] = stack.back();
    stack.pop_back();
    if (!visited.insert(link->name).second)
      fail(file, "link '" + link->name + "' is reached twice (through joint '" +
                     (parent_joint >= 0 ? model.joints[parent_joint].name : std::string("?")) +
                     "'); closed chains are not supported, the URDF must be a tree");
    const int index = static_cast<int>(model.links.size());
    UrdfLink out;
    out.name = link->name;
    out.parent_joint = parent_joint;
    const std::string where = "link '" + link->name + "'";
    if (link->inertial) {
      const urdf::Inertial& i = *link->inertial;
      out.has_inertial = true;
      out.mass = i.mass;
      out.inertial_origin = to_iso(i.origin);
      out.inertia << i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz;
      if (!std::isfinite(out.mass) || !finite(out.inertial_origin) || !out.inertia.allFinite())
        fail(file, where + ": inertial has a non-finite value");
      if (out.mass <= 0)
        fail(file, where + ": mass must be > 0 kg, got " + std::to_string(out.mass));
      if (!positive_definite(out.inertia))
        fail(file, where + ": inertia tensor is not positive definite");
    }
    for (const auto& v : link->visual_array) {
      UrdfVisual vis;
      vis.geometry = to_geometry(v->geometry, file, where + " visual");
      resolve_mesh(vis.geometry, nullptr, file, search, where + " visual");
      vis.origin = to_iso(v->origin);
      if (!finite(vis.origin)) fail(file, where + ": visual origin has a non-finite value");
      if (v->material) {
        const auto& c = v->material->color;
        vis.rgba = Eigen::Vector4d(c.r, c.g, c.b, c.a);
        if (!vis.rgba.allFinite()) fail(file, where + ": material colour has a non-finite value");
      }
      out.visuals.push_back(vis);
    }
    for (const auto& c : link->collision_array) {
      UrdfCollision col;
      col.geometry = to_geometry(c->geometry, file, where + " collision");
      resolve_mesh(col.geometry, &col.points, file, search, where + " collision");
      col.origin = to_iso(c->origin);
      if (!finite(col.origin)) fail(file, where + ": collision origin has a non-finite value");
      out.collisions.push_back(col);
    }
    model.links.push_back(std::move(out));

    // Push in reverse so children come out in urdfdom's order.
    for (auto it = link->child_joints.rbegin(); it != link->child_joints.rend(); ++it) {
      const urdf::Joint& j = **it;
      UrdfJoint joint;
      joint.name = j.name;
      joint.parent = index;
      const std::string jwhere = "joint '" + j.name + "'";
      switch (j.type) {
        case urdf::Joint::FIXED:
          joint.type = UrdfJoint::Type::Fixed;
          break;
        case urdf::Joint::CONTINUOUS:
          joint.type = UrdfJoint::Type::Continuous;
          break;
        case urdf::Joint::REVOLUTE:
          joint.type = UrdfJoint::Type::Revolute;
          break;
        case urdf::Joint::PRISMATIC:
          joint.type = UrdfJoint::Type::Prismatic;
          break;
        default:
          fail(file, jwhere + ": unsupported joint type (fixed, continuous, revolute, prismatic)");
      }
      joint.origin = to_iso(j.parent_to_joint_origin_transform);
      if (!finite(joint.origin)) fail(file, jwhere + ": origin has a non-finite value");
      joint.axis = Eigen::Vector3d(j.axis.x, j.axis.y, j.axis.z);
      if (joint.type != UrdfJoint::Type::Fixed) {
        if (!joint.axis.allFinite() || joint.axis.norm() < 1e-9)
          fail(file, jwhere + ": axis must be a finite non-zero vector");
        joint.axis.normalize();
      }
      if (joint.type == UrdfJoint::Type::Revolute || joint.type == UrdfJoint::Type::Prismatic) {
        if (!j.limits) fail(file, jwhere + ": needs <limit lower upper>");
        joint.lower = j.limits->lower;
        joint.upper = j.limits->upper;
        if (!std::isfinite(joint.lower) || !std::isfinite(joint.upper) || joint.lower > joint.upper)
          fail(file, jwhere + ": limits must be finite with lower <= upper");
      }
      if (j.dynamics) {
        joint.damping = j.dynamics->damping;
        joint.friction = j.dynamics->friction;
        if (!std::isfinite(joint.damping) || !std::isfinite(joint.friction) || joint.damping < 0 ||
            joint.friction < 0)
          fail(file, jwhere + ": dynamics damping and friction must be finite and >= 0");
      }
      const int jindex = static_cast<int>(model.joints.size());
      model.joints.push_back(joint);
      auto child = parsed->getLink(j.child_link_name);
      if (!child) fail(file, jwhere + ": child link '" + j.child_link_name + "' not found");
      stack.emplace_back(child, jindex);
    }
  }
  // A loop of links with no way back to the root (A -> B -> A) has no parentless link, so
  // urdfdom does not see a second root; it would be silently left out.
  for (const auto& [name, link] : parsed->links_)
    if (!visited.count(name)) {
      const auto it = parent_of.find(name);
      fail(file, "link '" + name + "' is not in the tree of the root link '" +
                     parsed->getRoot()->name + "'" +
                     (it != parent_of.end()
                          ? " (its joint '" + it->second->name + "' is part of a closed chain)"
                          : std::string()) +
                     "; the URDF must be one tree");
    }
  for (size_t l = 0; l < model.links.size(); ++l)
    if (model.links[l].parent_joint >= 0)
      model.joints[model.links[l].parent_joint].child = static_cast<int>(l);
  read_gazebo(xml, file, model, *parsed);
  return model;
}

void apply(UrdfModel& model, const BodyVariation& v) {
  auto bad = [](const std::string& what) { throw std::invalid_argument(what); };
  if (!std::isfinite(v.mass_scale) || !(v.mass_scale > 0))
    bad("mass_scale: expected a finite number > 0, got " + format_number(v.mass_scale));
  if (!std::isfinite(v.inertia_scale) || !(v.inertia_scale > 0))
    bad("inertia_scale: expected a finite number > 0, got " + format_number(v.inertia_scale));
  if (!std::isfinite(v.payload_mass) || v.payload_mass < 0)
    bad("payload.mass: expected a finite number >= 0 kg, got " + format_number(v.payload_mass));
  if (!v.payload_position.allFinite()) bad("payload position: expected finite numbers (m)");
  if (model.links.empty()) bad("the model has no links");
  for (UrdfLink& link : model.links) {
    if (!link.has_inertial) continue;
    link.mass *= v.mass_scale;
    link.inertia *= v.mass_scale * v.inertia_scale;
  }
  if (v.payload_mass == 0) return;
  // A point mass: zero inertia about its own centre; the root body's tensor gains m d^2 terms
  // when the multibody merges fixed links into their parent.
  std::string name = "payload";
  while (model.link_index(name) >= 0) name += "_";
  UrdfLink link;
  link.name = name;
  link.parent_joint = static_cast<int>(model.joints.size());
  link.has_inertial = true;
  link.mass = v.payload_mass;
  link.inertial_origin.translation() = v.payload_position;
  UrdfJoint joint;
  joint.name = name + "_joint";
  while (model.joint_index(joint.name) >= 0) joint.name += "_";
  joint.type = UrdfJoint::Type::Fixed;
  joint.parent = 0;
  joint.child = static_cast<int>(model.links.size());
  model.joints.push_back(joint);
  model.links.push_back(link);  // last: its parent (the root) comes first, as the model requires
}

}  // namespace tracklab
