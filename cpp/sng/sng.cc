#include "sng/sng.h"

namespace sng {

Sng ComputeSng(const Route& route, const Pose2& ego, double speed_mps, std::optional<double> s_hint,
               const SngParams& params, uint64_t noise_seed) {
  Sng out;
  out.localization = Localize(route, ego, s_hint, params);  // validates ego, s_hint, params
  const double s = out.localization.s;
  out.path = params.noise.enabled
                 ? ComputeNoisyNavigationPath(route, ego, s, params.num_points, params.spacing_m,
                                              params.noise, noise_seed)
                 : ComputeNavigationPath(route, ego, s, params.num_points, params.spacing_m);
  out.tbt = ComputeTbt(route, s, speed_mps, params);
  out.text = TbtText(out.tbt);
  out.command = DrivingCommand(route, ego, s);
  return out;
}

}  // namespace sng
