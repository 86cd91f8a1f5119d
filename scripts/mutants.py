"""The mutant table of scripts/mutation.py: hand-picked plausible bugs in the core modules.

Each entry names the file, the exact original snippet (it must occur exactly once), the
replacement, the quick tests that should catch it and, for the collision scan, the slow oracles
run when the quick tests pass. Keep the snippets in step with the code: a snippet that no longer
matches is reported as "stale", never as killed (tests/test_mutation_script.py checks them all).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass


@dataclass(frozen=True)
class Mutant:
    """One hand-made bug: replace `original` (must occur exactly once) by `replacement`.

    Attributes:
        id: short unique name.
        file: path relative to the tree root.
        original, replacement: exact source snippets.
        tests: pytest paths (files or node ids, relative to the tree) that should catch it,
            run with the marker expression of the run (default ``not slow``).
        why: the plausible bug it stands for.
        slow: node ids of `slow` oracles run (without a marker filter) if `tests` pass.
    """

    id: str
    file: str
    original: str
    replacement: str
    tests: tuple[str, ...]
    why: str
    slow: tuple[str, ...] = ()


_IK = "planner/robot/ik.py"
_IKS = "planner/robot/ik_scalar.py"
_LIM = "planner/robot/limits.py"
_SIN = "planner/core/sinusoid.py"
_INT = "planner/core/intervals.py"
_PIECES = "planner/core/interval_pieces.py"
_QUERIES = "planner/core/interval_queries.py"
_SCAN = "planner/sets/collision/scan/__init__.py"
_EVAL = "planner/sets/collision/scan/evaluate.py"
_MOTION = "planner/sets/collision/scan/motion.py"
_VER = "planner/planning/timing/verify.py"
_SCENE = "planner/app/scene/sections.py"
_OBST = "planner/app/scene/obstacles.py"
_CONT = "planner/planning/strategies/feasible/continuation.py"
_FCONT = "planner/planning/strategies/feasible/plan.py"
T_CONT = ("tests/planning/strategies/test_continuation.py",)

T_IK = (
    "tests/robot/test_ik.py",
    "tests/robot/test_ik_mutants.py",
    "tests/robot/test_singular_paths.py",
    "tests/robot/test_kernels.py",  # the product runs the kernels; ik.py is their reference
)
T_IK_ALL = (*T_IK, "tests/robot/test_limits.py", "tests/robot/test_model.py")
T_LIM = (
    "tests/robot/test_limits.py",
    "tests/robot/test_exact_limits.py",
    "tests/robot/test_asymmetric_limits.py",
    "tests/robot/test_singular_paths.py",
    "tests/robot/test_kernels.py",
)
T_INT = ("tests/core/test_intervals.py", "tests/core/test_sinusoid_mutants.py")
T_SCAN = (
    "tests/sets/collision/test_scan.py",
    "tests/sets/collision/test_model.py",
    "tests/sets/collision/test_scan_mutants.py",
)
#: The certified-set oracles (certify_scan against brute-force coal), slow: ~1-2 min in all.
S_SCAN = (
    "tests/sets/collision/test_scan.py::test_scan_matches_brute_force_small",
    "tests/sets/collision/test_scan.py::test_scene_boundaries_against_brute_force[tabletop]",
    "tests/sets/collision/test_scan.py::test_scene_against_brute_force[default]",
)
T_VER = ("tests/planning/timing/test_verify.py", "tests/planning/timing/test_verify_mutants.py")
T_SCENE = ("tests/app/test_scene.py", "tests/app/test_hostile.py")


def _m(
    id_: str,
    file: str,
    original: str,
    replacement: str,
    tests: Sequence[str],
    why: str,
    slow: Sequence[str] = (),
) -> Mutant:
    return Mutant(id_, file, original, replacement, tuple(tests), why, tuple(slow))


MUTANTS: tuple[Mutant, ...] = (
    # ---- IK, numpy (batched) path
    _m(
        "ik-reach-strict",
        _IK,
        "reachable = excess <= REACH_TOL",
        "reachable = excess <= 0.0",
        T_IK,
        "no rounding slack on the reach shell: stretched poses become unreachable",
    ),
    _m(
        "ik-align-never",
        _IK,
        "aligned = sb < ALIGN_TOL",
        "aligned = sb < 0.0",
        T_IK,
        "exact alignment q2 = 0 not detected: no even split of q1 + q3",
    ),
    _m(
        "ik-euler-sign",
        _IK,
        "b = sign * np.arctan2(sb, r22)",
        "b = np.arctan2(sb, r22)",
        T_IK,
        "configuration sign dropped from q2 / q6",
    ),
    _m(
        "ik-euler-branch",
        _IK,
        "c = wrap_angle(np.where(r22 >= 0, summ - a, a - diff))",
        "c = wrap_angle(np.where(r22 > 0, summ - a, a - diff))",
        T_IK,
        "<= vs <: the cos b = 0 case takes the other formula",
    ),
    _m(
        "ik-elbow-sign",
        _IK,
        "q4 = elbow * 2.0 * np.arctan2",
        "q4 = 2.0 * np.arctan2",
        T_IK,
        "elbow sign dropped from q4 in the batch path",
    ),
    _m(
        "ik-axis-degenerate",
        _IK,
        "degenerate = n < 1e-12",
        "degenerate = n < 0.0",
        T_IK,
        "wrist centre exactly on the base axis: division by zero, no fallback plane",
    ),
    _m(
        "ik-stretched-fallback",
        _IK,
        "return _frame_from_x(x, np.array([0.0, float(elbow), 0.0]))",
        "return _frame_from_x(x, np.array([0.0, 1.0, 0.0]))",
        T_IK,
        "stretched elbow: both elbow branches share one reference plane (batch path only)",
    ),
    _m(
        "ik-armangle-elbow",
        _IK,
        "gc[..., 1] = np.where(q[..., 3] < 0, -1, 1)",
        "gc[..., 1] = np.where(q[..., 3] <= 0, -1, 1)",
        T_IK,
        "< vs <=: a stretched elbow reads as elbow -1 in arm_angle",
    ),
    _m(
        "ik-ortho-tol-x5",
        _IK,
        "ORTHO_TOL = 1e-3",
        "ORTHO_TOL = 5e-3",
        T_IK,
        "tolerance x5: rotations 5x further from orthonormal are silently projected",
    ),
    # ---- IK, plain-float path
    _m(
        "iks-reach-strict",
        _IKS,
        "if excess > REACH_TOL:",
        "if excess > 0.0:",
        T_IK_ALL,
        "no rounding slack on the reach shell (scalar path)",
    ),
    _m(
        "iks-stretched-fallback",
        _IKS,
        "sy = float(elbow) if abs(ox[0]) < 1e-12",
        "sy = 1.0 if abs(ox[0]) < 1e-12",
        T_IK_ALL,
        "stretched elbow: both branches share one plane (scalar path only)",
    ),
    _m(
        "iks-axis-fallback",
        _IKS,
        "if h >= 1e-12 else [0.0, 1.0, 0.0]",
        "if h >= 1e-12 else [0.0, -1.0, 0.0]",
        T_IK_ALL,
        "wrist on the base axis: the scalar path's reference plane differs from eq. 6's",
    ),
    _m(
        "iks-align-never",
        _IKS,
        "if sb < ALIGN_TOL:",
        "if sb < 0.0:",
        T_IK_ALL,
        "exact alignment not detected (scalar path)",
    ),
    # ---- joint-limit sets
    _m(
        "limits-reversed-arc",
        _LIM,
        "else arc(o - hi - e, o - lo + e)",
        "else arc(lo + o - e, hi + o + e)",
        T_LIM,
        "a reversed axis maps its limits as if it were not reversed",
    ),
    _m(
        "limits-no-slack",
        _LIM,
        "            e = LIMIT_SLACK\n            out.append(arc(",
        "            e = 0.0\n            out.append(arc(",
        T_LIM,
        "joints exactly on a limit lost to rounding",
    ),
    _m(
        "limits-q4-symmetric",
        _LIM,
        "ok = limits.lower[3] - LIMIT_SLACK <= q4 <= limits.upper[3] + LIMIT_SLACK",
        "ok = abs(q4) <= limits.upper[3] + LIMIT_SLACK",
        T_LIM,
        "q4 limits assumed symmetric",
    ),
    _m(
        "limits-q4-sign",
        _LIM,
        "q4 = wrap_angle(float(limits.sign[3] * (terms.q4 - limits.offset[3])))",
        "q4 = wrap_angle(float(terms.q4 - limits.offset[3]))",
        T_LIM,
        "q4 mapped to the URDF without the axis sign (Drake's reversed joint 4)",
    ),
    _m(
        "limits-cosine-half",
        _LIM,
        "for lo, hi in (lim & _HALF[sign]).intervals:",
        "for lo, hi in lim.intervals:",
        T_LIM,
        "cosine-type joints ignore the half circle of their configuration sign",
    ),
    _m(
        "limits-wide-arc",
        _LIM,
        "piece = (left & right) if width <= math.pi else (left | right)",
        "piece = left & right",
        T_LIM,
        "limit arcs wider than pi treated as cones narrower than pi",
    ),
    _m(
        "limits-q3-sign",
        _LIM,
        "coef(which, 2, 0, -sign)",
        "coef(which, 2, 0, sign)",
        T_LIM,
        "q3 / q7 = atan2(r32, -r31) with the minus sign lost",
    ),
    _m(
        "limits-wrist-sign",
        _LIM,
        "sign = gc.arm if j < 3 else gc.wrist",
        "sign = gc.arm",
        T_LIM,
        "wrist joints use the arm's configuration sign",
    ),
    # ---- sinusoid inequalities
    _m(
        "sin-acos",
        _SIN,
        "w = math.atan2(math.sqrt((1.0 - k) * (1.0 + k)), k)",
        "w = math.acos(k)",
        T_INT,
        "acos instead of the half-angle form: precision near tangency",
    ),
    _m(
        "sin-touch-dropped",
        _SIN,
        "        return canonical_pieces([(phi, phi)], TOL)\n    k = -c / r",
        "        return ()\n    k = -c / r",
        T_INT,
        "a touching maximum is not a point of the set",
    ),
    _m(
        "sin-between-sign",
        _SIN,
        "p = _sinusoid_pieces(r, math.atan2(-a, -b), hi - c, tol, atol)",
        "p = _sinusoid_pieces(r, math.atan2(-a, -b), c - hi, tol, atol)",
        T_INT,
        "upper bound of sinusoid_between with the wrong sign",
    ),
    _m(
        "sin-const-check",
        _SIN,
        "if r <= atol or r <= tol * abs(c):",
        "if r <= atol:",
        T_INT,
        "the relative-amplitude constant check dropped",
    ),
    # ---- interval sets
    _m(
        "int-canon-touch",
        _PIECES,
        "if lo <= chi + tol:",
        "if lo < chi:",
        T_INT,
        "touching pieces are not merged",
    ),
    _m(
        "int-intersection-point",
        _INT,
        "            if lo <= hi:\n                out.append((lo, hi))",
        "            if lo < hi:\n                out.append((lo, hi))",
        T_INT,
        "intersection drops single touching points",
    ),
    _m(
        "int-complement-seam",
        _INT,
        "        if prev < PI:\n            gaps.append((prev, PI))",
        "        if prev <= PI:\n            gaps.append((prev, PI))",
        T_INT,
        "< vs <=: complement adds the seam point of a set ending at pi",
    ),
    _m(
        "int-difference-closure",
        _INT,
        "if lo < hi or (lo == hi and (alo > glo or glo_in) and (ahi < ghi or ghi_in)):",
        "if lo < hi:",
        T_INT,
        "difference loses shared boundary points",
    ),
    _m(
        "int-nearly-full",
        _PIECES,
        "    if length >= TWO_PI - tol:\n        return None",
        "    if length > TWO_PI:\n        return None",
        T_INT,
        "an arc within tol of the whole circle is not the whole circle",
    ),
    _m(
        "int-contains-open",
        _QUERIES,
        "                if lo <= x <= hi:",
        "                if lo <= x < hi:",
        T_INT,
        "scalar membership excludes the upper end",
    ),
    # ---- certified collision scan
    _m(
        "scan-radius-x2",
        _SCAN,
        "a, b = max(lo, grid[t] - r), min(hi, grid[t] + r)",
        "a, b = max(lo, grid[t] - 2 * r), min(hi, grid[t] + 2 * r)",
        T_SCAN,
        "certified radius doubled on the first grid",
        S_SCAN,
    ),
    _m(
        "scan-tol-x5",
        _SCAN,
        "todo = [g for g in gaps if g[1] - g[0] > tol]",
        "todo = [g for g in gaps if g[1] - g[0] > 5 * tol]",
        T_SCAN,
        "boundary tolerance 5x looser than documented",
        S_SCAN,
    ),
    _m(
        "scan-window-free",
        _SCAN,
        "if ls == FREE and rs == FREE]",
        "if ls == FREE or rs == FREE]",
        T_SCAN,
        "windows next to one free side reported free",
        S_SCAN,
    ),
    _m(
        "scan-bound-no-margin",
        _EVAL,
        "e_lb = lb[col[i]] - rq",
        "e_lb = lb[col[i]]",
        T_SCAN,
        "bounding-volume shortcut ignores the margin",
        S_SCAN,
    ),
    _m(
        "scan-penetration-not-margin",
        _EVAL,
        "            e = d - rq\n",
        "            e = d\n",
        T_SCAN,
        "coal distances checked for penetration, not the margin",
        S_SCAN,
    ),
    _m(
        "scan-speed-half",
        _MOTION,
        "per_form = rates.reshape(M * H, -1) @ weights.T",
        "per_form = rates.reshape(M * H, -1) @ (0.5 * weights).T",
        (*T_SCAN, "tests/sets/collision/test_motion.py"),
        "pair speed bounds half the true rate (too low: the certified steps overshoot)",
        S_SCAN,
    ),
    _m(
        "scan-const-penetration",
        _SCAN,
        "if d < req_clear[i]]",
        "if d < 0.0]",
        T_SCAN,
        "pairs that do not move with Ψ checked for penetration only",
        S_SCAN,
    ),
    # ---- final trajectory verification
    _m(
        "verify-no-lower",
        _VER,
        "bad = (q < lo) | (q > hi)",
        "bad = q > hi",
        T_VER,
        "lower position limits not checked",
    ),
    _m(
        "verify-no-abs",
        _VER,
        "over = np.abs(x) > np.asarray(limit)",
        "over = x > np.asarray(limit)",
        T_VER,
        "negative velocities / accelerations not checked",
    ),
    _m(
        "verify-no-rotation",
        _VER,
        "off = (pe > PATH_TOL_M) | (re > PATH_TOL_RAD)",
        "off = pe > PATH_TOL_M",
        T_VER,
        "tool rotation off the path not checked",
    ),
    _m(
        "verify-no-self",
        _VER,
        "low = (c.obstacle_distance < collision.margin - 1e-6) | (\n"
        "        c.self_distance < collision.self_margin - 1e-6\n    )",
        "low = c.obstacle_distance < collision.margin - 1e-6",
        T_VER,
        "self-collision clearance not checked",
    ),
    _m(
        "verify-path-tol-x5",
        _VER,
        "PATH_TOL_M, PATH_TOL_RAD, LIMIT_TOL_REL = 1e-4, 1e-3, 1e-6",
        "PATH_TOL_M, PATH_TOL_RAD, LIMIT_TOL_REL = 5e-4, 1e-3, 1e-6",
        T_VER,
        "path tolerance 5x looser",
    ),
    # ---- scene validation
    _m(
        "scene-velocity-scale",
        _SCENE,
        '"limits.velocity_scale", ge=MIN_VELOCITY_SCALE, le=1.0',
        '"limits.velocity_scale", ge=MIN_VELOCITY_SCALE, le=2.0',
        T_SCENE,
        "velocity_scale above 1 accepted",
    ),
    _m(
        "scene-seed-range",
        _SCENE,
        '"planner.seed", ge=0, le=2**32 - 1',
        '"planner.seed", ge=0, le=2**32',
        T_SCENE,
        "off by one: seed 2**32 accepted (numpy takes it, OMPL's 32-bit seed wraps)",
    ),
    _m(
        "scene-time-limit-zero",
        _SCENE,
        '"planner.time_limit", gt=0.0',
        '"planner.time_limit", ge=0.0',
        T_SCENE,
        "time_limit 0 accepted",
    ),
    _m(
        "scene-self-pair",
        _SCENE,
        "            if a == b:\n",
        "            if False:\n",
        T_SCENE,
        "a link paired with itself accepted",
    ),
    # ---- the feasible objective's continuation
    _m(
        "cont-start-moved",
        _CONT,
        "            if start_fixed:\n                sm[0] = psi[0]\n",
        "            if False:\n                sm[0] = psi[0]\n",
        T_CONT,
        "the smoothing moves a given start arm angle",
    ),
    _m(
        "cont-no-buffer",
        _CONT,
        "self.need = None if collision is None else collision.margin + float(buffer)",
        "self.need = None if collision is None else collision.margin",
        T_CONT,
        "the stepping's collision checks drop the clearance buffer",
    ),
    _m(
        "cont-long-move-unchecked",
        _CONT,
        "short = np.abs(offs[order]) <= SUB",
        "short = np.abs(offs[order]) <= 4 * SUB",
        T_CONT,
        "moves longer than psi_resolution checked at their end state only",
    ),
    _m(
        "cont-limit-outside",
        _CONT,
        "ok = (d >= 0.0) & (sc >= self.threshold)  # NaN rows: False",
        "ok = (d >= -0.05) & (sc >= self.threshold - 0.5)  # NaN rows: False",
        T_CONT,
        "candidates beyond a joint limit accepted",
    ),
    _m(
        "cont-knots-loose",
        _FCONT,
        "on_path = float(np.max(pe)) <= KNOT_TOL_M and float(np.max(re)) <= KNOT_TOL_RAD",
        "on_path = True",
        T_CONT,
        "the timing gets the sparse knots even when their spline leaves the path",
    ),
    _m(
        "cont-dense-unchecked",
        _FCONT,
        "return (s_dense, q_dense) if free(q_dense) else None",
        "return (s_dense, q_dense)",
        T_CONT,
        "a dense joint path that collides is timed",
    ),
    _m(
        "scene-negative-margin",
        _SCENE,
        '"robot.margin", ge=0.0',
        '"robot.margin", ge=-1.0',
        T_SCENE,
        "negative margin accepted",
    ),
    _m(
        "scene-box-zero",
        _OBST,
        'as_vector(data["size"], join_field(f, "size"), 3, ge=small',
        'as_vector(data["size"], join_field(f, "size"), 3, ge=0.0',
        T_SCENE,
        "a box of zero size accepted",
    ),
    _m(
        "scene-mesh-mirror",
        _OBST,
        'sv = as_vector(raw, join_field(f, "scale"), 3, gt=0.0, le=big)',
        'sv = as_vector(raw, join_field(f, "scale"), 3, gt=-big, le=big)',
        T_SCENE,
        "a negative (mirroring) mesh scale accepted",
    ),
)
