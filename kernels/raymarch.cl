/* Ray marching, front to back (math.md §1-5): LANES rays per work-item, a
 * TILE_W x TILE_H tile of pixels, marching together as vector lanes
 * (lanes.clh; LANES = 1 is one plain scalar ray per work-item).
 *
 * Build options (host/render/kernel_params.cpp):
 *   LANES                        rays per work-item: 1, 4, 8 or 16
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
#include "lanes.clh"
#include "sampling.clh"
#include "shade.clh"
#include "shared_types.h"

/* One slab of the box: the distances [lo, hi] along the rays where
 * 0 <= o + x u <= top. An axis-parallel component is inside the slab (faces
 * included, as for every other ray) for all x, or never (`outside`). */
CLR_INLINE void clip_slab(vf o, vf u, float top, vf* lo, vf* hi, vi* outside) {
  const vi parallel = isless(fabs(u), (vf)(1e-30f));
  *outside |= parallel & (isless(o, (vf)(0.0f)) | isgreater(o, (vf)(top)));
  const vf inv = 1.0f / select(u, (vf)(1.0f), parallel);
  const vf t0 = (0.0f - o) * inv, t1 = (top - o) * inv;
  *lo = select(fmin(t0, t1), (vf)(-INFINITY), parallel);
  *hi = select(fmax(t0, t1), (vf)(INFINITY), parallel);
}

/* Entry and exit distances of the rays o + x u with the box [0, dims - 1]
 * (index space; x is world length). Returns the lanes whose ray hits. */
CLR_INLINE vi clip_to_box(v3 o, v3 u, int4 dims, vf* x_near, vf* x_far) {
  vf lx, hx, ly, hy, lz, hz;
  vi outside = 0;
  clip_slab(o.x, u.x, (float)(dims.x - 1), &lx, &hx, &outside);
  clip_slab(o.y, u.y, (float)(dims.y - 1), &ly, &hy, &outside);
  clip_slab(o.z, u.z, (float)(dims.z - 1), &lz, &hz, &outside);
  *x_near = fmax(fmax(fmax(lx, ly), lz), 0.0f);
  *x_far = fmin(fmin(hx, hy), hz);
  return (*x_far > *x_near) & (outside == 0);
}

/* Isosurfaces: iso[2i] = (normalised value, opacity, 0, 0), iso[2i + 1] =
 * (r, g, b, 0), sorted by value. */
#define ISO_ARGS __global const float4 *restrict iso, const int iso_count

/* What every part of one segment shares: its ends' values and world
 * gradients, its length, the ray direction, and the sign of v . grad s,
 * which is that of s_f - s_b (math.md §7). */
typedef struct {
  vf s_f, s_b;
  v3 g_f, g_b;
  vf len;
  v3 dir;
  vf vn;
} Segment;

/* The continuous part of the span from -> to (fractions ta, tb of the
 * segment), looked up in the 2D table, in the lanes of `mask`. Its
 * silhouette factor uses |grad s . u| ~ |s_b - s_f| / len, its normal the
 * gradient interpolated at the span's middle. */
CLR_INLINE void composite_span(rgba* acc, __global const float4* restrict table, int n,
                               const Segment* S, vf from, vf to, vf ta, vf tb, vi mask,
                               const RenderParams* P, LIGHT_ARGS) {
#if CLASSIFICATION_PREINTEGRATED && INTEGRAL_SCALE_INVARIANT
  rgba c = table_lookup_sheared(table, n, from, to);
  c.a = select((vf)(0.0f), c.a, mask);
  c.rgb = v3_select(v3_make(0.0f, 0.0f, 0.0f), c.rgb, mask);
#if NEED_SHAPE
  const v3 g = v3_mix(S->g_f, S->g_b, 0.5f * (ta + tb));
  const vf factor =
      silhouette_factor(v3_length(g) * P->value_scale, fabs(S->s_b - S->s_f) / S->len);
  shade_composite(acc, c.rgb, c.a, factor, g, S->vn, v3_scale(S->dir, -1.0f), P, lights);
#else
  composite(acc, c.rgb, c.a);
#endif
#endif
}

/* Isosurface crossings at fraction t of the segment, in the lanes of
 * `mask`: opacity and colour per lane, the gradient interpolated there. */
CLR_INLINE void composite_isosurface(rgba* acc, vf opacity, v3 color, const Segment* S, vf t,
                                     vi mask, const RenderParams* P, LIGHT_ARGS) {
  const vf alpha = select((vf)(0.0f), opacity, mask);
  const v3 assoc = v3_scale(color, alpha);
#if NEED_SHAPE
  const v3 g = v3_mix(S->g_f, S->g_b, t);
  const vf factor = silhouette_factor(v3_length(g), fabs(v3_dot(g, S->dir)));
  shade_composite(acc, assoc, alpha, factor, g, S->vn, v3_scale(S->dir, -1.0f), P, lights);
#else
  composite(acc, assoc, alpha);
#endif
}

/* The segment s_f -> s_b, cut at every isosurface it crosses
 * (min < s_iso <= max, so a crossing at a sample counts once), in the order
 * crossed: span, isosurface, span, ..., span; in the lanes of `active`. */
CLR_INLINE void composite_segment(rgba* acc, __global const float4* restrict table, int n, ISO_ARGS,
                                  const Segment* S, vi active, const RenderParams* P, LIGHT_ARGS) {
  const vf s_f = S->s_f, s_b = S->s_b;
  vf from = s_f, t_from = 0.0f;
  if (iso_count > 0) {
    /* The isosurfaces are sorted by value: walk them upwards where s rises
     * along the ray, downwards where it falls. */
    const vf lo = fmin(s_f, s_b), hi = fmax(s_f, s_b);
    const vf inv = 1.0f / (s_b - s_f); /* unused where s_f = s_b: nothing crosses */
    const vi rising = s_b > s_f;
    for (int k = 0; k < iso_count; ++k) {
      /* The k-th isosurface crossed is k from the bottom where s rises and
       * k from the top where it falls: two uniform loads, no per-lane gather. */
      const float4 up = iso[2 * k], down = iso[2 * (iso_count - 1 - k)];
      const vf v = select((vf)(down.x), (vf)(up.x), rising);
      const vi cross = active & (v > lo) & (v <= hi);
      if (ANY(cross)) {
        const vf opacity = select((vf)(down.y), (vf)(up.y), rising);
        const v3 color =
            v3_select(v3_splat(iso[2 * (iso_count - 1 - k) + 1]), v3_splat(iso[2 * k + 1]), rising);
        const vf t = (v - s_f) * inv;
        composite_span(acc, table, n, S, from, v, t_from, t, cross, P, lights);
        composite_isosurface(acc, opacity, color, S, t, cross, P, lights);
        from = select(from, v, cross);
        t_from = select(t_from, t, cross);
      }
    }
  }
  composite_span(acc, table, n, S, from, s_b, t_from, 1.0f, active, P, lights);
}

#ifndef EMPTY_SPACE_SKIP
#define EMPTY_SPACE_SKIP 0
#endif

/* 1 / u, with +-1e-30 standing in for a zero component. */
CLR_INLINE vf inverse_nonzero(vf u) {
  return 1.0f / select(u, copysign((vf)(1e-30f), u), fabs(u) < 1e-30f);
}

/* Empty-space skipping. A macro-cell (macro_dims.w voxels per axis,
 * sharing its faces' voxels with its neighbours) is empty when it holds
 * values only where the transfer function has zero attenuation, with a
 * margin for table interpolation, and no isosurface: every segment inside
 * it contributes exactly nothing, in either integral. skip[c] is cell c's
 * chessboard distance to the nearest cell that is not empty (0 for those;
 * host/render/empty_space.hpp): for k = skip[c] >= 1 the cube of cells
 * c - (k - 1) .. c + (k - 1) is empty. For the lanes `look`, at segment
 * boundary x_i = x_near + i d, from the point x_look <= x_i (where the
 * front value the march holds was sampled): returns the last boundary
 * inside that cube where the cell that contains x_look is empty (the march
 * resumes there, and nothing from x_look on was missed), else i; and sets
 * `next_check` to the first boundary past the cube (the cell itself where
 * it is not empty), since until then the lane is inside cells already
 * looked at. */
CLR_INLINE vi skip_empty(__global const uchar* restrict skip, const RenderParams* P, v3 o, v3 u,
                         v3 inv_u, vf x_near, vf x_look, float d, vi i, vi look,
                         vi* next_check) {
  const v3 p = v3_mad(x_look, u, o);
  const float size = (float)P->macro_dims.w;
  const float inv_cell = 1.0f / size;
  const vi cx = clamp(to_vi(p.x * inv_cell), 0, P->macro_dims.x - 1);
  const vi cy = clamp(to_vi(p.y * inv_cell), 0, P->macro_dims.y - 1);
  const vi cz = clamp(to_vi(p.z * inv_cell), 0, P->macro_dims.z - 1);
  const vi cell = (cz * P->macro_dims.y + cy) * P->macro_dims.x + cx;
  vi empty;
  FOR_LANES(k) { LANE_I(empty, k) = skip[LANE_I(cell, k)]; }
  /* Exit distance from the cube along the ray. It spans cells
   * cx - below .. cx + below on x (likewise y, z): faces at
   * (cx - below) size and (cx + below + 1) size. */
  const vi below = max(empty, 1) - 1, above = below + 1;
  const vf tx = (to_vf(select(cx - below, cx + above, inv_u.x > 0.0f)) * size - o.x) *
                inv_u.x;
  const vf ty = (to_vf(select(cy - below, cy + above, inv_u.y > 0.0f)) * size - o.y) *
                inv_u.y;
  const vf tz = (to_vf(select(cz - below, cz + above, inv_u.z > 0.0f)) * size - o.z) *
                inv_u.z;
  const vf x_exit = fmin(fmin(tx, ty), tz);
  const vi last = max(i, to_vi(floor((x_exit - x_near) * (1.0f / d))));
  *next_check = select(*next_check, last + 1, look);
  return select(i, last, look & (empty != 0));
}

/* Value normalised to the transfer-function domain, and the world gradient
 * of the raw value (when NEED_GRADIENT), at index-space points `idx`. */
CLR_INLINE vf sample_normalised(VOLUME_ARG, const RenderParams* P, v3 idx, v3* grad) {
  v3 grad_idx = v3_make(0.0f, 0.0f, 0.0f);
  const vf s = sample_volume(VOLUME_PASS, P, idx, &grad_idx);
  *grad = v3_mul(grad_idx, v3_splat(P->inv_spacing));
  return (s - P->value_lo) * P->value_scale;
}

/* Empty-space skipping at segment i of the `active` lanes (skip_empty):
 * lanes inside an empty macro-cell jump to its last segment boundary
 * (segments i .. resume - 1 add nothing; pre-integration is additive,
 * math.md §8.5) and stop if that is the end; when `resample`, those still
 * marching re-sample the front value there (what the next segment, or
 * isosurface crossing, starts from). The front value was sampled `back`
 * before boundary i (d / 2 where post-classification tracks isosurfaces:
 * the previous segment's midpoint; at most x_near), and the cell is looked
 * up there, so that a crossing between that sample and the boundary is not
 * skipped. */
CLR_INLINE void skip_and_restart(VOLUME_ARG, __global const uchar* restrict skip,
                                 const RenderParams* P, v3 o_idx, v3 u_idx, v3 inv_u, vf x_near,
                                 float d, float back, vi segments, int resample, vi* i,
                                 vi* active, vi* next_check, Segment* S, vi* count) {
  /* A look costs about a third of a sample and lanes leave their cells at
   * different steps, so the lanes look together, once three quarters of
   * those marching are due; the rest look early, which only re-reads a
   * known cell. (Every lane due: 2 % slower; any lane: 40 % slower.) */
  if (4 * count_lanes(*active & (*i >= *next_check)) < 3 * count_lanes(*active)) return;
  const vf x_look = x_near + fmax(to_vf(*i) * d - back, 0.0f);
  const vi resume =
      skip_empty(skip, P, o_idx, u_idx, inv_u, x_near, x_look, d, *i, *active, next_check);
  const vi skipped = *active & (resume > *i);
  if (!ANY(skipped)) return;
  *i = select(*i, resume, skipped);
  *active &= *i < segments;
  const vi restart = skipped & *active;
  if (resample && ANY(restart)) {
    v3 g;
    const vf s =
        sample_normalised(VOLUME_PASS, P, v3_mad(x_near + to_vf(*i) * d, u_idx, o_idx), &g);
    S->s_b = select(S->s_b, s, restart);
    S->g_b = v3_select(S->g_b, g, restart);
    *count += mask_to_01(restart);
  }
}

/* The sample at distance x along the rays (index space). */
#define SAMPLE_AT(x, grad) sample_normalised(VOLUME_PASS, &P, v3_mad((x), u_idx, o_idx), (grad))

/* Sign of s_f - s_b: +1, -1 or 0. */
CLR_INLINE vf falling_sign(vf s_f, vf s_b) {
  return select(select((vf)(0.0f), (vf)(-1.0f), s_f < s_b), (vf)(1.0f), s_f > s_b);
}

__kernel void raymarch(const RenderParams P, VOLUME_ARG, __global const float4* restrict tf,
                       __global const float4* restrict table, ISO_ARGS, LIGHT_ARGS,
                       __global const uchar* restrict skip, __global float4* restrict image,
                       __global uint* restrict sample_counts) {
  const vi px = (int)get_global_id(0) * TILE_W + LANE_IDS % TILE_W;
  const vi py = (int)get_global_id(1) * TILE_H + LANE_IDS / TILE_W;
  const vi inside = (px < P.width) & (py < P.height);
  if (!ANY(inside)) return;

  const vf su = 2.0f * (to_vf(px) + 0.5f) / (float)P.width - 1.0f;
  const vf sv = 1.0f - 2.0f * (to_vf(py) + 0.5f) / (float)P.height;
  v3 o, dir;
  if (P.projection == CLR_PROJECTION_PERSPECTIVE) {
    o = v3_splat(P.eye);
    dir = v3_mad(sv, v3_splat(P.up), v3_mad(su, v3_splat(P.right), v3_splat(P.forward)));
    dir = v3_scale(dir, rsqrt(v3_dot(dir, dir)));
  } else {
    o = v3_mad(sv, v3_splat(P.up), v3_mad(su, v3_splat(P.right), v3_splat(P.eye)));
    dir = v3_splat(P.forward);
  }
  /* The rays in voxel-index space, still parameterised by world length. */
  const v3 o_idx = v3_mul(v3_sub(o, v3_splat(P.origin)), v3_splat(P.inv_spacing));
  const v3 u_idx = v3_mul(dir, v3_splat(P.inv_spacing));
  const int n = P.table_size;
  const float d = P.step_world;
  const vf term = P.termination_opacity;

  rgba acc = {v3_make(0.0f, 0.0f, 0.0f), 0.0f};
  vi count = 0;
  vf x_near, x_far;
  const vi hit = inside & clip_to_box(o_idx, u_idx, P.dims, &x_near, &x_far);
  const vi segments = select((vi)(0), to_vi(ceil((x_far - x_near) / d)), hit);
  /* Segment i of a ray is [x_near + i d, min(x_near + (i + 1) d, x_far)]. */
  vi i = 0;
  vi active = hit;
#if EMPTY_SPACE_SKIP
  vi next_check = 0; /* see skip_empty */
  const v3 inv_u =
      v3_make(inverse_nonzero(u_idx.x), inverse_nonzero(u_idx.y), inverse_nonzero(u_idx.z));
#endif
  Segment S;
  S.dir = dir;
  S.s_f = S.s_b = 0.0f;
  S.g_f = S.g_b = v3_make(0.0f, 0.0f, 0.0f);
#if CLASSIFICATION_PREINTEGRATED
  S.s_b = SAMPLE_AT(x_near, &S.g_b);
  count += mask_to_01(active);
  while (ANY(active)) {
#if EMPTY_SPACE_SKIP
    skip_and_restart(VOLUME_PASS, skip, &P, o_idx, u_idx, inv_u, x_near, d, 0.0f, segments, 1, &i,
                     &active, &next_check, &S, &count);
    if (!ANY(active)) break;
#endif
    const vf xa = x_near + to_vf(i) * d;
    const vf xb = fmin(xa + d, x_far);
    S.s_f = S.s_b;
    S.g_f = S.g_b;
    S.s_b = SAMPLE_AT(xb, &S.g_b);
    S.len = xb - xa;
    S.vn = falling_sign(S.s_f, S.s_b);
    count += mask_to_01(active);
#if INTEGRAL_SCALE_INVARIANT
    composite_segment(&acc, table, n, iso, iso_count, &S, active, &P, lights);
#else
    /* Full steps read the 2D slice of length d; the exit's partial step
     * needs the third dimension. */
    const vf slice = S.len / d * (float)(P.table_depth - 1);
#if STANDARD_ALWAYS_3D
    rgba c = table_lookup_3d(table, n, P.table_depth, S.s_f, S.s_b, slice);
#else
    rgba c = table_lookup_2d(table + (size_t)(P.table_depth - 1) * n * n, n, S.s_f, S.s_b);
    const vi partial = active & (xa + d > x_far);
    if (ANY(partial)) {
      const rgba e = table_lookup_3d(table, n, P.table_depth, S.s_f, S.s_b, slice);
      c.rgb = v3_select(c.rgb, e.rgb, partial);
      c.a = select(c.a, e.a, partial);
    }
#endif
    c.a = select((vf)(0.0f), c.a, active);
    c.rgb = v3_select(v3_make(0.0f, 0.0f, 0.0f), c.rgb, active);
#if NEED_SHAPE
    const v3 g = v3_scale(v3_add(S.g_f, S.g_b), 0.5f);
    const vf vn = select(S.vn, -sign(v3_dot(g, dir)), S.vn == 0.0f);
    shade_composite(&acc, c.rgb, c.a, 1.0f, g, vn, v3_scale(dir, -1.0f), &P, lights);
#else
    composite(&acc, c.rgb, c.a);
#endif
#endif
    i += 1;
    active &= (i < segments) & (acc.a < term);
  }
#else
  /* Post-classification; isosurfaces are composited between consecutive
   * samples, so the entry and exit values are sampled too when any exist. */
  if (iso_count > 0) {
    S.s_b = SAMPLE_AT(x_near, &S.g_b);
    count += mask_to_01(active);
  }
  while (ANY(active)) {
#if EMPTY_SPACE_SKIP
    /* Without isosurfaces no front value is needed after a skip. */
    skip_and_restart(VOLUME_PASS, skip, &P, o_idx, u_idx, inv_u, x_near, d,
                     iso_count > 0 ? 0.5f * d : 0.0f, segments, iso_count > 0,
                     &i, &active, &next_check, &S, &count);
    if (!ANY(active)) break;
#endif
    const vf xa = x_near + to_vf(i) * d;
    const vf len = fmin(xa + d, x_far) - xa;
    v3 g;
    const vf s = SAMPLE_AT(mad(0.5f, len, xa), &g);
    count += mask_to_01(active);
    if (iso_count > 0) {
      S.s_f = select(S.s_f, S.s_b, active);
      S.g_f = v3_select(S.g_f, S.g_b, active);
      S.s_b = select(S.s_b, s, active);
      S.g_b = v3_select(S.g_b, g, active);
      S.vn = select((vf)(-1.0f), (vf)(1.0f), S.s_f > S.s_b);
      composite_segment(&acc, table, n, iso, iso_count, &S, active, &P, lights);
    }
    const rgba c = tf_lookup(tf, P.tf_size, s);
#if INTEGRAL_SCALE_INVARIANT
    const vf along = fabs(v3_dot(g, dir)) * P.value_scale; /* |grad t . u| */
    vf depth = c.a * along * len;
#else
    vf depth = c.a * len;
#endif
    vf factor = 1.0f;
#if SILHOUETTE == CLR_SILHOUETTE_EXACT
    /* Exact silhouettes fold into the depth: tau |grad t| len (math.md §6). */
    depth *= silhouette_factor(v3_length(g) * P.value_scale, along);
#elif SILHOUETTE == CLR_SILHOUETTE_APPROX
    factor = silhouette_factor(v3_length(g) * P.value_scale, along);
#endif
    const vf alpha = select((vf)(0.0f), 1.0f - exp(-depth), active);
#if NEED_SHAPE
    shade_composite(&acc, v3_scale(c.rgb, alpha), alpha, factor, g, -sign(v3_dot(g, dir)),
                    v3_scale(dir, -1.0f), &P, lights);
#else
    composite(&acc, v3_scale(c.rgb, alpha), alpha);
#endif
    /* A ray's last segment ends it; the exit's isosurface pass follows. */
    i += 1;
    active &= (i < segments) & (acc.a < term);
  }
  if (iso_count > 0) {
    const vi open = hit & (acc.a < term);
    if (ANY(open)) {
      S.s_f = S.s_b;
      S.g_f = S.g_b;
      S.s_b = SAMPLE_AT(x_far, &S.g_b);
      S.vn = select((vf)(-1.0f), (vf)(1.0f), S.s_f > S.s_b);
      count += mask_to_01(open);
      composite_segment(&acc, table, n, iso, iso_count, &S, open, &P, lights);
    }
  }
#endif
  FOR_LANES(k) {
    if (LANE_I(inside, k)) {
      const size_t pixel = (size_t)LANE_I(py, k) * (size_t)P.width + (size_t)LANE_I(px, k);
      image[pixel] = rgba_lane(acc, k);
      sample_counts[pixel] = (uint)LANE_I(count, k);
    }
  }
}
