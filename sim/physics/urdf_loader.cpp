#include "sim/physics/urdf_loader.hpp"

#include <btBulletDynamicsCommon.h>
#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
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
#include "sim/physics/world.hpp"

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
bool positive_definite(const Eigen::Matrix3d& inertia) {
  if (!inertia.allFinite()) return false;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(inertia, Eigen::EigenvaluesOnly);
  const Eigen::Vector3d l = es.eigenvalues();
  return l.minCoeff() > 1e-12 * std::max(1.0, l.maxCoeff());
}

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

// ---------------------------------------------------------------------------------------------

namespace {

btVector3 bt(const Eigen::Vector3d& v) {
  return btVector3(v.x(), v.y(), v.z());
}
Eigen::Vector3d eig(const btVector3& v) {
  return Eigen::Vector3d(v.x(), v.y(), v.z());
}

btQuaternion bt_quat(const Eigen::Matrix3d& r) {
  Eigen::Quaterniond q(r);
  return btQuaternion(q.x(), q.y(), q.z(), q.w());
}

btTransform bt(const Eigen::Isometry3d& t) {
  return btTransform(bt_quat(t.linear()), bt(Eigen::Vector3d(t.translation())));
}

Eigen::Isometry3d eig(const btTransform& t) {
  const btQuaternion q = t.getRotation();
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).toRotationMatrix();
  out.translation() = eig(t.getOrigin());
  return out;
}

// A collision mesh as Bullet's convex hull of its vertices (a wheel or caster mesh is convex
// enough; a concave body would need a decomposition that no published diff-drive URDF needs).
std::unique_ptr<btConvexInternalShape> make_hull(const std::vector<Eigen::Vector3d>& points) {
  auto hull = std::make_unique<btConvexHullShape>();
  for (const auto& p : points) hull->addPoint(bt(p), false);
  hull->recalcLocalAabb();
  hull->optimizeConvexHull();
  return hull;
}

// Each collider's compound children: which URDF link each came from and its contact material.
// The collider's user pointer points here, for the contact callback and links_in_contact().
struct ColliderMaterial {
  std::vector<int> child_link;
  std::vector<ContactParams> child;
};

// Bullet asks this for every new or refreshed contact point of a collider flagged
// CF_CUSTOM_MATERIAL_CALLBACK (only those with a link's own material): the compound child's
// material replaces the collider's, combined with the other object's as Bullet combines them.
void apply_material(btManifoldPoint& cp, const btCollisionObject* self, int index,
                    const btCollisionObject* other) {
  if (!(self->getCollisionFlags() & btCollisionObject::CF_CUSTOM_MATERIAL_CALLBACK)) return;
  const auto* m = static_cast<const ColliderMaterial*>(self->getUserPointer());
  if (!m || index < 0 || index >= static_cast<int>(m->child.size())) return;
  const ContactParams& c = m->child[index];
  const double f = c.friction.value_or(self->getFriction());
  const double rf = c.rolling_friction.value_or(self->getRollingFriction());
  const double e = c.restitution.value_or(self->getRestitution());
  constexpr double kMax = 10;  // Bullet's own clamp (btManifoldResult MAX_FRICTION)
  cp.m_combinedFriction = std::clamp(f * other->getFriction(), -kMax, kMax);
  cp.m_combinedRollingFriction =
      std::clamp(rf * other->getFriction() + other->getRollingFriction() * f, -kMax, kMax);
  cp.m_combinedRestitution = e * other->getRestitution();
  if (c.stiffness) {
    cp.m_combinedContactStiffness1 = *c.stiffness;
    cp.m_combinedContactDamping1 = c.damping.value_or(0);
    cp.m_contactPointFlags |= BT_CONTACT_FLAG_CONTACT_STIFFNESS_DAMPING;
  }
}

bool contact_added(btManifoldPoint& cp, const btCollisionObjectWrapper* w0, int, int i0,
                   const btCollisionObjectWrapper* w1, int, int i1) {
  apply_material(cp, w0->getCollisionObject(), i0, w1->getCollisionObject());
  apply_material(cp, w1->getCollisionObject(), i1, w0->getCollisionObject());
  return true;
}

// Every link's material: the URDF's <gazebo> values under the options' (the profile's), checked.
std::vector<ContactParams> link_materials(const UrdfModel& model, const MultiBodyOptions& options,
                                          const std::filesystem::path& file) {
  for (const auto& [name, c] : options.link_contact)
    if (model.link_index(name) < 0)
      throw std::runtime_error(file.string() + ": contact material for link '" + name +
                               "': no such link");
  std::vector<ContactParams> out;
  for (const UrdfLink& link : model.links) {
    ContactParams c = link.contact;
    if (auto it = options.link_contact.find(link.name); it != options.link_contact.end())
      c = c.merged(it->second);
    auto check = [&](const std::optional<double>& v, const char* key, double hi) {
      if (v && !(std::isfinite(*v) && *v >= 0 && *v <= hi))
        throw std::runtime_error(file.string() + ": link '" + link.name + "' contact " + key +
                                 ": expected a finite number in [0, " + format_number(hi) +
                                 "], got " + format_number(*v));
    };
    check(c.friction, "friction", 10);
    check(c.rolling_friction, "rolling_friction", 1);
    check(c.restitution, "restitution", 1);
    check(c.stiffness, "stiffness", 1e12);
    check(c.damping, "damping", 1e9);
    if (c.stiffness && !(*c.stiffness > 0))
      throw std::runtime_error(file.string() + ": link '" + link.name +
                               "' contact stiffness: expected a number > 0");
    out.push_back(c);
  }
  return out;
}

// Installed before main (Bullet's hook is one global pointer), so no thread ever sees it change;
// it acts only on flagged colliders, so robots without link materials step exactly as before.
const bool contact_callback_installed = [] {
  gContactAddedCallback = &contact_added;
  return true;
}();

}  // namespace

// One rigid body of the multibody: a movable-jointed link plus everything fixed to it.
struct Body {
  int root_link = 0;
  int parent_body = -1;  // -1 for the base
  int joint = -1;        // URDF joint into root_link, -1 for the base
  double mass = 0;
  Eigen::Isometry3d com =
      Eigen::Isometry3d::Identity();                    // principal inertial frame, root-link frame
  Eigen::Vector3d principal = Eigen::Vector3d::Zero();  // principal moments, kg m^2
};

struct UrdfMultiBody::Impl {
  std::vector<Body> bodies;                     // bodies[0] is the base; Bullet link = index - 1
  std::vector<int> link_body;                   // URDF link -> body
  std::vector<Eigen::Isometry3d> link_in_body;  // URDF link frame in its body's root-link frame
  std::vector<int> joint_bullet;                // URDF joint -> Bullet link, -1 if fixed
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
  std::vector<std::unique_ptr<btMultiBodyConstraint>> constraints;
  std::vector<std::pair<int, double>> damping;               // Bullet link, N m s/rad
  std::vector<std::unique_ptr<ColliderMaterial>> materials;  // per collider, same order
  std::vector<ContactParams> link_contact;                   // per URDF link, merged
  int hook = -1;
  mutable btAlignedObjectArray<btQuaternion> scratch_rot;
  mutable btAlignedObjectArray<btVector3> scratch_pos;

  Eigen::Isometry3d body_world(const btMultiBody& mb, int b) const {
    if (b == 0) return eig(mb.getBaseWorldTransform());
    return eig(mb.getLink(b - 1).m_cachedWorldTransform);
  }
};

UrdfMultiBody::UrdfMultiBody(World& world, UrdfModel model, const MultiBodyOptions& options)
    : world_(world), model_(std::move(model)), impl_(std::make_unique<Impl>()) {
  const auto& file = model_.file;
  Impl& im = *impl_;
  const size_t nl = model_.links.size();
  im.link_body.assign(nl, -1);
  im.link_in_body.assign(nl, Eigen::Isometry3d::Identity());
  im.joint_bullet.assign(model_.joints.size(), -1);

  for (const auto& [name, v] : options.joint_friction)
    if (model_.joint_index(name) < 0 || !std::isfinite(v) || v < 0)
      fail(file, "joint friction for '" + name + "': no such joint or not a finite value >= 0");
  for (const auto& [name, v] : options.joint_armature) {
    int j = model_.joint_index(name);
    if (j < 0 || model_.joints[j].type == UrdfJoint::Type::Fixed ||
        model_.joints[j].type == UrdfJoint::Type::Prismatic || !std::isfinite(v) || v < 0)
      fail(file, "armature for '" + name + "': needs a rotating joint and a finite value >= 0");
  }
  // Checked before anything is allocated: a throw from here on would leak the btMultiBody.
  im.link_contact = link_materials(model_, options, file);

  // Group links into bodies (parents come first in model_.links, so one pass suffices).
  for (size_t l = 0; l < nl; ++l) {
    const UrdfLink& link = model_.links[l];
    if (link.parent_joint < 0 || model_.joints[link.parent_joint].type != UrdfJoint::Type::Fixed) {
      Body b;
      b.root_link = static_cast<int>(l);
      b.joint = link.parent_joint;
      if (b.joint >= 0) {
        const int parent_link = model_.joints[b.joint].parent;
        b.parent_body = im.link_body[parent_link];
      }
      im.link_body[l] = static_cast<int>(im.bodies.size());
      im.bodies.push_back(b);
    } else {
      const UrdfJoint& j = model_.joints[link.parent_joint];
      im.link_body[l] = im.link_body[j.parent];
      im.link_in_body[l] = im.link_in_body[j.parent] * j.origin;
    }
  }
  for (size_t b = 1; b < im.bodies.size(); ++b)
    im.joint_bullet[im.bodies[b].joint] = static_cast<int>(b) - 1;

  // Mass properties of each body about its own centre of mass, in its root-link frame.
  for (size_t bi = 0; bi < im.bodies.size(); ++bi) {
    Body& b = im.bodies[bi];
    double mass = 0;
    Eigen::Vector3d moment = Eigen::Vector3d::Zero();
    for (size_t l = 0; l < nl; ++l) {
      if (im.link_body[l] != static_cast<int>(bi) || !model_.links[l].has_inertial) continue;
      const UrdfLink& link = model_.links[l];
      mass += link.mass;
      moment += link.mass * (im.link_in_body[l] * link.inertial_origin).translation();
    }
    const std::string where = "link '" + model_.links[b.root_link].name + "'";
    if (mass <= 0)
      fail(file, where + ": a moving body needs mass (no <inertial> on it or its fixed children)");
    const Eigen::Vector3d c = moment / mass;
    Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
    for (size_t l = 0; l < nl; ++l) {
      if (im.link_body[l] != static_cast<int>(bi) || !model_.links[l].has_inertial) continue;
      const UrdfLink& link = model_.links[l];
      const Eigen::Isometry3d f = im.link_in_body[l] * link.inertial_origin;
      const Eigen::Vector3d d = f.translation() - c;
      inertia += f.linear() * link.inertia * f.linear().transpose() +
                 link.mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
    }
    if (b.joint >= 0) {
      auto it = options.joint_armature.find(model_.joints[b.joint].name);
      // The root-link frame is the joint frame, so the axis is the joint's own.
      if (it != options.joint_armature.end()) {
        const Eigen::Vector3d& a = model_.joints[b.joint].axis;
        inertia += it->second * a * a.transpose();
      }
    }
    inertia = 0.5 * (inertia + inertia.transpose());
    if (!positive_definite(inertia)) fail(file, where + ": inertia is not positive definite");
    b.mass = mass;
    b.com = Eigen::Isometry3d::Identity();
    b.com.translation() = c;
    const bool diagonal = inertia(0, 1) == 0 && inertia(0, 2) == 0 && inertia(1, 2) == 0;
    if (diagonal) {
      b.principal = inertia.diagonal();
    } else {
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(inertia);
      Eigen::Matrix3d v = es.eigenvectors();
      if (v.determinant() < 0) v.col(2) = -v.col(2);  // a rotation, not a reflection
      b.principal = es.eigenvalues();
      b.com.linear() = v;
    }
  }

  // The multibody: Bullet's link frames are the bodies' principal inertial frames.
  const Body& base = im.bodies[0];
  const int nlinks = static_cast<int>(im.bodies.size()) - 1;
  body_ = new btMultiBody(nlinks, base.mass, bt(base.principal), options.fixed_base, false);
  body_->setBaseWorldTransform(bt(options.base_pose * base.com));
  for (int k = 0; k < nlinks; ++k) {
    const Body& b = im.bodies[k + 1];
    const Body& p = im.bodies[b.parent_body];
    const UrdfJoint& j = model_.joints[b.joint];
    const Eigen::Isometry3d joint_in_parent = im.link_in_body[j.parent] * j.origin;
    const Eigen::Isometry3d in_a = p.com.inverse() * joint_in_parent;  // joint in parent COM frame
    const Eigen::Isometry3d in_b = b.com.inverse();                    // joint in this COM frame
    const btQuaternion rot_parent_to_this = bt_quat(in_b.linear() * in_a.linear().transpose());
    const btVector3 axis = bt(Eigen::Vector3d(in_b.linear() * j.axis));
    const btVector3 pivot_in_parent = bt(Eigen::Vector3d(in_a.translation()));
    const btVector3 pivot_to_com = bt(Eigen::Vector3d(-in_b.translation()));
    if (j.type == UrdfJoint::Type::Prismatic)
      body_->setupPrismatic(k, b.mass, bt(b.principal), b.parent_body - 1, rot_parent_to_this, axis,
                            pivot_in_parent, pivot_to_com, true);
    else
      body_->setupRevolute(k, b.mass, bt(b.principal), b.parent_body - 1, rot_parent_to_this, axis,
                           pivot_in_parent, pivot_to_com, true);
  }
  body_->finalizeMultiDof();
  // Bullet's defaults damp every body by 4 % per second; physics here has no such loss.
  body_->setLinearDamping(0);
  body_->setAngularDamping(0);
  body_->setUseGyroTerm(true);
  body_->setCanSleep(false);
  body_->setHasSelfCollision(false);
  world_.bullet().addMultiBody(body_);

  // Colliders: one compound per body holding its links' primitives, in the body's COM frame.
  std::vector<std::unique_ptr<btCompoundShape>> compounds(im.bodies.size());
  std::vector<std::vector<int>> child_links(im.bodies.size());  // compound child -> URDF link
  // The collider's table of child links and materials; flagged for the callback if any is set.
  auto attach_materials = [&im](btMultiBodyLinkCollider& col, const std::vector<int>& links) {
    auto m = std::make_unique<ColliderMaterial>();
    m->child_link = links;
    bool any = false;
    for (int l : links) {
      m->child.push_back(im.link_contact[l]);
      any = any || !im.link_contact[l].empty();
    }
    col.setUserPointer(m.get());
    if (any)
      col.setCollisionFlags(col.getCollisionFlags() |
                            btCollisionObject::CF_CUSTOM_MATERIAL_CALLBACK);
    im.materials.push_back(std::move(m));
  };
  for (size_t l = 0; l < nl; ++l) {
    const int bi = im.link_body[l];
    const Body& b = im.bodies[bi];
    for (const UrdfCollision& c : model_.links[l].collisions) {
      const Eigen::Isometry3d local = b.com.inverse() * im.link_in_body[l] * c.origin;
      std::unique_ptr<btConvexInternalShape> shape;
      const Eigen::Vector3d& s = c.geometry.size;
      double margin = options.collision_margin;
      if (c.geometry.type == Geometry::Type::Box) {
        shape = std::make_unique<btBoxShape>(bt(Eigen::Vector3d(0.5 * s)));
        margin = std::min(margin, 0.2 * 0.5 * s.minCoeff());
      } else if (c.geometry.type == Geometry::Type::Cylinder) {
        shape = std::make_unique<btCylinderShapeZ>(btVector3(s.x(), s.x(), 0.5 * s.z()));
        margin = std::min(margin, 0.2 * std::min(s.x(), 0.5 * s.z()));
        const UrdfJoint* j = b.joint >= 0 ? &model_.joints[b.joint] : nullptr;
        if (options.round_tyres && j && j->type != UrdfJoint::Type::Prismatic && bi != 0) {
          // Cylinder axis and centre in the joint frame: a wheel if both lie on the joint axis.
          const Eigen::Isometry3d in_joint = im.link_in_body[l] * c.origin;
          const Eigen::Vector3d axis = in_joint.linear().col(2);
          const Eigen::Vector3d centre = in_joint.translation();
          const bool on_axis = (centre - centre.dot(j->axis) * j->axis).norm() < 1e-6;
          if (std::abs(axis.dot(j->axis)) > 1 - 1e-9 && on_axis)
            margin = std::min(0.5 * s.z(), 0.5 * s.x());
        }
      } else if (c.geometry.type == Geometry::Type::Mesh) {
        shape = make_hull(c.points);
      } else {
        shape = std::make_unique<btSphereShape>(s.x());  // its margin is its radius
      }
      if (c.geometry.type != Geometry::Type::Sphere) shape->setMargin(margin);
      if (!compounds[bi]) compounds[bi] = std::make_unique<btCompoundShape>(false);
      compounds[bi]->addChildShape(bt(local), shape.get());
      child_links[bi].push_back(static_cast<int>(l));
      im.shapes.push_back(std::move(shape));
    }
  }
  for (size_t bi = 0; bi < im.bodies.size(); ++bi) {
    if (!compounds[bi]) continue;
    const int link = static_cast<int>(bi) - 1;
    auto col = std::make_unique<btMultiBodyLinkCollider>(body_, link);
    col->setCollisionShape(compounds[bi].get());
    col->setFriction(options.friction);
    col->setRollingFriction(options.rolling_friction);
    col->setSpinningFriction(options.spinning_friction);
    col->setRestitution(0);
    col->setContactProcessingThreshold(options.contact_threshold);
    attach_materials(*col, child_links[bi]);
    world_.bullet().addCollisionObject(col.get(), btBroadphaseProxy::DefaultFilter,
                                       btBroadphaseProxy::AllFilter);
    if (link < 0)
      body_->setBaseCollider(col.get());
    else
      body_->getLink(link).m_collider = col.get();
    im.colliders.push_back(std::move(col));
    im.shapes.push_back(std::move(compounds[bi]));
  }
  body_->forwardKinematics(im.scratch_rot, im.scratch_pos);
  body_->updateCollisionObjectWorldTransforms(im.scratch_rot, im.scratch_pos);

  // Joint limits, Coulomb friction (a zero-velocity motor whose impulse is capped at friction x dt)
  // and viscous damping (a torque each step).
  for (size_t ji = 0; ji < model_.joints.size(); ++ji) {
    const UrdfJoint& j = model_.joints[ji];
    const int link = im.joint_bullet[ji];
    if (link < 0) continue;
    if (j.type == UrdfJoint::Type::Revolute || j.type == UrdfJoint::Type::Prismatic) {
      auto c = std::make_unique<btMultiBodyJointLimitConstraint>(body_, link, j.lower, j.upper);
      world_.bullet().addMultiBodyConstraint(c.get());
      im.constraints.push_back(std::move(c));
    }
    double friction = j.friction;
    if (auto it = options.joint_friction.find(j.name); it != options.joint_friction.end())
      friction = it->second;
    if (friction > 0) {
      auto c = std::make_unique<btMultiBodyJointMotor>(body_, link, 0.0, friction * world_.dt());
      world_.bullet().addMultiBodyConstraint(c.get());
      im.constraints.push_back(std::move(c));
    }
    if (j.damping > 0) im.damping.emplace_back(link, j.damping);
  }
  if (!im.damping.empty()) {
    im.hook = world_.add_pre_step([this](std::int64_t) {
      for (const auto& [link, d] : impl_->damping)
        body_->addJointTorque(link, -d * body_->getJointVel(link));
    });
  }
}

UrdfMultiBody::~UrdfMultiBody() {
  Impl& im = *impl_;
  if (im.hook >= 0) world_.remove_hook(im.hook);
  for (auto& c : im.constraints) world_.bullet().removeMultiBodyConstraint(c.get());
  for (auto& c : im.colliders) world_.bullet().removeCollisionObject(c.get());
  world_.bullet().removeMultiBody(body_);
  delete body_;
}

double UrdfMultiBody::mass() const {
  double m = body_->getBaseMass();
  for (int i = 0; i < body_->getNumLinks(); ++i) m += body_->getLinkMass(i);
  return m;
}

int UrdfMultiBody::bullet_link(int joint) const {
  if (joint < 0 || joint >= static_cast<int>(model_.joints.size()))
    fail(model_.file, "joint index " + std::to_string(joint) + " out of range");
  const int link = impl_->joint_bullet[joint];
  if (link < 0) fail(model_.file, "joint '" + model_.joints[joint].name + "' is fixed");
  return link;
}

double UrdfMultiBody::joint_position(int joint) const {
  return body_->getJointPos(bullet_link(joint));
}

double UrdfMultiBody::joint_velocity(int joint) const {
  return body_->getJointVel(bullet_link(joint));
}

void UrdfMultiBody::add_joint_torque(int joint, double effort) {
  body_->addJointTorque(bullet_link(joint), effort);
}

void UrdfMultiBody::set_joint_state(int joint, double position, double velocity) {
  const int link = bullet_link(joint);
  body_->setJointPos(link, position);
  body_->setJointVel(link, velocity);
  body_->forwardKinematics(impl_->scratch_rot, impl_->scratch_pos);
  body_->updateCollisionObjectWorldTransforms(impl_->scratch_rot, impl_->scratch_pos);
}

Eigen::Isometry3d UrdfMultiBody::link_pose(int link) const {
  if (link < 0 || link >= static_cast<int>(model_.links.size()))
    fail(model_.file, "link index " + std::to_string(link) + " out of range");
  const Impl& im = *impl_;
  const int b = im.link_body[link];
  if (b > 0) body_->forwardKinematics(im.scratch_rot, im.scratch_pos);  // refreshes the link cache
  return im.body_world(*body_, b) * im.bodies[b].com.inverse() * im.link_in_body[link];
}

Eigen::Vector3d UrdfMultiBody::base_linear_velocity() const {
  const Eigen::Isometry3d com = eig(body_->getBaseWorldTransform());
  const Eigen::Vector3d origin = base_pose().translation();
  return eig(body_->getBaseVel()) + eig(body_->getBaseOmega()).cross(origin - com.translation());
}

Eigen::Vector3d UrdfMultiBody::base_angular_velocity() const {
  return eig(body_->getBaseOmega());
}

std::vector<UrdfMultiBody::PlacedVisual> UrdfMultiBody::visuals() const {
  const Impl& im = *impl_;
  body_->forwardKinematics(im.scratch_rot, im.scratch_pos);
  std::vector<PlacedVisual> out;
  for (size_t l = 0; l < model_.links.size(); ++l) {
    const int b = im.link_body[l];
    const Eigen::Isometry3d link =
        im.body_world(*body_, b) * im.bodies[b].com.inverse() * im.link_in_body[l];
    for (const UrdfVisual& v : model_.links[l].visuals)
      out.push_back({static_cast<int>(l), &v, link * v.origin});
  }
  return out;
}

std::vector<int> UrdfMultiBody::links_in_contact(double distance) const {
  std::set<int> links;
  btDispatcher* d = world_.bullet().getDispatcher();
  for (int i = 0; i < d->getNumManifolds(); ++i) {
    const btPersistentManifold* m = d->getManifoldByIndexInternal(i);
    for (int side = 0; side < 2; ++side) {
      const btCollisionObject* o = side == 0 ? m->getBody0() : m->getBody1();
      const auto* mine = static_cast<const ColliderMaterial*>(o->getUserPointer());
      bool ours = false;
      for (const auto& c : impl_->colliders) ours = ours || c.get() == o;
      if (!ours || !mine) continue;
      for (int p = 0; p < m->getNumContacts(); ++p) {
        const btManifoldPoint& pt = m->getContactPoint(p);
        const int child = side == 0 ? pt.m_index0 : pt.m_index1;
        if (pt.getDistance() > distance) continue;
        if (child >= 0 && child < static_cast<int>(mine->child_link.size()))
          links.insert(mine->child_link[child]);
      }
    }
  }
  return {links.begin(), links.end()};
}

ContactParams UrdfMultiBody::link_contact(int link) const {
  if (link < 0 || link >= static_cast<int>(impl_->link_contact.size()))
    fail(model_.file, "link index " + std::to_string(link) + " out of range");
  return impl_->link_contact[link];
}

}  // namespace tracklab
