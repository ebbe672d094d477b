// The one place that names every built-in method (DESIGN.md: "the registry is the only place that
// names every method").
//
// A module that provides methods exposes `void Register<Module>Methods(MethodRegistry&)` in its
// own header and adds one line to RegisterBuiltinMethods in builtin_methods.cc, plus its target to
// grop_builtin_methods in grop/CMakeLists.txt. Nothing else in the program names a method, but
// for one list: the LibTorch methods are registered by name (torch_module.cc, TorchMethodNames)
// and provided by the module `grop` opens for them (torch_methods.cc); a test keeps the two
// equal (TorchModule.TheDeferredNamesAreTheLibTorchMethods).
#pragma once

#include "grop/method_registry.h"

namespace grop {

void RegisterBuiltinMethods(MethodRegistry& registry);

}  // namespace grop
