// The OSMesa backend of renderer.h: an OpenGL 4.5 core-profile context from
// OSMesaCreateContextAttribs (Mesa 22.3, llvmpipe on CPU), rendering into framebuffer objects
// that are kept across renders (and grown to the largest image seen). Callers use renderer.h
// only; this header exists for the factory. OSMesa was removed in Mesa 25.1: an EGL backend
// (surfaceless platform) can reuse everything here but the context creation.
//
// Per render, only the pixels that the object's bounding box covers (projected, clamped to the
// image; the whole image when the box reaches the camera plane) are cleared, drawn and read back,
// with the viewport of the whole image and a scissor, so every pixel is rasterised as in a
// full-frame render; the rest of the outputs is filled with the empty values on the CPU.
// Supersampling (the default, RendererOptions::antialiasing): with f x f sub-pixels (f^2 >=
// msaa_samples), one pass draws camera z (float, R32F) at one sample per pixel centre (depth test
// on a 32-bit float depth buffer), a second draws the shaded colour single-sampled at f times the
// resolution, and the colour is box-averaged on the CPU. GL multisampling: depth as above, then the
// colour into a multisampled FBO, resolved with a blit. Without anti-aliasing (msaa_samples 1) one
// pass writes both. Colour and depth are read back with glReadPixels; the mask is depth > 0.
#pragma once

#include <memory>

#include "renderers/renderer.h"

namespace grop::render {

std::unique_ptr<Renderer> CreateOsMesaRenderer(const RendererOptions& options);

}  // namespace grop::render
