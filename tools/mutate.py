#!/usr/bin/env python3
"""Mutation testing of the OpenCL kernels.

Each mutant is a small, plausible bug in kernels/ (a wrong operator, a
swapped argument, an off-by-one segment, a dropped term, a wrong
normalisation or comparison, a wrong table axis, a missed lane mask). The
tool copies kernels/ to a scratch folder, applies one mutant, and runs the
test binaries of a build against it through CLRENDER_KERNEL_DIR (the
binaries load their kernels from there; nothing is rebuilt). A mutant is
KILLED when a test fails, and the first failing test is named; SURVIVED
when every test passes; STALE when its anchor text is no longer in the
kernels (the kernels were reorganised: rewrite the anchor, keep the bug);
BROKEN when the mutated kernels do not build for the tests at all, which
says nothing about the tests (rewrite the mutant so that it compiles).

Mutants are described by what they break, so that each can be re-anchored
when the code moves; the anchor is an exact snippet that must occur once.

    python3 tools/mutate.py                 # fast: each mutant against its own subset
    python3 tools/mutate.py --full          # each mutant against the whole kernel and render suites
    python3 tools/mutate.py --only NAME,... # some mutants
    python3 tools/mutate.py --list          # the mutants and what they break
    python3 tools/mutate.py --json out.json # also write the results

Exits 1 when any mutant survived or is stale or broken, 0 when all were
killed. The unmutated kernels are run first against the union of the
subsets; if they fail, nothing is reported.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import List, Optional

ROOT = Path(__file__).resolve().parent.parent


@dataclass
class Mutant:
    name: str
    breaks: str  # what the bug does, in words
    file: str  # under kernels/
    anchor: str  # exact text, once in the file
    replacement: str
    tests: str  # gtest filter (kernel and render suites) expected to kill it
    suites: List[str] = field(default_factory=lambda: ["kernel", "render"])


R = "raymarch.cl"
M: List[Mutant] = [
    # --- the traversal -----------------------------------------------------
    Mutant("last_partial_segment_dropped",
           "the ray's last, partial segment is not marched (floor instead of ceil of the "
           "segment count): the exit's stretch is lost",
           R, "to_vi(ceil((r->x_far - r->x_near) / d))", "to_vi(floor((r->x_far - r->x_near) / d))",
           "*Additiv*:*PartialSegment*:*ExitSegment*:*UniformMedium*:*RaymarchVsReference*"),
    Mutant("last_segment_full_length",
           "the last segment runs a full step past the exit instead of ending on it",
           R, "const vf xb = fmin(xa + d, r->x_far);", "const vf xb = xa + d;",
           "*Additiv*:*PartialSegment*:*ExitSegment*:*UniformMedium*:*RaymarchVsReference*"),
    Mutant("entry_not_clamped_to_eye",
           "rays may start behind the eye (x_near not clamped at 0): a perspective eye "
           "inside the box sees what is behind it",
           R, "r->x_near = fmax(fmax(fmax(lx, ly), lz), 0.0f);", "r->x_near = fmax(fmax(lx, ly), lz);",
           "*EyeInside*:*Inside*"),
    Mutant("slab_far_face_off_by_one",
           "the box's far faces at dims instead of dims - 1: rays march one voxel too far",
           R, "clip_slab(r->o_idx.x, r->u_idx.x, (float)(dims.x - 1), &lx, &hx, &outside);",
           "clip_slab(r->o_idx.x, r->u_idx.x, (float)(dims.x), &lx, &hx, &outside);",
           "*RaymarchVsReference*:*Ramp*:*Blend*"),
    Mutant("perspective_rays_not_normalised",
           "perspective ray directions are not unit length, so world lengths are wrong",
           R, "dir = v3_scale(dir, rsqrt(v3_dot(dir, dir)));", "",
           "*RaymarchVsReference*:*Perspective*:*perspective*"),
    Mutant("termination_ignored_opacity",
           "early termination compares the sample count instead of the opacity: rays stop "
           "after the first segment",
           R, "active &= (i < segments) & (m->acc.a < term);", "active &= (i < segments) & (i < 1);",
           "*RaymarchVsReference*:*Termination*"),
    # --- clipping ----------------------------------------------------------
    Mutant("clip_planes_ignored", "the clipping planes and crop box are not applied",
           R, "if (params.clip_count > 0) hit &= clip_to_planes(&r, o, &in);", "",
           "*Clip*:*UniformMedium*"),
    Mutant("clip_entry_plane_ignored",
           "a plane facing the ray does not move its entry (only exits are clipped)",
           R, "r->x_near = select(r->x_near, fmax(r->x_near, x), !parallel & (nu < 0.0f));", "",
           "*Clip*:*UniformMedium*"),
    Mutant("clip_parallel_ray_kept",
           "a ray parallel to a plane and outside its half-space is kept",
           R, "outside |= parallel & isless(room, (vf)(0.0f));", "",
           "*Clip*"),
    # --- pre-integration ---------------------------------------------------
    Mutant("table_front_back_swapped",
           "the scale-invariant table is read the wrong way round (s_b, s_f): colour order "
           "along the ray reversed",
           R, "table_lookup_sheared(in->table, in->P->table_size, from, to)",
           "table_lookup_sheared(in->table, in->P->table_size, to, from)",
           "*Orientation*:*Robustness*:*RaymarchVsReference*:*Preintegrat*"),
    Mutant("table_2d_axes_swapped",
           "the standard 2D table is indexed (s_b, s_f) instead of (s_f, s_b)",
           "classify.clh", "return table_bilinear(table, iy * n + ix, n, x - to_vf(ix), y - to_vf(iy));",
           "return table_bilinear(table, ix * n + iy, n, y - to_vf(iy), x - to_vf(ix));",
           "*Orientation*:*RaymarchVsReference*:*Standard*"),
    Mutant("standard_partial_uses_2d",
           "the exit's partial segment of the standard integral is looked up in the full-step "
           "2D slice instead of the 3D table",
           R, "const vi partial = active & (xa + d > r->x_far);", "const vi partial = active & (xa + d < xa);",
           "*Standard*:*UniformMedium*:*RaymarchVsReference*:*ThreeD*:*3d*"),
    Mutant("standard_slice_off_by_one",
           "the 3D table's slice index scales by depth instead of depth - 1",
           R, "const vf slice = S->len / d * (float)(P->table_depth - 1);",
           "const vf slice = S->len / d * (float)(P->table_depth);",
           "*Standard*:*UniformMedium*:*RaymarchVsReference*:*ThreeD*:*3d*"),
    Mutant("standard_table_length_slices_wrong",
           "the standard table's slice k holds length d_max k / depth instead of / (depth - 1)",
           "preintegrate.cl", "const float d = depth > 1 ? d_max * (float)k / (float)(depth - 1) : d_max;",
           "const float d = depth > 1 ? d_max * (float)k / (float)(depth) : d_max;",
           "*Standard*:*UniformMedium*:*RaymarchVsReference*:*Preintegration*"),
    Mutant("table_rows_order_reversed",
           "the table rows composite cells front-to-back in the wrong order (up and down "
           "cells swapped): colour order wrong, opacity right",
           "preintegrate.cl", "composite_entry(&acc, up[b]);", "composite_entry(&acc, down[b]);",
           "*Preintegration*:*Orientation*:*RaymarchVsReference*"),
    Mutant("substep_colour_not_weighted",
           "a table sub-step's colour is not scaled by its opacity / optical depth",
           "preintegrate.cl", "const float ratio = dt > 1e-4f ? alpha / dt : 1.0f - 0.5f * dt;",
           "const float ratio = 1.0f;",
           "*Preintegration*:*RaymarchVsReference*"),
    # --- post-classification -----------------------------------------------
    Mutant("post_sample_at_segment_start",
           "post-classification samples each segment at its start instead of its midpoint",
           R, "const vf x = mad(0.5f, len, xa);", "const vf x = xa;",
           "*RaymarchVsReference*:*Post*:*post*"),
    Mutant("post_gradient_not_projected",
           "scale-invariant post-classification uses |grad s| instead of |grad s . u| "
           "(still scale-invariant)",
           R, "const vf along = fabs(v3_dot(g, r->dir)) * P->value_scale; /* |grad t . u| */",
           "const vf along = v3_length(g) * P->value_scale; /* |grad t . u| */",
           "*RaymarchVsReference*:*Post*:*post*:*Ramp*:*Silhouette*"),
    Mutant("post_length_dropped",
           "post-classification drops the segment length from the optical depth",
           R, "vf depth = CLR_INTEGRAL_SCALE_INVARIANT ? c.a * along * len : c.a * len;",
           "vf depth = CLR_INTEGRAL_SCALE_INVARIANT ? c.a * along : c.a;",
           "*RaymarchVsReference*:*Post*:*post*:*UniformMedium*"),
    Mutant("post_alpha_lane_mask_missed",
           "post-classification composites inactive lanes too (missed lane mask)",
           R, "const vf alpha = select((vf)(0.0f), 1.0f - exp(-depth), active);",
           "const vf alpha = 1.0f - exp(-depth);",
           "*Lanes*:*RaymarchVsReference*:*EmptySpace*:*Clip*"),
    Mutant("post_iso_exit_pass_dropped",
           "post-classification skips the isosurface pass from the last sample to the exit",
           R, "  if (in->iso_count == 0 || !CLR_ANY(open)) return;\n  Segment* S = &m->S;",
           "  if (1) return;\n  Segment* S = &m->S;",
           "*Iso*:*iso*:*Shading*:*Clip*"),
    # --- isosurfaces -------------------------------------------------------
    Mutant("iso_crossing_counted_at_both_ends",
           "an isosurface value equal to a sample counts in both segments (>= instead of >)",
           R, "const vi cross = active & (v > lo) & (v <= hi);",
           "const vi cross = active & (v >= lo) & (v <= hi);",
           "*Iso*:*iso*"),
    Mutant("iso_direction_inverted",
           "isosurfaces are walked in the wrong order along the ray (rising taken as falling)",
           R, "const vi rising = s_b > s_f;", "const vi rising = s_b < s_f;",
           "*Iso*:*iso*:*Order*"),
    Mutant("iso_position_from_back",
           "the crossing's fraction of the segment is measured from its back end",
           R, "const vf t = (v - s_f) * inv;", "const vf t = (s_b - v) * inv;",
           "*Iso*:*iso*:*Depth*:*Shading*"),
    # --- shape: silhouettes and shading ------------------------------------
    Mutant("silhouette_without_value_scale",
           "the span's silhouette factor misses the value normalisation (|grad s| in data "
           "units against |grad t . u| normalised)",
           R, "silhouette_factor(v3_length(g) * in->P->value_scale, fabs(S->s_b - S->s_f) / S->len);",
           "silhouette_factor(v3_length(g), fabs(S->s_b - S->s_f) / S->len);",
           "*Silhouette*:*silhouette*:*Figure5*:*Affine*"),
    Mutant("post_silhouette_without_value_scale",
           "post-classification's silhouette factor misses the value normalisation",
           R, "depth *= silhouette_factor(v3_length(g) * P->value_scale, along);",
           "depth *= silhouette_factor(v3_length(g), along);",
           "*Silhouette*:*silhouette*:*Affine*"),
    Mutant("exact_silhouette_as_approx",
           "the exact silhouette enhancement 1 - (1 - a)^g is replaced by min(1, a g)",
           "shade.clh", "CLR_SILHOUETTE == CLR_SILHOUETTE_EXACT ? -expm1(g * log1p(-*alpha)) : fmin(1.0f, *alpha * g);",
           "fmin(1.0f, *alpha * g);",
           "*Silhouette*:*silhouette*:*Figure5*"),
    Mutant("transmission_on_lit_side",
           "light is transmitted on the side facing the light instead of through the surface",
           "shade.clh", "const vi transmit = oriented & (side < 0.0f);",
           "const vi transmit = oriented & (side > 0.0f);",
           "*Shading*:*Figure6*:*Transmi*"),
    Mutant("ambient_dropped", "the ambient term is left out of shading",
           "shade.clh", "v3 out = v3_scale(assoc, P->ambient);", "v3 out = v3_scale(assoc, 0.0f);",
           "*Shading*:*Figure6*"),
    Mutant("reflection_vector_wrong",
           "the reflected light vector is l.n n - l instead of 2 (l.n) n - l",
           "shade.clh", "v3_mad(2.0f * ln, n, v3_scale(l, -1.0f))", "v3_mad(ln, n, v3_scale(l, -1.0f))",
           "*Shading*:*Figure6*"),
    # --- lookups and sampling ----------------------------------------------
    Mutant("tf_lookup_off_by_one",
           "the 1D transfer function is indexed over n entries instead of n - 1 intervals",
           "classify.clh", "const vf x = clamp(t, 0.0f, 1.0f) * (float)(n - 1);",
           "const vf x = clamp(t, 0.0f, 1.0f) * (float)(n - 2);",
           "*RaymarchVsReference*:*Post*:*post*:*Blend*"),
    Mutant("compositing_not_front_to_back",
           "compositing adds the new contribution without the transmittance (1 - a) so far",
           "classify.clh", "acc->rgb = v3_mad(w, assoc, acc->rgb);", "acc->rgb = v3_add(assoc, acc->rgb);",
           "*RaymarchVsReference*:*Preintegration*"),
    Mutant("trilinear_weight_swapped",
           "trilinear interpolation weights one axis the wrong way (1 - fy for fy)",
           "sampling.clh", "const vf b0 = mad(fy, a10 - a00, a00), b1 = mad(fy, a11 - a01, a01);",
           "const vf b0 = mad(1.0f - fy, a10 - a00, a00), b1 = mad(1.0f - fy, a11 - a01, a01);",
           "*RaymarchVsReference*:*VoxelTypes*:*Blend*"),
    Mutant("gradient_axis_swapped",
           "the trilinear gradient's y and z components are swapped",
           "sampling.clh", "*grad_idx = v3_make(mad(fz, d1 - d0, d0), mad(fz, e1 - e0, e0), b1 - b0);",
           "*grad_idx = v3_make(mad(fz, d1 - d0, d0), b1 - b0, mad(fz, e1 - e0, e0));",
           "*RaymarchVsReference*:*Shading*:*Blend*"),
    # --- empty-space skipping ----------------------------------------------
    Mutant("skip_no_resample",
           "after a jump over empty space the carried sample is not re-taken at the "
           "boundary where the march resumes",
           R, "    m->S.s_b = select(m->S.s_b, s, restart);\n", "",
           "*EmptySpace*:*Skipping*"),
    Mutant("skip_carried_sample_not_looked_back",
           "with post-classified isosurfaces, macro-cells are looked up at the segment "
           "boundary instead of where the carried sample was taken (the bug of session 4)",
           R, "             : 0.5f * d;", "             : 0.0f;",
           "*EmptySpace*:*Skipping*"),
    # --- blend modes and depth ---------------------------------------------
    Mutant("blend_stationary_points_ignored",
           "blend max and min take only the pieces' ends, not the cubic's stationary points",
           R, "const vi real = disc >= 0.0f;", "const vi real = disc < -1.0f;",
           "*Blend*"),
    Mutant("blend_average_wrong_length",
           "blend average divides by the box's chord, not the clipped ray length",
           R, "m->value = select(m->value, m->value / (r->x_far - r->x_near), open);",
           "m->value = select(m->value, m->value / (r->x_far), open);",
           "*Blend*"),
    Mutant("depth_at_contribution_end",
           "the depth output is the end of the contribution that crossed the threshold, not "
           "where inside it the threshold is reached",
           R, "const vf x = mix(x0, x1, select(clamp(t, 0.0f, 1.0f), (vf)(1.0f), isnan(t)));",
           "const vf x = x1;",
           "*Depth*:*Clip*"),
]


def run_suite(build: Path, suite: str, kernel_dir: Optional[Path], gtest_filter: str,
              timeout: float):
    """Runs one test binary; returns (status, first failed test or message)."""
    binary = build / "tests" / f"clrender_{suite}_tests"
    env = dict(os.environ)
    if kernel_dir is not None:
        env["CLRENDER_KERNEL_DIR"] = str(kernel_dir)
    cmd = [str(binary), "--gtest_brief=1"]
    if gtest_filter:
        cmd.append(f"--gtest_filter={gtest_filter}")
    try:
        p = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout", f"{suite}: over {timeout:.0f} s"
    out = p.stdout + p.stderr
    failed = [line.split("]", 1)[1].strip().split(" ")[0].rstrip(",")
              for line in out.splitlines() if line.startswith("[  FAILED  ]") and "listed below" not in line
              and " tests, " not in line and " test, " not in line]
    if "0 tests" in out and "Running 0 tests" in out:
        return "empty", f"{suite}: no test matches {gtest_filter}"
    if p.returncode == 0:
        return "pass", ""
    # A kernel that does not compile fails every test that builds it: that
    # is the mutant's fault, not a test's catch.
    if "CL_BUILD_PROGRAM_FAILURE" in out:
        line = next((l for l in out.splitlines() if "error:" in l), "build error")
        return "build", line.strip()[:200]
    if failed:
        return "fail", f"{suite}.{failed[0]}"
    tail = out.strip().splitlines()[-1][:200] if out.strip() else f"exit {p.returncode}"
    return "fail", f"{suite}: {tail}"


def apply(mutant: Mutant, dest: Path) -> bool:
    path = dest / mutant.file
    text = path.read_text()
    if text.count(mutant.anchor) != 1:
        return False
    path.write_text(text.replace(mutant.anchor, mutant.replacement))
    return True


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", default=str(ROOT / "build"), help="build folder (default build/)")
    ap.add_argument("--full", action="store_true",
                    help="run every mutant against the whole kernel and render suites")
    ap.add_argument("--only", default="", help="comma-separated mutant names")
    ap.add_argument("--list", action="store_true", help="list the mutants")
    ap.add_argument("--json", default="", help="write the results here")
    ap.add_argument("--timeout", type=float, default=900.0, help="per suite run, seconds")
    args = ap.parse_args()

    mutants = M
    if args.only:
        wanted = set(args.only.split(","))
        unknown = wanted - {m.name for m in M}
        if unknown:
            print(f"mutate: unknown mutant(s) {', '.join(sorted(unknown))}", file=sys.stderr)
            return 2
        mutants = [m for m in M if m.name in wanted]
    if args.list:
        for m in mutants:
            print(f"{m.name}\n    {m.breaks}\n    {m.file}; tests {m.tests}")
        print(f"{len(mutants)} mutants")
        return 0

    build = Path(args.build)
    for suite in ("kernel", "render"):
        if not (build / "tests" / f"clrender_{suite}_tests").exists():
            print(f"mutate: {build}/tests/clrender_{suite}_tests missing; build first", file=sys.stderr)
            return 2

    def filter_for(m: Mutant) -> str:
        return "" if args.full else m.tests

    # The unmutated kernels must pass what the mutants are judged by.
    union = "" if args.full else ":".join(sorted({p for m in mutants for p in m.tests.split(":")}))
    start = time.time()
    for suite in ("kernel", "render"):
        status, why = run_suite(build, suite, ROOT / "kernels", union, args.timeout)
        if status not in ("pass", "empty"):
            print(f"mutate: the unmutated kernels fail ({why}); fix that first", file=sys.stderr)
            return 2
    print(f"mutate: baseline passes ({time.time() - start:.0f} s)")

    results = []
    scratch = Path(tempfile.mkdtemp(prefix="clrender_mutants_"))
    try:
        for m in mutants:
            dest = scratch / m.name
            shutil.copytree(ROOT / "kernels", dest)
            t0 = time.time()
            if not apply(m, dest):
                verdict, by = "STALE", "anchor not found exactly once in kernels/" + m.file
            else:
                verdict, by = "SURVIVED", ""
                for suite in m.suites:
                    status, why = run_suite(build, suite, dest, filter_for(m), args.timeout)
                    if status == "fail" or status == "timeout":
                        verdict, by = "KILLED", why
                        break
                    if status == "build":
                        verdict, by = "BROKEN", why
                        break
            seconds = time.time() - t0
            results.append({"mutant": m.name, "breaks": m.breaks, "verdict": verdict, "by": by,
                            "seconds": round(seconds, 1)})
            print(f"{verdict:9s} {m.name:40s} {by}  ({seconds:.0f} s)", flush=True)
            shutil.rmtree(dest)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)

    counts = {v: sum(r["verdict"] == v for r in results) for v in ("KILLED", "SURVIVED", "STALE", "BROKEN")}
    print(f"mutate: {len(results)} mutants: " + ", ".join(f"{n} {v.lower()}" for v, n in counts.items())
          + f" ({'full' if args.full else 'fast'} mode, {time.time() - start:.0f} s)")
    if args.json:
        Path(args.json).write_text(json.dumps({"mode": "full" if args.full else "fast",
                                               "results": results}, indent=2) + "\n")
    return 0 if counts["KILLED"] == len(results) else 1


if __name__ == "__main__":
    sys.exit(main())
