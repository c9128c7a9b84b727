#pragma once
/// \file slice.hpp
/// Axis-aligned slices with isolines (the paper's Figure 1(a)).

#include <clrender/image.hpp>
#include <clrender/settings.hpp>
#include <clrender/transfer_function.hpp>
#include <clrender/volume.hpp>

namespace clrender {

struct SliceSettings {
  int axis = 2;             ///< 0 = x, 1 = y, 2 = z: the slice's normal
  double position = 0.5;    ///< along the axis, as a fraction of the box
  int isolines = 16;        ///< equidistant isovalues over the TF domain
  double line_width = 1.5;  ///< in pixels
  int width = 512, height = 512;
  FieldEvaluation field_evaluation = FieldEvaluation::Grid;
  void validate() const;  ///< throws InputError naming the bad setting
};

/// The slice through the volume's box, fitted to the image (aspect kept),
/// white with black antialiased isolines at lo + k (hi - lo) / (isolines + 1),
/// k = 1 .. isolines, over the transfer function's domain [lo, hi]; its
/// isosurfaces are drawn in their own colours on top. Opaque, linear RGBA.
/// Image rows run from the box's high end of the vertical axis down.
Image render_slice(const Volume& volume, const TransferFunction& tf, const SliceSettings& s);

}  // namespace clrender
