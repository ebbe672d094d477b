#include "baselines/register.h"

#include "baselines/dense.h"
#include "baselines/inplane.h"
#include "baselines/sparse.h"

namespace grop::baselines {

std::vector<std::pair<MethodInfo, MethodFactory>> FeatureMatchingMethods() {
  std::vector<std::pair<MethodInfo, MethodFactory>> out;
  out.emplace_back(SparseMethodInfo(), [](const Options& o) -> std::unique_ptr<Method> {
    return std::make_unique<SparseMethod>(o);
  });
  out.emplace_back(DenseMethodInfo(), [](const Options& o) -> std::unique_ptr<Method> {
    return std::make_unique<DenseMethod>(o);
  });
  out.emplace_back(InplaneMethodInfo(), [](const Options& o) -> std::unique_ptr<Method> {
    return std::make_unique<InplaneMethod>(o);
  });
  return out;
}

}  // namespace grop::baselines
