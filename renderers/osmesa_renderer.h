// The OSMesa backend of renderer.h: an OpenGL 4.5 core-profile context from
// OSMesaCreateContextAttribs (Mesa 22.3, llvmpipe on CPU), rendering into framebuffer objects
// that are kept across renders (and grown to the largest image seen). Callers use renderer.h
// only; this header exists for the factory. OSMesa was removed in Mesa 25.1: an EGL backend
// (surfaceless platform) can reuse everything here but the context creation.
//
// Per render: with msaa_samples > 1, pass 1 draws the shaded colour into a multisampled FBO and
// resolves it; pass 2 draws camera z (float, R32F) at one sample per pixel centre into a second
// FBO (depth test on a 32-bit float depth buffer). With msaa_samples == 1 one pass writes both.
// Colour and depth are read back with glReadPixels; the mask is depth > 0.
#pragma once

#include <memory>

#include "renderers/renderer.h"

namespace grop::render {

std::unique_ptr<Renderer> CreateOsMesaRenderer(const RendererOptions& options);

}  // namespace grop::render
