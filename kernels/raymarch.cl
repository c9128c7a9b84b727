/* Ray marching, front to back (docs/theory.md §3-10): CLR_LANES rays per
 * work-item, a CLR_TILE_W x CLR_TILE_H tile of pixels, marching together as
 * vector lanes (lanes.clh; CLR_LANES = 1 is one plain scalar ray per
 * work-item).
 *
 * The file has two halves, in the way pbrt-v4's majorant iterator hands
 * segments to its integrators:
 *   - one TRAVERSAL (march_ray): clip the ray to the box, cut it into
 *     segments of the step d from where it enters, the last one ending
 *     exactly where it leaves (the lengths sum to the path length), jump
 *     over macro-cells the integrator may skip, stop at full opacity. It
 *     knows nothing of transfer functions and never touches an
 *     integrator's state: it asks the integrator, through CLR_INTEGRATE.
 *   - INTEGRATORS, each one set of functions with its own prefix:
 *       _begin (the ray's entry), _segment ([xa, xb]), _end (the exit);
 *       _resume (bricks: the march goes on at segment i in a later pass)
 *       and _restart (it goes on at boundary i after a jump), which re-take
 *       whatever the integrator carries from one segment to the next;
 *       _sample_back (how far before a boundary that carried sample lies)
 *       and _may_skip (which macro-cells it may skip: Open VKL's interval
 *       value range against the consumer's value ranges).
 *     Three exist:
 *       pre-integrated (pre_*): samples the segment ends and looks
 *         (s_f, s_b) up: scale-invariant in the one 2D table that serves
 *         every length; standard in the 3D table (s_f, s_b, len), whose
 *         last slice is len = d;
 *       post-classified (post_*): samples each segment at its midpoint:
 *         standard:        alpha = 1 - exp(-tau_p(s) len)
 *         scale-invariant: alpha = 1 - exp(-tau_d(s) |grad s . u| len) (K 8-11)
 *       each for both integrals; and the blend modes (blend_*: the max, min
 *       or mean of the field along the ray). Isosurfaces (scale-invariant
 *       only) are delta peaks composited exactly at each crossing, in
 *       traversal order, by the shared composite_segment. Every
 *       contribution goes through shade_composite (silhouettes,
 *       illumination, compositing).
 *
 * A new mode is a new integrator (its seven functions, and a case in
 * CLR_INTEGRATE and CLR_INTEGRATOR), never a new copy of the loop. Values
 * are normalised to the transfer-function domain throughout. The build
 * options, their defaults and the flags derived from them are in
 * options.clh. */

#include "options.clh"
#include "classify.clh"
#include "lanes.clh"
#include "shade.clh"
#include "shared_types.h"
#include "sampling.clh"

/* ------------------------------------------------------------------------
 * What the traversal and the integrators share. */

/* The launch's read-only inputs. */
typedef struct {
  const RenderParams* P;
  volume_ptr volume;
  __global const float4* tf;    /* 1D transfer function (post-classification) */
  __global const float4* table; /* pre-integration table(s) */
  /* Isosurfaces: iso[2i] = (normalised value, opacity, 0, 0), iso[2i + 1] =
   * (r, g, b, 0), sorted by value. */
  __global const float4* iso;
  int iso_count;
  __global const float4* lights; /* shade.clh */
  __global const uchar* skip;    /* empty-space skipping (transparent_cells) */
  /* Blend max, min: each macro-cell's value range (lo, hi), data units. */
  __global const float* cell_range;
  /* Clipping: P->clip_count half-spaces n . x <= D as (unit n, D), world. */
  __global const float4* clip;
} Inputs;

/* The rays of the lanes in voxel-index space, parameterised by world
 * length x, and where they enter and leave the box. */
typedef struct {
  v3 o_idx, u_idx;
  v3 dir; /* world, unit */
  vf x_near, x_far;
} Ray;

/* One segment: its ends' values and world gradients, where they are along
 * the rays, its length and the sign of v . grad s, which is that of
 * s_f - s_b (docs/theory.md §8.3). */
typedef struct {
  vf s_f, s_b;
  v3 g_f, g_b;
  vf x_f, x_b;
  vf len;
  vf vn;
} Segment;

/* The contribution that took a ray's opacity across the depth threshold:
 * its stretch [x0, x1] and the opacity before and after it (a1 = 0 until
 * one does). */
typedef struct {
  vf x0, x1, a0, a1;
} Crossing;

/* An integrator's state along the rays: what is composited so far, the
 * samples taken and the current segment, whose back end (s_b, g_b, x_b) is
 * the sample an integrator carries to the next segment; the blend modes'
 * value so far (normalised: the max or min, or the integral of s over
 * length); the depth output, the distance along the ray where the opacity
 * reached P->depth_threshold (blend max, min: of the extreme), else +inf,
 * found at the end from `crossing` (composite). */
typedef struct {
  rgba acc;
  vi count;
  Segment S;
  vf value;
  vf depth;
  Crossing crossing;
} March;

/* Value normalised to the transfer-function domain, and the world gradient
 * of the raw value (when CLR_NEED_GRADIENT), at distance x along the rays. */
CLR_INLINE vf sample_at(const Inputs* in, const Ray* r, vf x, v3* grad) {
  v3 grad_idx = v3_make(0.0f, 0.0f, 0.0f);
  const vf s = sample_volume(in->volume, in->P, v3_mad(x, r->u_idx, r->o_idx), &grad_idx);
  *grad = v3_mul(grad_idx, v3_splat(in->P->inv_spacing));
  return (s - in->P->value_lo) * in->P->value_scale;
}

/* Sign of s_f - s_b: +1, -1 or 0. */
CLR_INLINE vf falling_sign(vf s_f, vf s_b) {
  return select(select((vf)(0.0f), (vf)(-1.0f), s_f < s_b), (vf)(1.0f), s_f > s_b);
}

/* The depth output, after a contribution over [x0, x1] (x0 = x1 for an
 * isosurface) took the opacity from a0 to m->acc.a: the lanes that crossed
 * the threshold A there keep it (opacity never falls, so each lane keeps
 * one). Branch-free: a test of CLR_ANY here cost 8-16 % of a
 * post-classified frame on PoCL, the selects nothing measurable. */
CLR_INLINE void note_depth(March* m, const Inputs* in, vf a0, vf x0, vf x1) {
  const float A = in->P->depth_threshold;
  const vi reached = (a0 < A) & (m->acc.a >= A);
  Crossing* c = &m->crossing;
  c->x0 = select(c->x0, x0, reached);
  c->x1 = select(c->x1, x1, reached);
  c->a0 = select(c->a0, a0, reached);
  c->a1 = select(c->a1, m->acc.a, reached);
}

/* Where in the crossing contribution the threshold lies, taking its
 * attenuation as uniform over it: -ln(1 - a) grows linearly from x0 to x1. */
CLR_INLINE void finish_depth(March* m, const Inputs* in) {
  const float A = in->P->depth_threshold;
  const Crossing* c = &m->crossing;
  const vi found = c->a1 >= A;
  if (!CLR_ANY(found)) return;
  const vf t = log((1.0f - A) / (1.0f - c->a0)) / log((1.0f - c->a1) / (1.0f - c->a0));
  /* t is NaN for A = a1 = 1 (the contribution made the ray opaque) and 0 / 0. */
  const vf x = mix(c->x0, c->x1, select(clamp(t, 0.0f, 1.0f), (vf)(1.0f), isnan(t)));
  m->depth = select(m->depth, x, found);
}

/* ------------------------------------------------------------------------
 * Isosurfaces and table spans: one segment cut at its crossings. */

/* The continuous part of the span from -> to (fractions ta, tb of the
 * segment), looked up in the 2D table, in the lanes of `mask`. Its
 * silhouette factor uses |grad s . u| ~ |s_b - s_f| / len, its normal the
 * gradient interpolated at the span's middle. Only scale-invariant
 * pre-integration has spans; post-classification composites the samples
 * themselves (post_segment). */
CLR_INLINE void composite_span(March* m, const Inputs* in, const Ray* r, vf from, vf to, vf ta,
                               vf tb, vi mask) {
  if (!(CLR_CLASSIFICATION_PREINTEGRATED && CLR_INTEGRAL_SCALE_INVARIANT)) return;
  const Segment* S = &m->S;
  rgba c = table_lookup_sheared(in->table, in->P->table_size, from, to);
  c.a = select((vf)(0.0f), c.a, mask);
  c.rgb = v3_select(v3_make(0.0f, 0.0f, 0.0f), c.rgb, mask);
  const v3 g = v3_mix(S->g_f, S->g_b, 0.5f * (ta + tb));
  const vf factor =
      silhouette_factor(v3_length(g) * in->P->value_scale, fabs(S->s_b - S->s_f) / S->len);
  const vf a0 = m->acc.a;
  shade_composite(&m->acc, c.rgb, c.a, factor, g, S->vn, v3_scale(r->dir, -1.0f), in->P,
                  in->lights);
  note_depth(m, in, a0, mix(S->x_f, S->x_b, ta), mix(S->x_f, S->x_b, tb));
}

/* Isosurface crossings at fraction t of the segment, in the lanes of
 * `mask`: opacity and colour per lane, the gradient interpolated there. */
CLR_INLINE void composite_isosurface(March* m, const Inputs* in, const Ray* r, vf opacity, v3 color,
                                     vf t, vi mask) {
  const Segment* S = &m->S;
  const vf alpha = select((vf)(0.0f), opacity, mask);
  const v3 assoc = v3_scale(color, alpha);
  const v3 g = v3_mix(S->g_f, S->g_b, t);
  const vf factor = silhouette_factor(v3_length(g), fabs(v3_dot(g, r->dir)));
  const vf a0 = m->acc.a;
  shade_composite(&m->acc, assoc, alpha, factor, g, S->vn, v3_scale(r->dir, -1.0f), in->P,
                  in->lights);
  const vf x = mix(S->x_f, S->x_b, t);
  note_depth(m, in, a0, x, x);
}

/* The segment s_f -> s_b, cut at every isosurface it crosses
 * (min < s_iso <= max, so a crossing at a sample counts once), in the order
 * crossed: span, isosurface, span, ..., span; in the lanes of `active`. */
CLR_INLINE void composite_segment(March* m, const Inputs* in, const Ray* r, vi active) {
  const vf s_f = m->S.s_f, s_b = m->S.s_b;
  vf from = s_f, t_from = 0.0f;
  const int iso_count = in->iso_count;
  __global const float4* iso = in->iso;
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
      if (CLR_ANY(cross)) {
        const vf opacity = select((vf)(down.y), (vf)(up.y), rising);
        const v3 color =
            v3_select(v3_splat(iso[2 * (iso_count - 1 - k) + 1]), v3_splat(iso[2 * k + 1]), rising);
        const vf t = (v - s_f) * inv;
        composite_span(m, in, r, from, v, t_from, t, cross);
        composite_isosurface(m, in, r, opacity, color, t, cross);
        from = select(from, v, cross);
        t_from = select(t_from, t, cross);
      }
    }
  }
  composite_span(m, in, r, from, s_b, t_from, 1.0f, active);
}

/* ------------------------------------------------------------------------
 * What the two compositing integrators (pre_*, post_*) share. */

/* The sample carried into the next segment (S.s_b, g_b, x_b), re-taken at
 * x in the lanes `active`: where the march goes on after a jump or in a
 * later brick pass. */
CLR_INLINE void retake_sample(March* m, const Inputs* in, const Ray* r, vf x, vi active) {
  v3 g;
  const vf s = sample_at(in, r, x, &g);
  m->S.s_b = select(m->S.s_b, s, active);
  m->S.g_b = v3_select(m->S.g_b, g, active);
  m->S.x_b = select(m->S.x_b, x, active);
  m->count += mask_to_01(active);
}

/* The macro-cells around `cell` whose segments contribute exactly nothing,
 * in either integral: those holding values only where the transfer
 * function has zero attenuation, with a margin for table interpolation,
 * and no isosurface. skip[c] is cell c's chessboard distance to the
 * nearest cell that is not (0 for those; host/render/empty_space.hpp):
 * for k = skip[c] >= 1 the cube of cells c - (k - 1) .. c + (k - 1) may be
 * skipped (the answer every _may_skip gives, march_ray). */
CLR_INLINE vi transparent_cells(const Inputs* in, vi cell) {
  vi k;
  CLR_FOR_LANES(j) { CLR_LANE_I(k, j) = in->skip[CLR_LANE_I(cell, j)]; }
  return k;
}

/* ------------------------------------------------------------------------
 * Integrator: pre-integrated classification. Carries the sample at the
 * segment boundary. */

CLR_INLINE void pre_begin(March* m, const Inputs* in, const Ray* r, vi active) {
  m->S.s_b = sample_at(in, r, r->x_near, &m->S.g_b);
  m->S.x_b = r->x_near;
  m->count += mask_to_01(active);
}

CLR_INLINE void pre_segment(March* m, const Inputs* in, const Ray* r, vf xa, vf xb, vi active) {
  const RenderParams* P = in->P;
  Segment* S = &m->S;
  S->s_f = S->s_b;
  S->g_f = S->g_b;
  S->s_b = sample_at(in, r, xb, &S->g_b);
  S->x_f = xa;
  S->x_b = xb;
  S->len = xb - xa;
  S->vn = falling_sign(S->s_f, S->s_b);
  m->count += mask_to_01(active);
  if (CLR_INTEGRAL_SCALE_INVARIANT) {
    composite_segment(m, in, r, active);
    return;
  }
  /* Standard: full steps read the 2D slice of length d; the exit's partial
   * step needs the third dimension. */
  const int n = P->table_size;
  const float d = P->step_world;
  const vf slice = S->len / d * (float)(P->table_depth - 1);
  rgba c;
  if (CLR_STANDARD_ALWAYS_3D) {
    c = table_lookup_3d(in->table, n, P->table_depth, S->s_f, S->s_b, slice);
  } else {
    c = table_lookup_2d(in->table + (size_t)(P->table_depth - 1) * n * n, n, S->s_f, S->s_b);
    const vi partial = active & (xa + d > r->x_far);
    if (CLR_ANY(partial)) {
      const rgba e = table_lookup_3d(in->table, n, P->table_depth, S->s_f, S->s_b, slice);
      c.rgb = v3_select(c.rgb, e.rgb, partial);
      c.a = select(c.a, e.a, partial);
    }
  }
  c.a = select((vf)(0.0f), c.a, active);
  c.rgb = v3_select(v3_make(0.0f, 0.0f, 0.0f), c.rgb, active);
  const v3 g = v3_scale(v3_add(S->g_f, S->g_b), 0.5f);
  const vf vn = select(S->vn, -sign(v3_dot(g, r->dir)), S->vn == 0.0f);
  const vf a0 = m->acc.a;
  shade_composite(&m->acc, c.rgb, c.a, 1.0f, g, vn, v3_scale(r->dir, -1.0f), P, in->lights);
  note_depth(m, in, a0, xa, xb);
}

/* The exit adds nothing (the last segment ended there); the depth output. */
CLR_INLINE void pre_end(March* m, const Inputs* in, const Ray* r, vi open) {
  (void)r;
  (void)open;
  finish_depth(m, in);
}

/* The carried sample is the one at boundary x_i, where the march resumes
 * (after a jump or in a later brick pass alike). */
CLR_INLINE void pre_restart(March* m, const Inputs* in, const Ray* r, vi i, vi active) {
  if (!CLR_ANY(active)) return;
  retake_sample(m, in, r, r->x_near + to_vf(i) * in->P->step_world, active);
}
CLR_INLINE void pre_resume(March* m, const Inputs* in, const Ray* r, vi i, vi active) {
  pre_restart(m, in, r, i, active);
}
CLR_INLINE float pre_sample_back(const Inputs* in) {
  (void)in;
  return 0.0f;
}
/* Pre-integration is additive: transparent cells add nothing. */
CLR_INLINE vi pre_may_skip(const March* m, const Inputs* in, vi cell) {
  (void)m;
  return transparent_cells(in, cell);
}

/* ------------------------------------------------------------------------
 * Integrator: post-classification. Isosurfaces are composited between
 * consecutive samples, so when any exist the entry and exit values are
 * sampled too and the previous sample is carried. */

CLR_INLINE void post_begin(March* m, const Inputs* in, const Ray* r, vi active) {
  if (in->iso_count == 0) return;
  m->S.s_b = sample_at(in, r, r->x_near, &m->S.g_b);
  m->S.x_b = r->x_near;
  m->count += mask_to_01(active);
}

CLR_INLINE void post_segment(March* m, const Inputs* in, const Ray* r, vf xa, vf xb, vi active) {
  const RenderParams* P = in->P;
  const vf len = xb - xa;
  const vf x = mad(0.5f, len, xa);
  v3 g;
  const vf s = sample_at(in, r, x, &g);
  m->count += mask_to_01(active);
  if (in->iso_count > 0) {
    Segment* S = &m->S;
    S->s_f = select(S->s_f, S->s_b, active);
    S->g_f = v3_select(S->g_f, S->g_b, active);
    S->x_f = select(S->x_f, S->x_b, active);
    S->s_b = select(S->s_b, s, active);
    S->g_b = v3_select(S->g_b, g, active);
    S->x_b = select(S->x_b, x, active);
    S->vn = select((vf)(-1.0f), (vf)(1.0f), S->s_f > S->s_b);
    composite_segment(m, in, r, active);
  }
  const rgba c = tf_lookup(in->tf, P->tf_size, s);
  const vf along = fabs(v3_dot(g, r->dir)) * P->value_scale; /* |grad t . u| */
  vf depth = CLR_INTEGRAL_SCALE_INVARIANT ? c.a * along * len : c.a * len;
  vf factor = 1.0f;
  if (CLR_SILHOUETTE == CLR_SILHOUETTE_EXACT) {
    /* Exact silhouettes fold into the depth: tau |grad t| len (docs/theory.md §7.3). */
    depth *= silhouette_factor(v3_length(g) * P->value_scale, along);
  } else if (CLR_SILHOUETTE == CLR_SILHOUETTE_APPROX) {
    factor = silhouette_factor(v3_length(g) * P->value_scale, along);
  }
  const vf alpha = select((vf)(0.0f), 1.0f - exp(-depth), active);
  const vf a0 = m->acc.a;
  shade_composite(&m->acc, v3_scale(c.rgb, alpha), alpha, factor, g, -sign(v3_dot(g, r->dir)),
                  v3_scale(r->dir, -1.0f), P, in->lights);
  note_depth(m, in, a0, xa, xb);
}

/* The exit's isosurface pass: from the last sample to where the ray
 * leaves; then the depth output. */
CLR_INLINE void post_end(March* m, const Inputs* in, const Ray* r, vi open) {
  if (in->iso_count > 0 && CLR_ANY(open)) {
    Segment* S = &m->S;
    S->s_f = S->s_b;
    S->g_f = S->g_b;
    S->x_f = S->x_b;
    S->s_b = sample_at(in, r, r->x_far, &S->g_b);
    S->x_b = r->x_far;
    S->vn = select((vf)(-1.0f), (vf)(1.0f), S->s_f > S->s_b);
    m->count += mask_to_01(open);
    composite_segment(m, in, r, open);
  }
  finish_depth(m, in);
}

/* With isosurfaces the previous sample is carried: after a jump to
 * boundary x_i it is re-taken there (the cells from the last sample on
 * were looked at, post_sample_back, so no crossing lies between); in a
 * later brick pass, where segment i - 1 left it, its midpoint, from the
 * same floats as post_segment. Without isosurfaces nothing is carried. */
CLR_INLINE void post_restart(March* m, const Inputs* in, const Ray* r, vi i, vi active) {
  if (in->iso_count == 0 || !CLR_ANY(active)) return;
  retake_sample(m, in, r, r->x_near + to_vf(i) * in->P->step_world, active);
}
CLR_INLINE void post_resume(March* m, const Inputs* in, const Ray* r, vi i, vi active) {
  if (in->iso_count == 0 || !CLR_ANY(active)) return;
  const float d = in->P->step_world;
  const vf xa = r->x_near + to_vf(i - 1) * d;
  const vf xb = fmin(xa + d, r->x_far);
  retake_sample(m, in, r, mad(0.5f, xb - xa, xa), active);
}
CLR_INLINE float post_sample_back(const Inputs* in) {
  return in->iso_count == 0 ? 0.0f : 0.5f * in->P->step_world;
}
CLR_INLINE vi post_may_skip(const March* m, const Inputs* in, vi cell) {
  (void)m;
  return transparent_cells(in, cell);
}

/* 1 / u, with +-1e-30 standing in for a zero component. */
CLR_INLINE vf inverse_nonzero(vf u) {
  return 1.0f / select(u, copysign((vf)(1e-30f), u), fabs(u) < 1e-30f);
}

/* ------------------------------------------------------------------------
 * Integrator: blend modes (CLR_BLEND max, min, average). Each segment is
 * cut where the ray crosses voxel planes (a walk over the cells it passes,
 * as Amanatides and Woo's); on each piece, inside one trilinear cell, the
 * field along the ray is a cubic in the distance. The cubic is recovered
 * from two samples (values and the sampler's exact derivative along the
 * ray) at the piece's Gauss-Legendre points, so the piece's maximum and
 * minimum (its ends and stationary points) and its integral (the
 * two-point Gauss rule, exact for cubics) are exact up to float rounding.
 * Closed-form fields have no cells: each segment is one piece, and the
 * cubic's error is at most len^4 max|s''''| / 864 (docs/api.md, "Blend
 * modes"). The colour is the transfer function's at the value, with
 * opacity 1 - exp(-tau(value)) (blend_end). */

/* The Gauss-Legendre points of [0, 1], 1/2 -+ 1/(2 sqrt 3), and their distance. */
#define CLR_GAUSS_LO 0.21132487f
#define CLR_GAUSS_GAP 0.57735027f

/* H(t) = a + t (da + t (c2 + t c3)). */
CLR_INLINE vf cubic_at(vf a, vf da, vf c2, vf c3, vf t) {
  return mad(t, mad(t, mad(t, c3, c2), da), a);
}

/* The value starts below every maximum (above every minimum); the depth
 * of the mean is that of the ray's entry. */
CLR_INLINE void blend_begin(March* m, const Inputs* in, const Ray* r, vi active) {
  (void)in;
  const vf start = CLR_BLEND == CLR_BLEND_MAX   ? (vf)(-INFINITY)
                   : CLR_BLEND == CLR_BLEND_MIN ? (vf)(INFINITY)
                                                : (vf)(0.0f);
  m->value = select(m->value, start, active); /* bricks carry the other lanes' */
  if (CLR_BLEND == CLR_BLEND_AVERAGE) m->depth = select(m->depth, r->x_near, active);
}

/* Blend max, min: candidate value c at distance x, in the lanes `ok`,
 * replaces the extreme so far (and its depth) if it is beyond it; a tie
 * keeps the nearer position. */
CLR_INLINE void take_extreme(vf* v, vf* x_of_v, vf c, vf x, vi ok) {
  const vi beyond = ok & (CLR_BLEND == CLR_BLEND_MAX ? c > *v : c < *v);
  *v = select(*v, c, beyond);
  *x_of_v = select(*x_of_v, x, beyond);
}

/* Where the rays, at x inside the box, next cross a voxel plane (grid), or
 * `xb` (closed-form fields, or when rounding leaves no progress). */
CLR_INLINE vf next_plane(const Ray* r, v3 inv_u, vf x, vf xb) {
  if (CLR_FIELD != CLR_FIELD_GRID) return xb;
  const v3 p = v3_mad(x, r->u_idx, r->o_idx);
  const vf px = select(ceil(p.x) - 1.0f, floor(p.x) + 1.0f, inv_u.x > 0.0f);
  const vf py = select(ceil(p.y) - 1.0f, floor(p.y) + 1.0f, inv_u.y > 0.0f);
  const vf pz = select(ceil(p.z) - 1.0f, floor(p.z) + 1.0f, inv_u.z > 0.0f);
  const vf next = x + fmin(fmin((px - p.x) * inv_u.x, (py - p.y) * inv_u.y), (pz - p.z) * inv_u.z);
  return select(fmin(next, xb), xb, !(next > x));
}

/* One piece [x0, x1] inside one cell, in the lanes `live`. */
CLR_INLINE void blend_piece(March* m, const Inputs* in, const Ray* r, vf x0, vf x1, vi live) {
  const vf w = x1 - x0;
  v3 gp, gq;
  const vf fp = sample_at(in, r, mad(CLR_GAUSS_LO, w, x0), &gp);
  const vf fq = sample_at(in, r, mad(1.0f - CLR_GAUSS_LO, w, x0), &gq);
  m->count += 2 * mask_to_01(live);
  if (CLR_BLEND == CLR_BLEND_AVERAGE) {
    m->value += select((vf)(0.0f), 0.5f * w * (fp + fq), live);
    return;
  }
  /* The cubic through both points' values and slopes, in t with t = 0, 1
   * at the points (slopes per unit t); the piece is t0 <= t <= t1. */
  const vf unit = in->P->value_scale * (CLR_GAUSS_GAP * w);
  const vf da = v3_dot(gp, r->dir) * unit, db = v3_dot(gq, r->dir) * unit;
  const vf c2 = 3.0f * (fq - fp) - 2.0f * da - db;
  const vf c3 = 2.0f * (fp - fq) + da + db;
  const float t0 = -CLR_GAUSS_LO / CLR_GAUSS_GAP, t1 = (1.0f - CLR_GAUSS_LO) / CLR_GAUSS_GAP;
  /* Stationary points: roots of 3 c3 t^2 + 2 c2 t + da, in the stable form
   * (q / A and C / q); one not finite or outside (t0, t1) is dropped. */
  const vf A = 3.0f * c3, B = 2.0f * c2;
  const vf disc = B * B - 4.0f * A * da;
  const vf q = -0.5f * (B + copysign(sqrt(fmax(disc, 0.0f)), B));
  const vf r1 = q / A, r2 = da / q;
  const vi real = disc >= 0.0f;
  const vi in1 = real & (r1 > t0) & (r1 < t1), in2 = real & (r2 > t0) & (r2 < t1);
  const vf e0 = cubic_at(fp, da, c2, c3, (vf)(t0)), e1 = cubic_at(fp, da, c2, c3, (vf)(t1));
  const vf h1 = cubic_at(fp, da, c2, c3, select((vf)(0.0f), r1, in1));
  const vf h2 = cubic_at(fp, da, c2, c3, select((vf)(0.0f), r2, in2));
  /* Candidates in the order along the ray, so that a tie keeps the
   * nearest; t maps to x0 + w (CLR_GAUSS_LO + t CLR_GAUSS_GAP). */
  const vi first_root = r1 < r2;
  const vf ta = select(r2, r1, first_root), tb = select(r1, r2, first_root);
  const vf ha = select(h2, h1, first_root), hb = select(h1, h2, first_root);
  const vi ina = select(in2, in1, first_root), inb = select(in1, in2, first_root);
  const vf scale = CLR_GAUSS_GAP * w, base = mad(CLR_GAUSS_LO, w, x0);
  take_extreme(&m->value, &m->depth, e0, x0, live);
  take_extreme(&m->value, &m->depth, ha, mad(ta, scale, base), live & ina);
  take_extreme(&m->value, &m->depth, hb, mad(tb, scale, base), live & inb);
  take_extreme(&m->value, &m->depth, e1, x1, live);
}

/* The segment [xa, xb], piece by piece through the cells it crosses. */
CLR_INLINE void blend_segment(March* m, const Inputs* in, const Ray* r, vf xa, vf xb, vi active) {
  const v3 inv_u = v3_make(inverse_nonzero(r->u_idx.x), inverse_nonzero(r->u_idx.y),
                           inverse_nonzero(r->u_idx.z));
  vf x = xa;
  vi live = active & (xb > xa);
  while (CLR_ANY(live)) {
    const vf x1 = next_plane(r, inv_u, x, xb);
    blend_piece(m, in, r, x, x1, live);
    x = select(x, x1, live);
    live &= x < xb;
  }
}

/* The pixel: the value (the mean for average), the transfer function's
 * colour there, opacity 1 - exp(-tau(value)). */
CLR_INLINE void blend_end(March* m, const Inputs* in, const Ray* r, vi open) {
  if (CLR_BLEND == CLR_BLEND_AVERAGE) {
    m->value = select(m->value, m->value / (r->x_far - r->x_near), open);
  }
  const rgba c = tf_lookup(in->tf, in->P->tf_size, m->value);
  const vf alpha = 1.0f - exp(-c.a);
  /* Only the lanes that end here (with bricks, others carry their state). */
  m->acc.rgb = v3_select(m->acc.rgb, v3_scale(c.rgb, alpha), open);
  m->acc.a = select(m->acc.a, alpha, open);
}

/* No sample is carried: each segment samples its own pieces. */
CLR_INLINE void blend_restart(March* m, const Inputs* in, const Ray* r, vi i, vi active) {
  (void)m;
  (void)in;
  (void)r;
  (void)i;
  (void)active;
}
CLR_INLINE void blend_resume(March* m, const Inputs* in, const Ray* r, vi i, vi active) {
  blend_restart(m, in, r, i, active);
}
CLR_INLINE float blend_sample_back(const Inputs* in) {
  (void)in;
  return 0.0f;
}
/* Max (min) may skip a cell whose largest (smallest) value cannot raise
 * (lower) the ray's extreme so far: the cell alone (1), from its value
 * range in cell_range. The mean sees every cell (0; the host never skips
 * for it). */
CLR_INLINE vi blend_may_skip(const March* m, const Inputs* in, vi cell) {
  if (CLR_BLEND == CLR_BLEND_AVERAGE) return 0;
  const int end = CLR_BLEND == CLR_BLEND_MAX ? 1 : 0;
  vf bound;
  CLR_FOR_LANES(k) { CLR_LANE(bound, k) = in->cell_range[2 * CLR_LANE_I(cell, k) + end]; }
  bound = (bound - in->P->value_lo) * in->P->value_scale;
  return mask_to_01(CLR_BLEND == CLR_BLEND_MAX ? bound <= m->value : bound >= m->value);
}

/* ------------------------------------------------------------------------
 * The integrator interface the traversal calls: CLR_INTEGRATE(fn, ...)
 * calls this build's integrator's fn (options.clh: CLR_INTEGRATOR), the one
 * place the choice is made; a constant condition, so it folds away. Each
 * integrator has them all:
 *   begin(m, in, r, active)           at the ray's entry x_near
 *   segment(m, in, r, xa, xb, active) the segment [xa, xb]
 *   end(m, in, r, open)               the end of a pass: the exit x_far in
 *                                     the lanes `open` (hit, not terminated,
 *                                     their last segment marched), and
 *                                     every lane's outputs so far
 *   resume(m, in, r, i, active)       bricks: the march goes on at segment
 *                                     i > 0, in a pass after the one that
 *                                     marched segment i - 1
 *   restart(m, in, r, i, active)      the march goes on at boundary i after
 *                                     a jump: segments before it added
 *                                     nothing
 *   sample_back(in)                   how far before a segment boundary
 *                                     (world units) the sample carried into
 *                                     the next segment was taken: a jump
 *                                     must find the cells from there on
 *                                     skippable, so it never skips past a
 *                                     crossing
 *   may_skip(m, in, cell)             k per lane: the cube of macro-cells
 *                                     cell - (k - 1) .. cell + (k - 1) may
 *                                     be skipped (k >= 1), or not (0) */
#define CLR_INTEGRATE(fn, ...)                                      \
  (CLR_INTEGRATOR == CLR_INTEGRATOR_BLEND ? blend_##fn(__VA_ARGS__) \
   : CLR_INTEGRATOR == CLR_INTEGRATOR_PRE ? pre_##fn(__VA_ARGS__)   \
                                          : post_##fn(__VA_ARGS__))

/* ------------------------------------------------------------------------
 * The traversal. */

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

/* Entry and exit distances of the rays with the box [0, dims - 1] (index
 * space; x is world length). Returns the lanes whose ray hits. */
CLR_INLINE vi clip_to_box(Ray* r, int4 dims) {
  vf lx, hx, ly, hy, lz, hz;
  vi outside = 0;
  clip_slab(r->o_idx.x, r->u_idx.x, (float)(dims.x - 1), &lx, &hx, &outside);
  clip_slab(r->o_idx.y, r->u_idx.y, (float)(dims.y - 1), &ly, &hy, &outside);
  clip_slab(r->o_idx.z, r->u_idx.z, (float)(dims.z - 1), &lz, &hz, &outside);
  r->x_near = fmax(fmax(fmax(lx, ly), lz), 0.0f);
  r->x_far = fmin(fmin(hx, hy), hz);
  return (r->x_far > r->x_near) & (outside == 0);
}

/* Clipping: narrows [x_near, x_far] of the rays from world point o along
 * r->dir to the half-spaces n . p <= D. Along the ray n . p = n . o + x n . u,
 * so each plane bounds x from above where n . u > 0 and from below where
 * n . u < 0; a ray parallel to a plane is kept whole or not at all
 * (points on the plane are kept, as on the box's faces). Returns the
 * lanes whose interval is left non-empty; the march then starts and ends
 * on the planes, with partial segments, as it does on the box. */
CLR_INLINE vi clip_to_planes(Ray* r, v3 o, const Inputs* in) {
  vi outside = 0;
  for (int k = 0; k < in->P->clip_count; ++k) {
    const float4 plane = in->clip[k];
    const v3 n = v3_splat(plane);
    const vf nu = v3_dot(n, r->dir);
    const vf room = plane.w - v3_dot(n, o); /* D - n . o */
    const vi parallel = isless(fabs(nu), (vf)(1e-30f));
    outside |= parallel & isless(room, (vf)(0.0f));
    const vf x = room / select(nu, (vf)(1.0f), parallel);
    r->x_far = select(r->x_far, fmin(r->x_far, x), !parallel & (nu > 0.0f));
    r->x_near = select(r->x_near, fmax(r->x_near, x), !parallel & (nu < 0.0f));
  }
  return (r->x_far > r->x_near) & (outside == 0);
}

/* Empty-space skipping. The macro-cells (macro_dims.w voxels per axis,
 * sharing their faces' voxels with their neighbours) that the integrator
 * may skip (its may_skip: k per lane, the cube of cells c - (k - 1) ..
 * c + (k - 1) around cell c, none for k = 0). For the lanes `look`, at
 * segment boundary x_i = x_near + i d, from the point x_look <= x_i (where
 * the sample the integrator carries was taken): returns the last boundary
 * inside that cube where the cell that contains x_look may be skipped (the
 * march resumes there, and nothing from x_look on was missed), else i; and
 * sets `next_check` to the first boundary past the cube (the cell itself
 * where it may not be skipped), since until then the lane is inside cells
 * already looked at. */
CLR_INLINE vi skip_empty(const March* m, const Inputs* in, const Ray* r, v3 inv_u, vf x_look,
                         float d, vi i, vi look, vi* next_check) {
  const RenderParams* P = in->P;
  const v3 o = r->o_idx;
  const v3 p = v3_mad(x_look, r->u_idx, o);
  const float size = (float)P->macro_dims.w;
  const float inv_cell = 1.0f / size;
  const vi cx = clamp(to_vi(p.x * inv_cell), 0, P->macro_dims.x - 1);
  const vi cy = clamp(to_vi(p.y * inv_cell), 0, P->macro_dims.y - 1);
  const vi cz = clamp(to_vi(p.z * inv_cell), 0, P->macro_dims.z - 1);
  const vi cell = (cz * P->macro_dims.y + cy) * P->macro_dims.x + cx;
  const vi empty = CLR_INTEGRATE(may_skip, m, in, cell);
  /* Exit distance from the cube along the ray. It spans cells
   * cx - below .. cx + below on x (likewise y, z): faces at
   * (cx - below) size and (cx + below + 1) size. */
  const vi below = max(empty, 1) - 1, above = below + 1;
  const vf tx = (to_vf(select(cx - below, cx + above, inv_u.x > 0.0f)) * size - o.x) * inv_u.x;
  const vf ty = (to_vf(select(cy - below, cy + above, inv_u.y > 0.0f)) * size - o.y) * inv_u.y;
  const vf tz = (to_vf(select(cz - below, cz + above, inv_u.z > 0.0f)) * size - o.z) * inv_u.z;
  const vf x_exit = fmin(fmin(tx, ty), tz);
  const vi last = max(i, to_vi(floor((x_exit - r->x_near) * (1.0f / d))));
  *next_check = select(*next_check, last + 1, look);
  return select(i, last, look & (empty != 0));
}

/* Empty-space skipping at segment i of the `active` lanes (skip_empty):
 * lanes inside a macro-cell the integrator may skip jump to its last
 * segment boundary (segments i .. resume - 1 add nothing; pre-integration is
 * additive, docs/theory.md §3.4) and stop if that
 * is the end; for those still marching the integrator restarts there
 * (re-taking what the next segment, or isosurface crossing, starts from). */
CLR_INLINE void skip_and_restart(March* m, const Inputs* in, const Ray* r, v3 inv_u, float d,
                                 vi segments, vi* i, vi* active, vi* next_check) {
  /* A look costs about a third of a sample and lanes leave their cells at
   * different steps, so the lanes look together, once three quarters of
   * those marching are due; the rest look early, which only re-reads a
   * known cell. (Every lane due: 2 % slower; any lane: 40 % slower.) */
  if (4 * count_lanes(*active & (*i >= *next_check)) < 3 * count_lanes(*active)) return;
  const vf x_look = r->x_near + fmax(to_vf(*i) * d - CLR_INTEGRATE(sample_back, in), 0.0f);
  const vi resume = skip_empty(m, in, r, inv_u, x_look, d, *i, *active, next_check);
  const vi skipped = *active & (resume > *i);
  if (!CLR_ANY(skipped)) return;
  *i = select(*i, resume, skipped);
  *active &= *i < segments;
  CLR_INTEGRATE(restart, m, in, r, *i, skipped & *active);
}

/* Bricks (CLR_BRICKED): whether this pass's brick owns segment i of the
 * rays, the one starting at x_near + i d: it does when that point lies in
 * its box [own_lo, own_hi) (infinite on the volume's outer faces). Every
 * pass decides from the same floats, so each segment has exactly one
 * owner, and an isosurface crossing on a brick face is composited once.
 * Without bricks every segment is owned. */
CLR_INLINE vi owns_segment(const Inputs* in, const Ray* r, vi i) {
  if (!CLR_BRICKED) return i >= INT_MIN; /* every lane: a mask of true */
  const v3 p = v3_mad(r->x_near + to_vf(i) * in->P->step_world, r->u_idx, r->o_idx);
  const float4 lo = in->P->own_lo, hi = in->P->own_hi;
  return (p.x >= lo.x) & (p.x < hi.x) & (p.y >= lo.y) & (p.y < hi.y) & (p.z >= lo.z) &
         (p.z < hi.z);
}

/* Bricks: the first segment this pass's brick owns, in the lanes `live`
 * (`segments` where it owns none). The owned box's entry along the ray
 * gives it to within rounding; a few looks at owns_segment settle it. */
CLR_INLINE vi first_owned_segment(const Inputs* in, const Ray* r, vi segments, vi live) {
  const float d = in->P->step_world;
  const float4 lo = in->P->own_lo, hi = in->P->own_hi;
  vf x_in = r->x_near, x_out = r->x_far;
  const v3 o = r->o_idx, u = r->u_idx;
  const vf ox[3] = {o.x, o.y, o.z}, ux[3] = {u.x, u.y, u.z};
  const float l[3] = {lo.x, lo.y, lo.z}, h[3] = {hi.x, hi.y, hi.z};
  vi outside = 0;
  _Pragma("unroll") for (int a = 0; a < 3; ++a) {
    const vi parallel = isless(fabs(ux[a]), (vf)(1e-30f));
    outside |= parallel & (isless(ox[a], (vf)(l[a])) | isgreaterequal(ox[a], (vf)(h[a])));
    const vf inv = 1.0f / select(ux[a], (vf)(1.0f), parallel);
    const vf t0 = (l[a] - ox[a]) * inv, t1 = (h[a] - ox[a]) * inv;
    x_in = select(fmax(x_in, fmin(t0, t1)), x_in, parallel);
    x_out = select(fmin(x_out, fmax(t0, t1)), x_out, parallel);
  }
  const vi crosses = live & (outside == 0) & (x_out >= x_in);
  /* NaN and infinite estimates (rays along a face) start from 0. */
  const vf est = floor((x_in - r->x_near) / d) - 1.0f;
  vi i = select((vi)(0), clamp(to_vi(fmax(est, 0.0f)), 0, max(segments, 1) - 1),
                crosses & isfinite(est));
  vi looking = crosses;
  for (int k = 0; k < 4 && CLR_ANY(looking); ++k) {
    looking &= (i < segments) & !owns_segment(in, r, i);
    i += mask_to_01(looking);
  }
  return select(segments, i, crosses & owns_segment(in, r, i) & (i < segments));
}

/* The whole march of the lanes `hit`: segment i of a ray is
 * [x_near + i d, min(x_near + (i + 1) d, x_far)]. With bricks (one pass
 * per brick, front to back, the march's state carried between passes in
 * `m`) a pass marches the segments its brick owns. */
CLR_INLINE void march_ray(March* m, const Inputs* in, const Ray* r, vi hit) {
  const float d = in->P->step_world;
  const vf term = in->P->termination_opacity;
  const vi segments = select((vi)(0), to_vi(ceil((r->x_far - r->x_near) / d)), hit);
  vi i = 0;
  vi active = hit & (m->acc.a < term);
  vi next_check = 0; /* see skip_empty */
  const v3 inv_u = v3_make(inverse_nonzero(r->u_idx.x), inverse_nonzero(r->u_idx.y),
                           inverse_nonzero(r->u_idx.z));
  if (CLR_BRICKED) {
    i = first_owned_segment(in, r, segments, active);
    active &= i < segments;
    next_check = i;
  }
  CLR_INTEGRATE(begin, m, in, r, active & (i == 0));
  if (CLR_BRICKED) CLR_INTEGRATE(resume, m, in, r, i, active & (i > 0));
  while (CLR_ANY(active)) {
    if (CLR_EMPTY_SPACE_SKIP) {
      skip_and_restart(m, in, r, inv_u, d, segments, &i, &active, &next_check);
      if (CLR_BRICKED) active &= owns_segment(in, r, i); /* a jump may leave the brick */
      if (!CLR_ANY(active)) break;
    }
    const vf xa = r->x_near + to_vf(i) * d;
    const vf xb = fmin(xa + d, r->x_far);
    /* The cell CLR_PREFETCH segments on (sampling.clh). */
    if (CLR_PREFETCH > 0) {
      prefetch_cell(in->volume, in->P, v3_mad(xa + (float)CLR_PREFETCH * d, r->u_idx, r->o_idx));
    }
    CLR_INTEGRATE(segment, m, in, r, xa, xb, active);
    /* A ray's last segment ends it. */
    i += 1;
    active &= (i < segments) & (m->acc.a < term);
    if (CLR_BRICKED) active &= owns_segment(in, r, i);
  }
  /* The ray's end, in the pass that owns its last segment. */
  CLR_INTEGRATE(end, m, in, r, hit & (m->acc.a < term) & owns_segment(in, r, segments - 1));
}

/* The carried state's slots (CLR_RAY_STATE_FIELDS, shared_types.h), kind by
 * kind: the start of a ray that has met nothing (in March m), the load of
 * lane k from a pixel's floats `state` (a private copy) and the store to
 * them. */
#define CLR_RAY_START(slot, member, kind, fresh) CLR_RAY_START_##kind(member, fresh)
#define CLR_RAY_START_KEPT(member, fresh) m.member = (fresh);
#define CLR_RAY_START_OWN(member, fresh) m.member = (fresh);
#define CLR_RAY_START_BITS(member, fresh) m.member = (int)(fresh);
#define CLR_RAY_START_OUT(member, fresh)
#define CLR_RAY_LOAD(slot, member, kind, fresh) CLR_RAY_LOAD_##kind(member, state[CLR_RAY_##slot])
#define CLR_RAY_LOAD_KEPT(member, from) CLR_LANE(m.member, k) = (from);
#define CLR_RAY_LOAD_OWN(member, from) CLR_LANE(m.member, k) = (from);
#define CLR_RAY_LOAD_BITS(member, from) CLR_LANE_I(m.member, k) = as_int(from);
#define CLR_RAY_LOAD_OUT(member, from)
#define CLR_RAY_STORE(slot, member, kind, fresh) CLR_RAY_STORE_##kind(member, state[CLR_RAY_##slot])
#define CLR_RAY_STORE_KEPT(member, to) (to) = CLR_LANE(m.member, k);
#define CLR_RAY_STORE_OWN(member, to) (to) = CLR_LANE(m.member, k);
#define CLR_RAY_STORE_BITS(member, to) (to) = as_float(CLR_LANE_I(m.member, k));
#define CLR_RAY_STORE_OUT(member, to) (to) = (member);

/* The host binds these arguments by name (host/render/renderer.cpp, through
 * clGetKernelArgInfo), so their order is this signature's alone. */
__kernel void raymarch(const RenderParams params, volume_ptr restrict volume,
                       __global const float4* restrict tf, __global const float4* restrict table,
                       __global const float4* restrict iso, const int iso_count,
                       __global const float4* restrict lights, __global const uchar* restrict skip,
                       __global const float* restrict cell_range,
                       __global const float4* restrict clip, __global float4* restrict image,
                       __global float* restrict values, __global float* restrict depths,
                       __global uint* restrict sample_counts, __global float* restrict carry) {
  const vi px = (int)get_global_id(0) * CLR_TILE_W + CLR_LANE_IDS % CLR_TILE_W;
  const vi py = (int)get_global_id(1) * CLR_TILE_H + CLR_LANE_IDS / CLR_TILE_W;
  const vi inside = (px < params.width) & (py < params.height);
  if (!CLR_ANY(inside)) return;

  const vf su = 2.0f * (to_vf(px) + 0.5f) / (float)params.width - 1.0f;
  const vf sv = 1.0f - 2.0f * (to_vf(py) + 0.5f) / (float)params.height;
  v3 o, dir;
  if (params.projection == CLR_PROJECTION_PERSPECTIVE) {
    o = v3_splat(params.eye);
    dir = v3_mad(sv, v3_splat(params.up),
                 v3_mad(su, v3_splat(params.right), v3_splat(params.forward)));
    dir = v3_scale(dir, rsqrt(v3_dot(dir, dir)));
  } else {
    o = v3_mad(sv, v3_splat(params.up), v3_mad(su, v3_splat(params.right), v3_splat(params.eye)));
    dir = v3_splat(params.forward);
  }
  const Inputs in = {&params, volume, tf, table, iso, iso_count, lights, skip, cell_range, clip};
  Ray r;
  r.o_idx = v3_mul(v3_sub(o, v3_splat(params.origin)), v3_splat(params.inv_spacing));
  r.u_idx = v3_mul(dir, v3_splat(params.inv_spacing));
  r.dir = dir;
  vi hit = inside & clip_to_box(&r, params.dims);
  if (params.clip_count > 0) hit &= clip_to_planes(&r, o, &in);

  March m;
  m.S.s_f = m.S.s_b = 0.0f;
  m.S.g_f = m.S.g_b = v3_make(0.0f, 0.0f, 0.0f);
  m.S.x_f = m.S.x_b = 0.0f;
  m.S.len = 1.0f;
  m.S.vn = 0.0f;
  /* The carried state of a ray that has met nothing; with bricks, as the
   * previous pass left it (the host fills `carry` with the fresh state
   * first). CLR_RAY_FLOATS floats a pixel, slot by slot as
   * CLR_RAY_STATE_FIELDS (shared_types.h) lists them, moved as whole
   * float4s through a private copy: moving the slots one by one to global
   * memory cost 10 % of a bricked pre-integrated frame (PoCL). */
  CLR_RAY_STATE_FIELDS(CLR_RAY_START)
  if (CLR_BRICKED) {
    CLR_FOR_LANES(k) {
      if (CLR_LANE_I(inside, k)) {
        __global const float4* from =
            (__global const float4*)carry +
            (CLR_RAY_FLOATS / 4) *
                ((size_t)CLR_LANE_I(py, k) * (size_t)params.width + (size_t)CLR_LANE_I(px, k));
        float state[CLR_RAY_FLOATS];
        _Pragma("unroll") for (int q = 0; q < CLR_RAY_FLOATS / 4; ++q) vstore4(from[q], q, state);
        CLR_RAY_STATE_FIELDS(CLR_RAY_LOAD)
      }
    }
  }
  march_ray(&m, &in, &r, hit);
  /* Camera-space depth: along the viewing direction (perspective rays
   * leave the eye, orthographic ones its plane). */
  const vf depth = m.depth * v3_dot(dir, v3_splat(params.forward));

  CLR_FOR_LANES(k) {
    if (CLR_LANE_I(inside, k)) {
      const size_t pixel =
          (size_t)CLR_LANE_I(py, k) * (size_t)params.width + (size_t)CLR_LANE_I(px, k);
      image[pixel] = rgba_lane(m.acc, k);
      /* The blend modes' value in data units; NaN where the ray misses. */
      const float pixel_value =
          CLR_LANE_I(hit, k) ? CLR_LANE(m.value, k) / params.value_scale + params.value_lo : NAN;
      if (CLR_BLEND != CLR_BLEND_COMPOSITE) values[pixel] = pixel_value;
      const float pixel_depth = CLR_LANE_I(hit, k) ? CLR_LANE(depth, k) : INFINITY;
      depths[pixel] = pixel_depth;
      sample_counts[pixel] = (uint)CLR_LANE_I(m.count, k);
      /* The state holds the outputs too, so that it alone is the image so
       * far (sort-last: Renderer::march). */
      if (CLR_BRICKED) {
        float state[CLR_RAY_FLOATS] = {0.0f};
        CLR_RAY_STATE_FIELDS(CLR_RAY_STORE)
        __global float4* to = (__global float4*)carry + (CLR_RAY_FLOATS / 4) * pixel;
        _Pragma("unroll") for (int q = 0; q < CLR_RAY_FLOATS / 4; ++q) to[q] = vload4(q, state);
      }
    }
  }
}
