// The feature-matching baselines as (MethodInfo, MethodFactory) entries, for the method registry.
//
//   for (auto& [info, factory] : grop::baselines::FeatureMatchingMethods())
//     registry.Register(std::move(info), std::move(factory));
//
// Methods: "sparse" (sparse.h) and "dense" (dense.h), and the matching-free 2D search "inplane"
// (inplane.h). A factory checks its Options (declared in the MethodInfo) and throws UsageError
// for inconsistent values.
#pragma once

#include <utility>
#include <vector>

#include "grop/method.h"

namespace grop::baselines {

std::vector<std::pair<MethodInfo, MethodFactory>> FeatureMatchingMethods();

}  // namespace grop::baselines
