#include <gtest/gtest.h>

#include <clrender/error.hpp>
#include <clrender/transfer_function.hpp>
#include <limits>

using namespace clrender;

TEST(TransferFunction, EvaluatesPiecewiseLinearlyAndClampsAtTheEnds) {
  TransferFunction tf({{0.2, {0, 0, 0}}, {0.6, {1, 0.5, 0}}}, {{0.0, 1.0}, {0.5, 3.0}, {1.0, 0.0}});
  EXPECT_DOUBLE_EQ(tf.attenuation(0.25), 2.0);
  EXPECT_DOUBLE_EQ(tf.attenuation(0.75), 1.5);
  EXPECT_DOUBLE_EQ(tf.attenuation(-3.0), 1.0);
  EXPECT_DOUBLE_EQ(tf.attenuation(7.0), 0.0);
  EXPECT_DOUBLE_EQ(tf.color(0.4).r, 0.5);
  EXPECT_DOUBLE_EQ(tf.color(0.4).g, 0.25);
  EXPECT_DOUBLE_EQ(tf.color(0.0).r, 0.0);
  EXPECT_DOUBLE_EQ(tf.color(1.0).g, 0.5);
}

TEST(TransferFunction, RejectsUnsortedAndDuplicatePoints) {
  EXPECT_THROW(TransferFunction({{0.5, {0, 0, 0}}, {0.2, {0, 0, 0}}}, {{0, 1}}), InputError);
  EXPECT_THROW(TransferFunction({{0, {0, 0, 0}}}, {{0.3, 1}, {0.3, 2}}), InputError);
}

TEST(TransferFunction, RejectsNegativeAttenuationAndColoursOutOfRange) {
  EXPECT_THROW(TransferFunction({{0, {0, 0, 0}}}, {{0, -1}}), InputError);
  EXPECT_THROW(TransferFunction({{0, {1.5, 0, 0}}}, {{0, 1}}), InputError);
  EXPECT_THROW(TransferFunction({{1.5, {0, 0, 0}}}, {{0, 1}}), InputError);
  EXPECT_THROW(TransferFunction({}, {{0, 1}}), InputError);
}

TEST(TransferFunction, RejectsAttenuationAboveTheLimitOrNotFinite) {
  EXPECT_NO_THROW(TransferFunction({{0, {0, 0, 0}}}, {{0, kMaxAttenuation}}));
  for (double tau : {kMaxAttenuation * 1.01, 1e300, std::numeric_limits<double>::infinity(),
                     std::numeric_limits<double>::quiet_NaN()}) {
    try {
      TransferFunction({{0, {0, 0, 0}}}, {{0, 0.0}, {1, tau}}, {}, std::nullopt, "tf.json");
      ADD_FAILURE() << "accepted tau " << tau;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("tf.json: attenuation[1].tau"), std::string::npos)
          << e.what();
      EXPECT_NE(std::string(e.what()).find("[0, 1e+12]"), std::string::npos) << e.what();
    }
  }
}

TEST(TransferFunction, RejectsIsosurfaceOpacityOutsideZeroOne) {
  EXPECT_THROW(TransferFunction::isosurfaces_only({{0.5, 1.2, {1, 0, 0}}}), InputError);
  EXPECT_THROW(TransferFunction::isosurfaces_only({{0.5, -0.1, {1, 0, 0}}}), InputError);
  EXPECT_NO_THROW(TransferFunction::isosurfaces_only({{0.5, 1.0, {1, 0, 0}}}));
  EXPECT_NO_THROW(TransferFunction::isosurfaces_only({{0.5, 0.0, {1, 0, 0}}}));
}

TEST(TransferFunction, ErrorNamesTheSourceAndTheField) {
  try {
    TransferFunction({{0, {0, 0, 0}}}, {{0, 1}, {0.5, -2}}, {}, std::nullopt, "skin.json");
    FAIL();
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("skin.json"), std::string::npos) << m;
    EXPECT_NE(m.find("attenuation[1]"), std::string::npos) << m;
  }
}

TEST(TransferFunction, DomainDefaultsToTheValueRange) {
  const TransferFunction tf = TransferFunction::constant({1, 1, 1}, 1.0);
  EXPECT_EQ(tf.domain_or(2.0, 5.0), std::make_pair(2.0, 5.0));
  EXPECT_EQ(tf.domain_or(3.0, 3.0), std::make_pair(2.5, 3.5));  // a constant volume
  TransferFunction with({{0, {0, 0, 0}}}, {{0, 1}}, {}, std::make_pair(-1.0, 1.0));
  EXPECT_EQ(with.domain_or(2.0, 5.0), std::make_pair(-1.0, 1.0));
  EXPECT_THROW(TransferFunction({{0, {0, 0, 0}}}, {{0, 1}}, {}, std::make_pair(1.0, 1.0)),
               InputError);
}
