// `lacr-kinematic`: the conventional LACr on the unicycle (controllers.md section 2), the
// paper's Table 1 baseline: the kinematic layer's speed references are the commands.
#include "controllers/builtin/kinematic_layer.hpp"
#include "controllers/builtin/plugin_glue.hpp"

namespace tracklab::builtin {
namespace {

enum Param { kX, kY, kTheta, kEstimate, kCount };

// The kinematic layer's shared defaults (plugin_glue.hpp), so Table 1 compares the inner layers
// alone.
constexpr tl_param_info kParams[kCount] = {TRACKLAB_KINEMATIC_PARAMS};

class LacrKinematic {
 public:
  void configure(const tl_controller_config& c) {
    check_config(c);
    layer_.configure({c.params[kX], c.params[kY], c.params[kTheta],
                      static_cast<Estimate>(static_cast<int>(c.params[kEstimate]))},
                     c.T, c.v_max, c.w_max);
  }
  void reset() { layer_.reset(); }
  void compute(const tl_controller_input& in, tl_controller_output& out) {
    const KinematicRefs r = layer_.step(in);
    out.v_ref = out.v_cmd = r.v_ez;  // the layer already limits its references to the robot's
    out.w_ref = out.w_cmd = r.w_ez;
  }

 private:
  KinematicLayer layer_;
};

}  // namespace
}  // namespace tracklab::builtin

extern "C" TL_CONTROLLER_EXPORT const tl_controller_plugin* tracklab_controller_plugin(void) {
  using namespace tracklab::builtin;
  static constexpr tl_controller_plugin plugin = PluginGlue<LacrKinematic>::table(
      "lacr-kinematic", "conventional LACr on the kinematic (unicycle) model, paper Table 1",
      kCount, kParams);
  return &plugin;
}
