#pragma once
#include <clrender/device.hpp>
#include <clrender/renderer.hpp>

namespace clrender::test {

/// The OpenCL device the kernel and render tests run on (CLRENDER_DEVICE
/// chooses; PoCL's CPU device on CI).
Device& shared_device();

/// A Renderer on the shared device holding `volume` and `tf`.
Renderer make_renderer(const Volume& volume, const TransferFunction& tf);

/// One image from a fresh Renderer on the shared device.
Image render_image(const Volume& volume, const TransferFunction& tf, const Camera& camera,
                   const RenderSettings& settings, const RenderTuning& tuning = {});

/// An image from a fresh Renderer on the shared device, its render's stats,
/// and the CPU reference's image of the same scene (render_reference).
struct RenderedAndReference {
  Image image;
  RenderStats stats;
  Image reference;
};
RenderedAndReference render_and_reference(const Volume& volume, const TransferFunction& tf,
                                          const Camera& camera, const RenderSettings& settings,
                                          const RenderTuning& tuning = {});

}  // namespace clrender::test
