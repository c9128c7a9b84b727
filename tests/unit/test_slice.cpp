// Slice views against the closed form: the ramp s = (x + 1) / 2 has its
// isolines at x = 2 k / (N + 1) - 1.
#include <clrender/error.hpp>
#include <clrender/slice.hpp>

#include <cmath>

#include <gtest/gtest.h>

using namespace clrender;

TEST(Slice, RampIsolinesLieWhereTheClosedFormPutsThem) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Ramp}, 17);
  SliceSettings s;
  s.axis = 2;
  s.isolines = 7;
  s.width = s.height = 160;
  const Image img = render_slice(volume, TransferFunction::constant({1, 1, 1}, 1.0), s);
  // The box [-1, 1]^2 fills the image: pixel x covers world -1 + (x + 0.5) / 80.
  for (int k = 1; k <= 7; ++k) {
    const double world_x = 2.0 * k / 8.0 - 1.0;
    const int px = int(std::floor((world_x + 1.0) * 80.0));
    EXPECT_LT(img.at(px, 80).r, 0.5) << "isoline " << k << " missing at column " << px;
  }
  // Halfway between two isolines the slice is white, in every row.
  for (int y = 0; y < 160; y += 10) EXPECT_FLOAT_EQ(img.at(90, y).r, 1.0f);
}

TEST(Slice, IsosurfacesAreDrawnInTheirColours) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Sphere}, 33);
  SliceSettings s;
  s.isolines = 1;
  s.width = s.height = 101;
  s.field_evaluation = FieldEvaluation::Analytic;
  const TransferFunction tf = TransferFunction::isosurfaces_only({{0.5, 1.0, {1, 0, 0}}});
  const Image img = render_slice(volume, tf, s);
  // The circle of radius 0.5 about (0.25, 0): its rightmost point x = 0.75.
  const int px = int(std::floor((0.75 + 1.0) * 50.5));
  EXPECT_GT(img.at(px, 50).r, 0.9f);
  EXPECT_LT(img.at(px, 50).g, 0.3f);
}

TEST(Slice, RejectsBadSettings) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Ramp}, 5);
  SliceSettings s;
  s.position = 1.5;
  EXPECT_THROW(render_slice(volume, TransferFunction::constant({1, 1, 1}, 1), s), InputError);
  s = SliceSettings{};
  s.axis = 3;
  EXPECT_THROW(render_slice(volume, TransferFunction::constant({1, 1, 1}, 1), s), InputError);
}
