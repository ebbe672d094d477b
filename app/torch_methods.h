// grop's methods that run on LibTorch: ours (and its head=energy RelPose* ablation), relpose,
// regress, and the feature matchers on pretrained networks, xfeat-lg and xfeat-dense.
//
// `grop` does not link them: they are built into the LibTorch module (torch_module.h), which it
// opens when one of them is first asked for. Programs that link LibTorch anyway (the LibTorch
// test programs) register them directly with RegisterTorchMethods.
#pragma once

#include <utility>
#include <vector>

#include "grop/method_registry.h"

namespace grop {

// Every LibTorch method, in the order they are listed; exactly TorchMethodNames()
// (torch_module.h), which a test checks.
std::vector<std::pair<MethodInfo, MethodFactory>> TorchMethods();
void RegisterTorchMethods(MethodRegistry& registry);

}  // namespace grop
