/* Ray marching: one ray per work-item, front to back (math.md §1-5).
 *
 * Build options (host/render/kernel_params.cpp):
 *   FIELD                        CLR_FIELD_GRID or a procedural field id
 *   VOXEL_T                      uchar, short, ushort or float (grid only)
 *   INTEGRAL_SCALE_INVARIANT     1: data-space integral, 0: standard integral
 *   CLASSIFICATION_PREINTEGRATED 1: table lookups per segment, 0: per sample
 *   STANDARD_ALWAYS_3D           1: standard lookups always in the 3D table
 *                                (for comparisons), 0: 2D for full steps
 *   SHADING, SILHOUETTE          see shade.clh
 *   EMPTY_SPACE_SKIP             1: skip whole segments inside macro-cells
 *                                that cannot contribute (grid only)
 *
 * The ray is cut into segments of length d from where it enters the box;
 * the last one ends where the ray leaves it, so the lengths sum to the exact
 * path length. Post-classification samples each segment at its midpoint:
 *   standard:        alpha = 1 - exp(-tau_p(s) len)
 *   scale-invariant: alpha = 1 - exp(-tau_d(s) |grad s . u| len)  (K 8-11)
 * Pre-integrated classification samples the segment ends and looks up
 * (s_f, s_b): scale-invariant in the one 2D table that serves every length;
 * standard in the 3D table (s_f, s_b, len), whose last slice is len = d.
 * Isosurfaces (scale-invariant only) are delta peaks composited exactly at
 * each crossing, in traversal order. Values are normalised to the
 * transfer-function domain throughout. Every contribution goes through
 * shade_composite (silhouettes, illumination, compositing). */

#ifndef INTEGRAL_SCALE_INVARIANT
#define INTEGRAL_SCALE_INVARIANT 1
#endif
#ifndef CLASSIFICATION_PREINTEGRATED
#define CLASSIFICATION_PREINTEGRATED 0
#endif
#ifndef STANDARD_ALWAYS_3D
#define STANDARD_ALWAYS_3D 0
#endif
#ifndef SHADING
#define SHADING CLR_SHADING_NONE
#endif
#ifndef SILHOUETTE
#define SILHOUETTE CLR_SILHOUETTE_OFF
#endif
#define NEED_SHAPE (SHADING != CLR_SHADING_NONE || SILHOUETTE != CLR_SILHOUETTE_OFF)
/* Read by sampling.clh: scale-invariant post-classification needs the
 * gradient for the projected gradient, shading and silhouettes for |grad s|
 * and the normal. */
#define NEED_GRADIENT ((INTEGRAL_SCALE_INVARIANT && !CLASSIFICATION_PREINTEGRATED) || NEED_SHAPE)

#include "classify.clh"
#include "sampling.clh"
#include "shade.clh"
#include "shared_types.h"

/* Entry and exit distances of the ray o + x u with the box [0, dims - 1]
 * (index space; x is world length). Returns 0 when the ray misses. */
CLR_INLINE int clip_to_box(float3 o, float3 u, int4 dims, float* x_near, float* x_far) {
  float3 hi = convert_float3(dims.xyz - 1);
  /* Axis-parallel components: the ray is inside that slab (faces included,
   * as for every other ray) for all x, or never. */
  const int3 parallel = isless(fabs(u), (float3)(1e-30f));
  if (any(parallel & (isless(o, (float3)(0.0f)) | isgreater(o, hi)))) return 0;
  float3 inv = 1.0f / select(u, (float3)(1.0f), parallel);
  float3 t0 = (0.0f - o) * inv, t1 = (hi - o) * inv;
  float3 lo3 = select(fmin(t0, t1), (float3)(-INFINITY), parallel);
  float3 hi3 = select(fmax(t0, t1), (float3)(INFINITY), parallel);
  *x_near = fmax(fmax(fmax(lo3.x, lo3.y), lo3.z), 0.0f);
  *x_far = fmin(fmin(hi3.x, hi3.y), hi3.z);
  return *x_far > *x_near;
}

/* Isosurfaces: iso[2i] = (normalised value, opacity, 0, 0), iso[2i + 1] =
 * (r, g, b, 0), sorted by value. */
#define ISO_ARGS __global const float4 *restrict iso, const int iso_count

/* What every part of one segment shares: its ends' values and world
 * gradients, its length, the ray direction, and the sign of v . grad s,
 * which is that of s_f - s_b (math.md §7). */
typedef struct {
  float s_f, s_b;
  float3 g_f, g_b;
  float len;
  float3 dir;
  float vn;
} Segment;

/* The continuous part of the span from -> to (fractions ta, tb of the
 * segment), looked up in the 2D table. Its silhouette factor uses
 * |grad s . u| ~ |s_b - s_f| / len, its normal the gradient interpolated at
 * the span's middle. */
CLR_INLINE void composite_span(float4* acc, __global const float4* restrict table, int n,
                               const Segment* S, float from, float to, float ta, float tb,
                               const RenderParams* P, LIGHT_ARGS) {
#if CLASSIFICATION_PREINTEGRATED && INTEGRAL_SCALE_INVARIANT
  const float4 c = table_lookup_sheared(table, n, from, to);
#if NEED_SHAPE
  const float3 g = mix(S->g_f, S->g_b, 0.5f * (ta + tb));
  const float factor =
      silhouette_factor(length(g) * P->value_scale, fabs(S->s_b - S->s_f) / S->len);
  shade_composite(acc, c.xyz, c.w, factor, g, S->vn, -S->dir, P, lights);
#else
  composite(acc, c.xyz, c.w);
#endif
#endif
}

/* An isosurface crossing at fraction t of the segment: opacity alpha0, its
 * colour, the gradient interpolated there. */
CLR_INLINE void composite_isosurface(float4* acc, ISO_ARGS, int i, const Segment* S, float t,
                                     const RenderParams* P, LIGHT_ARGS) {
  const float opacity = iso[2 * i].y;
  const float3 assoc = iso[2 * i + 1].xyz * opacity;
#if NEED_SHAPE
  const float3 g = mix(S->g_f, S->g_b, t);
  const float factor = silhouette_factor(length(g), fabs(dot(g, S->dir)));
  shade_composite(acc, assoc, opacity, factor, g, S->vn, -S->dir, P, lights);
#else
  composite(acc, assoc, opacity);
#endif
}

/* The segment s_f -> s_b, cut at every isosurface it crosses
 * (min < s_iso <= max, so a crossing at a sample counts once), in the order
 * crossed: span, isosurface, span, ..., span. */
CLR_INLINE void composite_segment(float4* acc, __global const float4* restrict table, int n,
                                  ISO_ARGS, const Segment* S, const RenderParams* P, LIGHT_ARGS) {
  const float s_f = S->s_f, s_b = S->s_b;
  float from = s_f, t_from = 0.0f;
  if (s_b != s_f) {
    /* The isosurfaces are sorted by value: walk them upwards when s rises
     * along the ray, downwards when it falls. */
    const float lo = fmin(s_f, s_b), hi = fmax(s_f, s_b), inv = 1.0f / (s_b - s_f);
    const int step = s_b > s_f ? 1 : -1;
    for (int k = 0, i = s_b > s_f ? 0 : iso_count - 1; k < iso_count; ++k, i += step) {
      const float v = iso[2 * i].x;
      if (v > lo && v <= hi) {
        const float t = (v - s_f) * inv;
        composite_span(acc, table, n, S, from, v, t_from, t, P, lights);
        composite_isosurface(acc, iso, iso_count, i, S, t, P, lights);
        from = v;
        t_from = t;
      }
    }
  }
  composite_span(acc, table, n, S, from, s_b, t_from, 1.0f, P, lights);
}

#ifndef EMPTY_SPACE_SKIP
#define EMPTY_SPACE_SKIP 0
#endif

/* Empty-space skipping. skip[c] is 1 when macro-cell c (CLR_MACRO_CELL
 * voxels per axis, sharing its faces' voxels with its neighbours) holds
 * values only where the transfer function has zero attenuation, with a
 * margin for table interpolation, and no isosurface: every segment inside
 * it contributes exactly nothing, in either integral. Returns the index of
 * the first segment boundary the march may resume at: the last boundary
 * inside the cell that contains point x_i = x_near + i d, or i itself. */
CLR_INLINE int skip_empty(__global const uchar* restrict skip, const RenderParams* P, float3 o,
                          float3 u, float x_near, float d, int i) {
#if EMPTY_SPACE_SKIP
  const float3 p = o + (x_near + (float)i * d) * u;
  const int3 c =
      clamp(convert_int3(p * (1.0f / (float)CLR_MACRO_CELL)), (int3)(0), P->macro_dims.xyz - 1);
  if (!skip[(c.z * P->macro_dims.y + c.y) * P->macro_dims.x + c.x]) return i;
  /* Exit distance from the cell's box along the ray. */
  const float3 lo = convert_float3(c * CLR_MACRO_CELL);
  const float3 hi = lo + (float)CLR_MACRO_CELL;
  const float3 safe_u = select(u, copysign((float3)(1e-30f), u), fabs(u) < 1e-30f);
  const float3 t = (select(lo, hi, u > 0.0f) - o) / safe_u;
  const float x_exit = fmin(fmin(t.x, t.y), t.z);
  return max(i, (int)floor((x_exit - x_near) / d));
#else
  return i;
#endif
}

/* Value normalised to the transfer-function domain, and the world gradient
 * of the raw value (when NEED_GRADIENT), at index-space point `idx`. */
CLR_INLINE float sample_normalised(VOLUME_ARG, const RenderParams* P, float3 idx, float3* grad) {
  float3 grad_idx = (float3)(0.0f);
  const float s = sample_volume(VOLUME_PASS, P, idx, &grad_idx);
  *grad = grad_idx * P->inv_spacing.xyz;
  return (s - P->value_lo) * P->value_scale;
}

__kernel void raymarch(const RenderParams P, VOLUME_ARG, __global const float4* restrict tf,
                       __global const float4* restrict table, ISO_ARGS, LIGHT_ARGS,
                       __global const uchar* restrict skip, __global float4* restrict image,
                       __global uint* restrict sample_counts) {
  const int px = get_global_id(0), py = get_global_id(1);
  if (px >= P.width || py >= P.height) return;
  const size_t pixel = (size_t)py * (size_t)P.width + (size_t)px;

  const float u = 2.0f * ((float)px + 0.5f) / (float)P.width - 1.0f;
  const float v = 1.0f - 2.0f * ((float)py + 0.5f) / (float)P.height;
  float3 o, dir;
  if (P.projection == CLR_PROJECTION_PERSPECTIVE) {
    o = P.eye.xyz;
    dir = normalize(P.forward.xyz + u * P.right.xyz + v * P.up.xyz);
  } else {
    o = P.eye.xyz + u * P.right.xyz + v * P.up.xyz;
    dir = P.forward.xyz;
  }
  /* The ray in voxel-index space, still parameterised by world length. */
  const float3 o_idx = (o - P.origin.xyz) * P.inv_spacing.xyz;
  const float3 u_idx = dir * P.inv_spacing.xyz;
  const int n = P.table_size;

  float4 acc = (float4)(0.0f);
  uint count = 0;
  float x_near, x_far;
  if (clip_to_box(o_idx, u_idx, P.dims, &x_near, &x_far)) {
    const float d = P.step_world;
    const int segments = (int)ceil((x_far - x_near) / d);
    Segment S;
    S.dir = dir;
#if CLASSIFICATION_PREINTEGRATED
    S.s_b = sample_normalised(VOLUME_PASS, &P, o_idx + x_near * u_idx, &S.g_b);
    ++count;
    for (int i = 0; i < segments; ++i) {
#if EMPTY_SPACE_SKIP
      const int resume = skip_empty(skip, &P, o_idx, u_idx, x_near, d, i);
      if (resume > i) {
        /* Segments i .. resume - 1 add nothing; restart at boundary
         * `resume` (pre-integration is additive, math.md §8.5). */
        i = resume;
        if (i >= segments) break;
        S.s_b = sample_normalised(VOLUME_PASS, &P, o_idx + (x_near + (float)i * d) * u_idx, &S.g_b);
        ++count;
      }
#endif
      const float xa = x_near + (float)i * d;
      const float xb = fmin(xa + d, x_far);
      S.s_f = S.s_b;
      S.g_f = S.g_b;
      S.s_b = sample_normalised(VOLUME_PASS, &P, o_idx + xb * u_idx, &S.g_b);
      S.len = xb - xa;
      S.vn = S.s_f > S.s_b ? 1.0f : (S.s_f < S.s_b ? -1.0f : 0.0f);
      ++count;
#if INTEGRAL_SCALE_INVARIANT
      composite_segment(&acc, table, n, iso, iso_count, &S, &P, lights);
#else
#if STANDARD_ALWAYS_3D
      const float4 c = table_lookup_3d(table, n, P.table_depth, S.s_f, S.s_b,
                                       S.len / d * (float)(P.table_depth - 1));
#else
      /* Full steps read the 2D slice of length d; the exit's partial step
       * needs the third dimension. */
      const float4 c =
          xa + d <= x_far
              ? table_lookup_2d(table + (size_t)(P.table_depth - 1) * n * n, n, S.s_f, S.s_b)
              : table_lookup_3d(table, n, P.table_depth, S.s_f, S.s_b,
                                S.len / d * (float)(P.table_depth - 1));
#endif
#if NEED_SHAPE
      const float3 g = 0.5f * (S.g_f + S.g_b);
      const float vn = S.vn != 0.0f ? S.vn : -sign(dot(g, dir));
      shade_composite(&acc, c.xyz, c.w, 1.0f, g, vn, -dir, &P, lights);
#else
      composite(&acc, c.xyz, c.w);
#endif
#endif
      if (acc.w >= P.termination_opacity) break;
    }
#else
    /* Post-classification; isosurfaces are composited between consecutive
     * samples, so the entry and exit values are sampled too when any exist. */
    if (iso_count > 0) {
      S.s_b = sample_normalised(VOLUME_PASS, &P, o_idx + x_near * u_idx, &S.g_b);
      ++count;
    }
    for (int i = 0; i < segments; ++i) {
#if EMPTY_SPACE_SKIP
      const int resume = skip_empty(skip, &P, o_idx, u_idx, x_near, d, i);
      if (resume > i) {
        i = resume;
        if (i >= segments) break;
        if (iso_count > 0) {
          /* The value isosurface crossings are measured from. */
          S.s_b =
              sample_normalised(VOLUME_PASS, &P, o_idx + (x_near + (float)i * d) * u_idx, &S.g_b);
          ++count;
        }
      }
#endif
      const float xa = x_near + (float)i * d;
      const float len = fmin(xa + d, x_far) - xa;
      float3 g;
      const float s = sample_normalised(VOLUME_PASS, &P, o_idx + (xa + 0.5f * len) * u_idx, &g);
      ++count;
      if (iso_count > 0) {
        S.s_f = S.s_b;
        S.g_f = S.g_b;
        S.s_b = s;
        S.g_b = g;
        S.vn = S.s_f > S.s_b ? 1.0f : -1.0f;
        composite_segment(&acc, table, n, iso, iso_count, &S, &P, lights);
      }
      const float4 c = tf_lookup(tf, P.tf_size, s);
#if INTEGRAL_SCALE_INVARIANT
      const float along = fabs(dot(g, dir)) * P.value_scale; /* |grad t . u| */
      float depth = c.w * along * len;
#else
      const float depth = c.w * len;
#endif
      float factor = 1.0f;
#if SILHOUETTE == CLR_SILHOUETTE_EXACT
      /* Exact silhouettes fold into the depth: tau |grad t| len (math.md §6). */
      depth *= silhouette_factor(length(g) * P.value_scale, along);
#elif SILHOUETTE == CLR_SILHOUETTE_APPROX
      factor = silhouette_factor(length(g) * P.value_scale, along);
#endif
      const float alpha = 1.0f - exp(-depth);
#if NEED_SHAPE
      shade_composite(&acc, c.xyz * alpha, alpha, factor, g, -sign(dot(g, dir)), -dir, &P, lights);
#else
      composite(&acc, c.xyz * alpha, alpha);
#endif
      if (acc.w >= P.termination_opacity) break;
    }
    if (iso_count > 0 && acc.w < P.termination_opacity) {
      S.s_f = S.s_b;
      S.g_f = S.g_b;
      S.s_b = sample_normalised(VOLUME_PASS, &P, o_idx + x_far * u_idx, &S.g_b);
      S.vn = S.s_f > S.s_b ? 1.0f : -1.0f;
      ++count;
      composite_segment(&acc, table, n, iso, iso_count, &S, &P, lights);
    }
#endif
  }
  image[pixel] = acc;
  sample_counts[pixel] = count;
}
