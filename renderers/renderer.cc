#include "renderers/renderer.h"

#include "grop/error.h"
#include "renderers/osmesa_renderer.h"

namespace grop::render {

const char* AntiAliasingName(AntiAliasing a) {
  return a == AntiAliasing::kMultisample ? "multisample" : "supersample";
}

void RendererOptions::Check() const {
  if (msaa_samples < 1 || msaa_samples > 16)
    throw UsageError("renderer: msaa_samples must be in 1..16, got " +
                     std::to_string(msaa_samples));
  if (max_size < 1 || max_size > 16384)
    throw UsageError("renderer: max_size must be in 1..16384, got " + std::to_string(max_size));
}

std::unique_ptr<Renderer> CreateRenderer(Backend backend, const RendererOptions& options) {
  options.Check();
  switch (backend) {
    case Backend::kOsMesa:
      return CreateOsMesaRenderer(options);
  }
  throw std::invalid_argument("renderer: unknown backend");
}

}  // namespace grop::render
