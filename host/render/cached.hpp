#pragma once
// Cached device resources: each has one key type holding every input its
// resource is built from and nothing else, so a rebuild happens exactly when
// one of them changes (an input forgotten in a key would serve a stale
// buffer; a field in the wrong key, a needless rebuild). The transfer
// function enters as its version number (TfTables::set).
#include <clrender/settings.hpp>
#include <cstdint>
#include <optional>
#include <tuple>
#include <utility>

#include "cl/cl_bindings.hpp"

namespace clrender::detail {

/// The domain [lo, hi] the transfer function maps onto, in data units.
struct Domain {
  double lo = 0.0, hi = 0.0;
  auto tie() const { return std::tie(lo, hi); }
};

/// The transfer function the kernels see (effective_transfer_function):
/// under the standard integral its isosurfaces become peaks of this width.
struct EffectiveTfKey {
  std::uint64_t tf_version = 0;
  Integral integral = Integral::ScaleInvariant;
  double peak_width = 0.0;  // standard only
  Domain domain;
  auto tie() const {
    return std::tuple_cat(std::tie(tf_version, integral, peak_width), domain.tie());
  }
};

/// A device resource and the key it was built from.
template <typename Key>
struct Cached {
  std::optional<Key> key;
  cl::Buffer buffer;
  bool holds(const Key& k) const { return key && buffer() && key->tie() == k.tie(); }
  void store(const Key& k, cl::Buffer b) {
    key = k;
    buffer = std::move(b);
  }
};

}  // namespace clrender::detail
