#pragma once
// The transfer function's device tables (the renderer's second resource,
// beside the volume's DeviceVolume and the frame's FrameBuffers): the 1D
// table of post-classification, the isosurface block and the
// pre-integration table, each rebuilt only when its key changes (cached.hpp).
#include <clrender/renderer.hpp>
#include <clrender/settings.hpp>
#include <clrender/transfer_function.hpp>
#include <clrender/volume.hpp>
#include <cstdint>
#include <optional>
#include <tuple>
#include <vector>

#include "cl/device_impl.hpp"
#include "render/cached.hpp"
#include "render/empty_space.hpp"
#include "render/kernel_params.hpp"

namespace clrender::detail {

/// The 1D table of post-classification.
struct TfTableKey {
  EffectiveTfKey tf;
  int entries = 0;
  auto tie() const { return std::tuple_cat(tf.tie(), std::tie(entries)); }
};

/// The isosurface block (scale-invariant only; normalised to the domain).
struct IsosurfaceKey {
  std::uint64_t tf_version = 0;
  Integral integral = Integral::ScaleInvariant;
  Domain domain;
  auto tie() const { return std::tuple_cat(std::tie(tf_version, integral), domain.tie()); }
};

/// The pre-integration table: the scale-invariant one depends on the
/// transfer function and n alone; the standard one also on the step and its
/// depth (the paper's point).
struct PreintegrationKey {
  EffectiveTfKey tf;
  int n = 0;
  int depth = 0;      // standard only
  double step = 0.0;  // standard only
  auto tie() const { return std::tuple_cat(tf.tie(), std::tie(n, depth, step)); }
};

/// effective_transfer_function of one render, made the first time a table
/// that is rebuilt asks for it (most renders rebuild none).
class EffectiveTf {
 public:
  EffectiveTf(const TransferFunction& tf, const Volume& volume, const RenderSettings& settings)
      : tf_(tf), volume_(volume), settings_(settings) {}
  const TransferFunction& get() {
    if (!made_) made_ = effective_transfer_function(tf_, volume_, settings_);
    return *made_;
  }

 private:
  const TransferFunction& tf_;
  const Volume& volume_;
  const RenderSettings& settings_;
  std::optional<TransferFunction> made_;
};

class TfTables {
 public:
  explicit TfTables(DeviceImpl& dev) : dev_(&dev) {}

  /// A new transfer function: every table's key changes (its version).
  void set(const TransferFunction& tf);
  bool has_transfer_function() const { return tf_.has_value(); }
  const TransferFunction& transfer_function() const { return *tf_; }

  /// The key of the transfer function the kernels see for a render of
  /// `volume` with `s` (the domain falls back to the volume's range).
  EffectiveTfKey effective_key(const Volume& volume, const RenderSettings& s) const;

  /// Brings the tables a render of `volume` with `s` and `t` reads up to
  /// date; a rebuilt pre-integration table sets stats.table_ms and
  /// stats.table_rebuilt (both cleared otherwise).
  void update(const Volume& volume, const RenderSettings& s, const RenderTuning& t,
              EffectiveTf& effective, RenderStats& stats);

  /// The macro-cells of `grid` no segment can contribute in under the
  /// transfer function the kernels see (empty_cells), 1 each.
  std::vector<std::uint8_t> empty_cells(const MacroGrid& grid, const Volume& volume,
                                        const RenderSettings& s, const RenderTuning& t,
                                        EffectiveTf& effective) const;

  const cl::Buffer& lookup() const { return tf_table_.buffer; }
  const cl::Buffer& isosurfaces() const { return isosurfaces_.buffer; }
  int iso_count() const { return iso_count_; }
  /// The pre-integration table of the last update that used one.
  const cl::Buffer& preintegration() const { return table_.buffer; }

 private:
  Domain domain(const Volume& volume) const;

  DeviceImpl* dev_;
  std::optional<TransferFunction> tf_;
  std::uint64_t tf_version_ = 0;
  Cached<TfTableKey> tf_table_;
  Cached<IsosurfaceKey> isosurfaces_;
  int iso_count_ = 0;  // of `isosurfaces_`
  Cached<PreintegrationKey> table_;
};

}  // namespace clrender::detail
