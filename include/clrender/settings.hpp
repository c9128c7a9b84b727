#pragma once
/// \file settings.hpp
/// Render settings: which integral, which classification, sampling.

#include <string>

namespace clrender {

enum class Integral { ScaleInvariant, Standard };
enum class Classification { Post, Preintegrated };

/// How a volume that came from a procedural field is sampled: trilinear
/// interpolation of its grid, or the closed-form field in the kernel.
enum class FieldEvaluation { Grid, Analytic };

struct RenderSettings {
  int width = 512;
  int height = 512;
  Integral integral = Integral::ScaleInvariant;
  Classification classification = Classification::Post;
  FieldEvaluation field_evaluation = FieldEvaluation::Grid;
  /// Sampling distance in voxels of the smallest spacing.
  double step_voxels = 0.5;
  /// Early ray termination: a ray stops once its opacity reaches this.
  /// 1 disables it.
  double termination_opacity = 0.99;
  /// Entries of the resampled 1D transfer-function table (post-classification).
  int tf_table_size = 4096;

  void validate() const;  ///< throws InputError naming the bad setting
};

const char* to_string(Integral v);
const char* to_string(Classification v);
const char* to_string(FieldEvaluation v);
Integral parse_integral(const std::string& s);
Classification parse_classification(const std::string& s);
FieldEvaluation parse_field_evaluation(const std::string& s);

}  // namespace clrender
