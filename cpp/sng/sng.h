#pragma once

// Sequential Navigation Guidance for one ego pose: localisation, navigation path, TBT (fields and
// text) and the NAVSIM driving command. The one entry point the runtime and the data pipeline use.

#include <cstdint>
#include <optional>
#include <string>

#include "sng/command.h"
#include "sng/localization.h"
#include "sng/maneuver.h"
#include "sng/navigation_path.h"
#include "sng/path_noise.h"
#include "sng/pose2.h"
#include "sng/route.h"
#include "sng/sng_params.h"
#include "sng/tbt.h"

namespace sng {

struct Sng {
  Localization localization;
  NavigationPath path;
  Tbt tbt;
  std::string text;  // TbtText(tbt)
  Command command = Command::kUnknown;
};

// Localize, then the path (with noise from noise_seed when params.noise.enabled), the TBT at the
// localised s and the driving command. Throws std::invalid_argument on bad input (field named).
Sng ComputeSng(const Route& route, const Pose2& ego, double speed_mps, std::optional<double> s_hint,
               const SngParams& params, uint64_t noise_seed = 0);

}  // namespace sng
