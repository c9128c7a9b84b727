#include "render/tf_tables.hpp"

#include "cl/buffers.hpp"
#include "render/preintegration.hpp"

namespace clrender::detail {

void TfTables::set(const TransferFunction& tf) {
  tf_ = tf;
  ++tf_version_;
}

Domain TfTables::domain(const Volume& volume) const {
  const auto [lo, hi] = tf_->domain_or(volume.value_min(), volume.value_max());
  return {lo, hi};
}

EffectiveTfKey TfTables::effective_key(const Volume& volume, const RenderSettings& s) const {
  EffectiveTfKey k;
  k.tf_version = tf_version_;
  k.integral = s.integral;
  // Peaks only where they are made (effective_transfer_function).
  if (s.integral == Integral::Standard && s.blend == Blend::Composite) {
    k.peak_width = s.iso_peak_width;
  }
  k.domain = domain(volume);
  return k;
}

void TfTables::update(const Volume& volume, const RenderSettings& s, const RenderTuning& t,
                      EffectiveTf& effective, RenderStats& stats) {
  const EffectiveTfKey tf_key = effective_key(volume, s);
  const TfTableKey lookup_key{tf_key, t.tf_table_size};
  if (!tf_table_.holds(lookup_key)) {
    const std::vector<Float4> entries =
        resample_transfer_function(effective.get(), t.tf_table_size);
    tf_table_.store(lookup_key,
                    make_buffer(dev_->context, entries.data(), entries.size() * sizeof(Float4),
                                "clCreateBuffer (transfer function)"));
  }
  const IsosurfaceKey iso_key{tf_version_, s.integral, tf_key.domain};
  if (!isosurfaces_.holds(iso_key)) {
    std::vector<Float4> block;
    if (s.integral == Integral::ScaleInvariant) block = isosurface_block(*tf_, volume);
    iso_count_ = int(block.size() / 2);
    isosurfaces_.store(iso_key,
                       make_buffer(dev_->context, block.data(), block.size() * sizeof(Float4),
                                   "clCreateBuffer (isosurfaces)"));
  }
  stats.table_ms = 0.0;
  stats.table_rebuilt = false;
  if (s.classification != Classification::Preintegrated) return;
  PreintegrationKey key;
  key.tf = tf_key;
  key.n = s.table_size;
  if (s.integral == Integral::Standard) {
    key.depth = s.table_depth;
    key.step = step_world(volume, s);
  }
  if (table_.holds(key)) return;
  PreintegratedTable built =
      s.integral == Integral::ScaleInvariant
          ? build_scale_invariant_table(*dev_, effective.get(), s.table_size)
          : build_standard_table(*dev_, effective.get(), s.table_size, s.table_depth, key.step);
  table_.store(key, built.buffer);
  stats.table_ms = built.kernel_ms;
  stats.table_rebuilt = true;
}

std::vector<std::uint8_t> TfTables::empty_cells(const MacroGrid& grid, const Volume& volume,
                                                const RenderSettings& s, const RenderTuning& t,
                                                EffectiveTf& effective) const {
  const Domain d = domain(volume);
  std::vector<double> isos;
  if (s.integral == Integral::ScaleInvariant) {
    for (const Isosurface& iso : tf_->isosurfaces()) {
      if (iso.opacity > 0.0) isos.push_back((iso.value - d.lo) / (d.hi - d.lo));
    }
  }
  return detail::empty_cells(grid, effective.get(), isos, d.lo, 1.0 / (d.hi - d.lo),
                             skip_margin(s, t));
}

}  // namespace clrender::detail
