#include "grop/builtin_methods.h"

#include "grop/trivial_methods.h"

namespace grop {

void RegisterBuiltinMethods(MethodRegistry& registry) {
  RegisterTrivialMethods(registry);  // identity, random
}

}  // namespace grop
