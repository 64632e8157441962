// libFuzzer target: arbitrary text through the URDF loader, and every model it accepts checked
// for the tree the rest of the program relies on, then built as a multibody. A crash, a sanitizer
// report or a broken invariant (a trap) is a bug; a clear exception is the loader doing its job.
#include <cstddef>
#include <cstdint>
#include <set>
#include <stdexcept>
#include <string>

#include "sim/physics/urdf_multibody.hpp"
#include "sim/physics/world.hpp"

namespace {

// What load_urdf promises: links[0] the root, every parent before its children, each link once,
// one joint per non-root link, the joint's ends matching the link's parent_joint.
bool is_tree(const tracklab::UrdfModel& m) {
  if (m.links.empty() || m.links[0].parent_joint != -1) return false;
  if (m.joints.size() + 1 != m.links.size()) return false;
  std::set<std::string> names;
  for (std::size_t l = 0; l < m.links.size(); ++l) {
    if (!names.insert(m.links[l].name).second) return false;
    if (l == 0) continue;
    const int j = m.links[l].parent_joint;
    if (j < 0 || static_cast<std::size_t>(j) >= m.joints.size()) return false;
    if (m.joints[j].child != static_cast<int>(l)) return false;
    if (m.joints[j].parent < 0 || m.joints[j].parent >= static_cast<int>(l)) return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static tracklab::World world;  // one for all inputs: a World per input would dominate the time
  const std::string xml(reinterpret_cast<const char*>(data), size);
  tracklab::UrdfModel model;
  try {
    model = tracklab::parse_urdf(xml, "fuzz.urdf");
  } catch (const std::exception&) {
    return 0;  // refused with a message: fine
  }
  if (!is_tree(model)) __builtin_trap();
  try {
    tracklab::UrdfMultiBody body(world, std::move(model));
  } catch (const std::exception&) {
  }
  return 0;
}
