// PlannerInputs from a synthetic scene (runtime/synthetic_scene.h), shared by the planner and
// guard tests.
#pragma once

#include <cstdint>

#include "runtime/converters.h"
#include "runtime/planner.h"
#include "runtime/synthetic_scene.h"

namespace sng {
namespace runtime {

// Every input of `sc` converted as the node converts its messages, received at `now` [us].
inline PlannerInputs InputsFromScene(const SyntheticScene& sc, int64_t now) {
  PlannerInputs in;
  in.now_utime = now;
  in.ego_state.value = EgoStateFromLcm(sc.ego_state);
  in.ego_state.receive_utime = now;
  in.route.value = RouteFromLcm(sc.route);
  in.route.receive_utime = now;
  in.image.value = ImageFromLcm(sc.image);
  in.image.receive_utime = now;
  in.objects.value = ObjectsFromLcm(sc.objects);
  in.objects.receive_utime = now;
  return in;
}

}  // namespace runtime
}  // namespace sng
