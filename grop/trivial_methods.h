// Built-in trivial methods, for checks and as floors of the leaderboard:
//   identity   R = I for every pair (score 0)
//   random     a uniformly random rotation per pair, seeded from option `seed` and the pair id
//              (random.h), so results do not depend on threads or order; `delay_ms` makes it
//              slow on purpose (tests of interruption and resumption)
#pragma once

#include "grop/method_registry.h"

namespace grop {

void RegisterTrivialMethods(MethodRegistry& registry);

}  // namespace grop
