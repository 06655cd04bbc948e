"""Verification of a plan's contents before anything flies or is exported from it.

A plan file is this tool's own output, so any value other than the planner's is damage (an edit, a
cut, another program's rewrite). The checks run in this order, each naming the first sample (row
index and time) and column it finds wrong, all vectorised:

0. the file's `vehicle` mapping is its shot's vehicle, whose limits are checked;
1. shape: the columns of Trajectory.to_samples, of one length, of numbers (no null, text or bool);
2. time grid: t[i] = i dt on the stages that the shot's duration and timing.dt give;
3. magnitude: every value finite; positions within POSITION_BOUND_M of the origin, angles within
   ANGLE_BOUND_DEG, speeds, accelerations, forces and rates within RANGE_FACTOR times the vehicle's
   limits (so that nothing below overflows, and a wild value is named as such);
4. dynamics: every row follows from the one before through the model's exact ZOH step
   (model.discretise) with that row's inputs, within DYNAMICS_TOLERANCE (SI units and radians; the
   file's 9 decimals leave about 1e-9);
5. derived columns: the last row's inputs repeat the row before (to_samples pads them); a = F / m + g,
   heading = body heading + gimbal yaw, pitch = gimbal pitch, within DYNAMICS_TOLERANCE;
6. limits: every constraint row of the shot's QP (vehicle speeds, forces, torque, rates and gimbal
   ranges; altitude band, fence, max distance; rest and holds) within planner.BOUND_TOLERANCE of its
   range, as the planner checks its own solutions;
7. the summary: warnings a list of text, the figures consumers show recomputed from the samples
   (the clearance from the keep-out objects, and which one, too);
8. re-planning the embedded shot gives the same samples within REPLAN_TOLERANCE_M / _DEG, or samples
   that cost no more than the re-plan by the shot's own objective (solver tolerances), when this
   version of the planner made it and the solve is short (at most REPLAN_MAX_STAGES stages, about a
   second); otherwise a note says why it was not re-planned, and checks 4 to 6 stand alone.
"""

from __future__ import annotations

import math

import numpy as np

from wyfiwyg_cli.base.errors import InfeasibleError, InputError
from wyfiwyg_cli.optimiser import model

POSITION_BOUND_M = 200_000.0  # beyond any vehicle's endurance, and where a flat ENU frame still holds
ANGLE_BOUND_DEG = 360_000.0  # a thousand turns of an unwrapped heading
RANGE_FACTOR = 10.0  # speeds, accelerations, forces and rates: times the vehicle's limit, plus 1 SI unit
DYNAMICS_TOLERANCE = 1e-6  # m, m/s, m/s^2, N, N m, rad, rad/s
REPLAN_MAX_STAGES = 2000  # the 1800-stage valley shot re-plans in 0.4 to 0.9 s on two idle cores
REPLAN_TOLERANCE_M = 0.01
REPLAN_TOLERANCE_DEG = 0.1
OBJECTIVE_TOLERANCE = 1e-4  # relative: samples that cost no more than the re-plan are a plan of the shot
SUMMARY_TOLERANCE = 1e-6  # relative, and absolute in the figure's unit
ROUNDING = 0.5e-9  # the file's 9 decimals: how far each sample may be from the planner's value

# Columns of a version 1 plan (Trajectory.to_samples) and their units in the file.
UNITS = {
    "t": "s", "east": "m", "north": "m", "up": "m", "v_east": "m/s", "v_north": "m/s", "v_up": "m/s",
    "a_east": "m/s^2", "a_north": "m/s^2", "a_up": "m/s^2", "heading": "deg", "pitch": "deg",
    "body_heading": "deg", "body_yaw_rate": "deg/s", "gimbal_yaw": "deg", "gimbal_pitch": "deg",
    "force_east": "N", "force_north": "N", "force_up": "N", "yaw_torque": "N m",
    "gimbal_yaw_rate": "deg/s", "gimbal_pitch_rate": "deg/s",
}
# The model's state and input vectors, as columns.
STATE_COLUMNS = ("east", "north", "up", "body_heading", "v_east", "v_north", "v_up", "body_yaw_rate",
                 "gimbal_yaw", "gimbal_pitch")
INPUT_COLUMNS = ("force_east", "force_north", "force_up", "yaw_torque", "gimbal_yaw_rate", "gimbal_pitch_rate")
# The column that is the rate of a position-level state (what a message about a jump quotes).
_RATE = {"east": "v_east", "north": "v_north", "up": "v_up", "body_heading": "body_yaw_rate"}


class PlanDamage(InputError):
    """A plan's contents fail verification (exit 2). `out_of_range` marks values that are not finite
    or beyond the magnitude bounds: when a plan being written fails so, its shot is the cause."""

    def __init__(self, message: str, out_of_range: bool = False):
        super().__init__(message)
        self.out_of_range = out_of_range


def _is_deg(col: str) -> bool:
    return UNITS[col].startswith("deg")


def _to_si(col: str, values):
    return np.radians(values) if _is_deg(col) else values


def _to_file(col: str, value: float) -> float:
    return math.degrees(value) if _is_deg(col) else value


class _Samples:
    """The columns as float arrays (file units) with the row times for messages."""

    def __init__(self, cols: dict[str, np.ndarray]):
        self.cols = cols
        self.t = None  # set once the times are known to be valid

    def where(self, col: str, i: int) -> str:
        at = f" at t = {self.t[i]:.2f} s" if self.t is not None else ""
        return f"samples.{col}[{i}]{at}"

    def value(self, col: str, i: int) -> str:
        return f"{self.cols[col][i]:.6g} {UNITS[col]}"


def check_vehicle_block(block, vehicle) -> None:
    """Check 0: the plan's `vehicle` mapping is its shot's vehicle (whose limits are the ones checked)."""
    if not isinstance(block, dict) or not isinstance(block.get("name", ""), str):
        raise PlanDamage(f"vehicle: expected a mapping with a name, found {block!r:.60}")
    import dataclasses

    defaults = {f.name: f.default for f in dataclasses.fields(vehicle)}
    for key, value in vehicle.to_file_dict().items():
        if key not in block and value == defaults.get(key):  # a key newer than the plan, at its default
            continue
        found = block.get(key)
        try:
            same = np.allclose(np.asarray(found, dtype=float), value, rtol=1e-9, atol=0)
        except (TypeError, ValueError, OverflowError):
            same = False
        if not same or isinstance(found, bool) or np.shape(found) != np.shape(value):
            raise PlanDamage(f"vehicle.{key}: {found!r:.60}, but the plan's shot has {value!r}")


def read_columns(samples) -> _Samples:
    """Check 1: a mapping of the known columns, lists of one length >= 2, of numbers only."""
    if not isinstance(samples, dict):
        raise PlanDamage(f"samples: expected a mapping of columns, found {type(samples).__name__}")
    missing = [c for c in UNITS if c not in samples]
    unknown = [str(c) for c in samples if c not in UNITS]
    if missing or unknown:
        raise PlanDamage("samples: " + "; ".join(
            ([f"lacks the column{'s' * (len(missing) > 1)} {', '.join(missing)}"] if missing else [])
            + ([f"{', '.join(unknown)}: not a column of a version 1 plan"] if unknown else [])))
    for col in UNITS:
        if not isinstance(samples[col], list):
            raise PlanDamage(f"samples.{col}: expected a list of numbers, found {type(samples[col]).__name__}")
    n = len(samples["t"])
    if n < 2:
        raise PlanDamage(f"samples.t: expected at least 2 rows, found {n}")
    for col in UNITS:
        if len(samples[col]) != n:
            raise PlanDamage(f"samples.{col}: {len(samples[col])} rows, but samples.t has {n}")
    cols = {}
    for col in UNITS:
        values = samples[col]
        if not set(map(type, values)) <= {int, float}:
            i, bad = next((i, v) for i, v in enumerate(values) if type(v) not in (int, float))
            found = "null" if bad is None else repr(bad)
            raise PlanDamage(f"samples.{col}[{i}]: expected a number, found {found}")
        try:
            cols[col] = np.asarray(values, dtype=float)
        except OverflowError:  # an integer of hundreds of digits
            i = next(i for i, v in enumerate(values) if not _is_number(v))
            raise PlanDamage(f"samples.{col}[{i}]: an integer of {len(str(values[i]))} digits is out of range",
                             out_of_range=True) from None
    return _Samples(cols)


def _first(bad: np.ndarray) -> int | None:
    hits = np.flatnonzero(bad)
    return int(hits[0]) if len(hits) else None


def check_time_grid(s: _Samples, stages: int, dt: float, shot) -> None:
    """Check 2 (before the magnitudes, so that their messages can say when)."""
    t = s.cols["t"]
    i = _first(~np.isfinite(t))
    if i is not None:
        raise PlanDamage(f"samples.t[{i}]: {t[i]} is not a finite number", out_of_range=True)
    rows = len(t)
    if rows != stages + 1:
        raise PlanDamage(f"samples: {rows} rows, but the shot's {shot.duration:g} s at timing.dt "
                         f"{shot.timing.dt:g} s make {stages} stages, {stages + 1} rows")
    expected = np.arange(rows) * dt
    i = _first(~(np.abs(t - expected) <= DYNAMICS_TOLERANCE))
    if i is not None:
        raise PlanDamage(f"samples.t[{i}]: {t[i]:.9g} s, expected {i} x {dt:g} = {expected[i]:.9g} s")
    s.t = t


def check_magnitudes(s: _Samples, vehicle) -> None:
    """Check 3 (after the time grid, so that the messages can say when)."""
    for col in UNITS:
        i = _first(~np.isfinite(s.cols[col]))
        if i is not None:
            raise PlanDamage(f"{s.where(col, i)}: {s.cols[col][i]} is not a finite number", out_of_range=True)
    v = vehicle
    speed = max(v.max_horizontal_speed, v.max_ascent_speed, v.max_descent_speed)
    force = max(v.max_horizontal_force, v.max_thrust)
    bounds = {  # SI, and what the bound is, for the message
        "position": (POSITION_BOUND_M, f"within {POSITION_BOUND_M / 1000:g} km of the origin"),
        "velocity": (RANGE_FACTOR * speed + 1, f"{RANGE_FACTOR:g} x the vehicle's speed limit"),
        "acceleration": (RANGE_FACTOR * (force / v.mass + model.G) + 1, f"{RANGE_FACTOR:g} x what its force allows"),
        "force": (RANGE_FACTOR * force + 1, f"{RANGE_FACTOR:g} x its force limit"),
        "yaw_torque": (RANGE_FACTOR * v.max_yaw_torque + 1, f"{RANGE_FACTOR:g} x its yaw torque limit"),
        "body_yaw_rate": (RANGE_FACTOR * v.max_yaw_rate + 1, f"{RANGE_FACTOR:g} x its yaw rate limit"),
        "gimbal_rate": (RANGE_FACTOR * max(v.gimbal_yaw_rate, v.gimbal_pitch_rate) + 1,
                        f"{RANGE_FACTOR:g} x its gimbal rate limits"),
        "angle": (math.radians(ANGLE_BOUND_DEG), f"within {ANGLE_BOUND_DEG:g} deg"),
    }
    kind = {"east": "position", "north": "position", "up": "position", "v_east": "velocity",
            "v_north": "velocity", "v_up": "velocity", "a_east": "acceleration", "a_north": "acceleration",
            "a_up": "acceleration", "force_east": "force", "force_north": "force", "force_up": "force",
            "yaw_torque": "yaw_torque", "body_yaw_rate": "body_yaw_rate", "gimbal_yaw_rate": "gimbal_rate",
            "gimbal_pitch_rate": "gimbal_rate", "heading": "angle", "pitch": "angle", "body_heading": "angle",
            "gimbal_yaw": "angle", "gimbal_pitch": "angle"}
    for col, k in kind.items():
        bound, what = bounds[k]
        i = _first(np.abs(_to_si(col, s.cols[col])) > bound)
        if i is not None:
            raise PlanDamage(f"{s.where(col, i)}: {s.value(col, i)} is out of range (a plan holds values "
                             f"{what}, ±{_to_file(col, bound):.6g} {UNITS[col]})", out_of_range=True)


def _states(s: _Samples) -> tuple[np.ndarray, np.ndarray]:
    x = np.column_stack([_to_si(c, s.cols[c]) for c in STATE_COLUMNS])
    u = np.column_stack([_to_si(c, s.cols[c]) for c in INPUT_COLUMNS])
    return x, u


def check_dynamics(s: _Samples, dt: float, vehicle) -> None:
    """Check 4: the residual r[i] = x[i+1] - (A x[i] + B u[i] + c) of every step. At the first step
    that is off, the value blamed is the single one whose correction best explains the residuals: a
    state of the row after (which also moves the step after it), an input of the stage, or a state of
    row 0 (which has no step before it)."""
    a, b, c = model.discretise(dt, vehicle.mass, vehicle.yaw_inertia)
    x, u = _states(s)
    r = x[1:] - x[:-1] @ a.T - u[:-1] @ b.T - c
    bad = ~(np.abs(r) <= DYNAMICS_TOLERANCE)
    if not bad.any():
        return
    steps = len(r)
    i = int(np.flatnonzero(bad.any(axis=1))[0])
    after = r[i + 1] if i + 1 < steps else np.zeros(model.NX)
    # (column, row, its value, the residuals' change per unit of correction)
    last = i + 1 == steps  # the row after has no step after it
    candidates = [(STATE_COLUMNS[k], i + 1, x[i + 1, k],
                   np.concatenate([np.eye(model.NX)[k], np.zeros(model.NX) if last else -a[:, k]]))
                  for k in range(model.NX)]
    candidates += [(INPUT_COLUMNS[k], i, u[i, k], np.concatenate([-b[:, k], np.zeros(model.NX)]))
                   for k in range(model.NU) if np.any(b[:, k])]
    if i == 0:
        candidates += [(STATE_COLUMNS[k], 0, x[0, k], np.concatenate([-a[:, k], np.zeros(model.NX)]))
                       for k in range(model.NX)]
    both = np.concatenate([r[i], after])

    def leftover(cand):
        d = cand[3]
        fix = -(d @ both) / (d @ d)
        return float(np.linalg.norm(both + d * fix)), fix

    # Where two values explain the step equally (a gimbal angle of the last row and the stage's rate),
    # the one that also disagrees with its derived column or padding is the one changed.
    col, row, value, _ = cand = min(candidates, key=lambda cand: (round(leftover(cand)[0] / DYNAMICS_TOLERANCE),
                                                                 not _suspect(s, vehicle, cand[0], cand[1])))
    expected = value + leftover(cand)[1]
    if col in INPUT_COLUMNS:
        source = f"the stage from row {row} to row {row + 1} takes"
    else:
        near = [str(j) for j in (row - 1, row + 1) if 0 <= j < len(s.t)]
        source = f"rows {' and '.join(near)} put it at" if len(near) > 1 else f"row {near[0]} puts it at"
    raise PlanDamage(f"{s.where(col, row)}: {s.value(col, row)}, but {source} {_to_file(col, expected):.6g} "
                     f"{UNITS[col]}{_velocity_note(s, col, row)}: off by {_to_file(col, value - expected):.6g} "
                     f"{UNITS[col]} (the model's dynamics, tolerance {DYNAMICS_TOLERANCE:g} in SI units)")


def _suspect(s: _Samples, vehicle, col: str, row: int) -> bool:
    """Whether a value disagrees with what is derived from it or pads it (check 5, at one row)."""
    c = s.cols
    if col in INPUT_COLUMNS and row == len(s.t) - 2:
        return c[col][row] != c[col][row + 1]
    derived = {"body_heading": ("heading", c["body_heading"][row] + c["gimbal_yaw"][row]),
               "gimbal_yaw": ("heading", c["body_heading"][row] + c["gimbal_yaw"][row]),
               "gimbal_pitch": ("pitch", c["gimbal_pitch"][row])}
    if col.startswith("force_"):
        axis = col.removeprefix("force_")
        derived[col] = (f"a_{axis}", c[col][row] / vehicle.mass + model.GRAVITY[("east", "north", "up").index(axis)])
    if col not in derived:
        return False
    other, value = derived[col]
    return not abs(_to_si(other, c[other][row] - value)) <= DYNAMICS_TOLERANCE


def _velocity_note(s: _Samples, col: str, row: int) -> str:
    if col not in _RATE:
        return ""
    before = max(row - 1, 0)
    return f" (the {_RATE[col]} column says {s.value(_RATE[col], before)} at row {before})"


def check_derived(s: _Samples, vehicle) -> None:
    """Check 5."""
    cols = s.cols
    rel = [(f"a_{ax}", cols[f"force_{ax}"] / vehicle.mass + g, f"force_{ax} / mass + g")
           for ax, g in zip(("east", "north", "up"), model.GRAVITY, strict=True)]
    rel += [("heading", cols["body_heading"] + cols["gimbal_yaw"], "body_heading + gimbal_yaw"),
            ("pitch", cols["gimbal_pitch"], "gimbal_pitch")]
    for col in INPUT_COLUMNS:  # the accelerations' last row then follows from the relation below
        if cols[col][-1] != cols[col][-2]:
            last = len(cols[col]) - 1
            raise PlanDamage(f"{s.where(col, last)}: {s.value(col, last)}, but the last row repeats the "
                             f"stage before it, {s.value(col, last - 1)}")
    for col, expected, what in rel:
        i = _first(~(np.abs(_to_si(col, cols[col] - expected)) <= DYNAMICS_TOLERANCE))
        if i is not None:
            raise PlanDamage(f"{s.where(col, i)}: {s.value(col, i)}, but {what} is {expected[i]:.6g} "
                             f"{UNITS[col]}")


def check_limits(s: _Samples, qp, traj) -> None:
    """Check 6, on the QP's own rows (the dynamics rows are check 4's, more tightly)."""
    from wyfiwyg_cli.optimiser.planner import BOUND_TOLERANCE, bound_excess

    over, _ = bound_excess(qp, traj)
    groups = np.array(qp.groups)[qp.row_group]
    bad = ~(over <= BOUND_TOLERANCE) & (groups != "dynamics")
    if not bad.any():
        return
    row = int(np.flatnonzero(bad)[np.argmax(over[bad])])
    variables = qp.A.getrow(row).indices
    n_states = qp.layout.n_states
    names = []
    for var in sorted(variables):
        if var < n_states:
            i, col = int(var // model.NX), STATE_COLUMNS[var % model.NX]
        else:
            i, col = int((var - n_states) // model.NU), INPUT_COLUMNS[(var - n_states) % model.NU]
        names.append((col, i))
    where = ", ".join(f"{c}[{j}]" for c, j in names)
    values = ", ".join(s.value(c, j) for c, j in names)
    when = s.t[names[0][1]]
    raise PlanDamage(f"samples.{where} at t = {when:.2f} s: {values} break the {groups[row]} limit by "
                     f"{over[row]:.2%} of its range (tolerance {BOUND_TOLERANCE:.1%}; the limits of the plan's "
                     "vehicle and shot)")


def _is_number(v) -> bool:
    """A finite JSON number (a bool is no number; an integer may be too large for a float)."""
    if not isinstance(v, (int, float)) or isinstance(v, bool):
        return False
    try:
        return math.isfinite(float(v))
    except OverflowError:
        return False


def check_summary(summary: dict, traj, shot) -> None:
    """Check 7."""
    from wyfiwyg_cli.optimiser import keepout, metrics

    warnings = summary.get("warnings", [])
    if not isinstance(warnings, list) or not all(isinstance(w, str) for w in warnings):
        raise PlanDamage(f"summary.warnings: expected a list of text, found {warnings!r:.60}")
    for key in ("file", "name"):
        if key in summary and not isinstance(summary[key], str):
            raise PlanDamage(f"summary.{key}: expected text, found {summary[key]!r:.60}")
    for key in ("keyframe_tolerance_m", "keyframe_tolerance_deg"):  # what fly judges missed keyframes by
        if key in summary and not (_is_number(summary[key]) and 0 <= summary[key] < math.inf):
            raise PlanDamage(f"summary.{key}: expected a number >= 0, found {summary[key]!r:.60}")
    clearance = keepout.summary_figures(traj, shot)  # what a reader of the summary trusts most
    if "clearance_object" in summary and summary["clearance_object"] != clearance["clearance_object"]:
        raise PlanDamage(f"summary.clearance_object: {summary['clearance_object']!r:.60}, but the samples pass "
                         f"closest to {clearance['clearance_object']!r}")
    if summary.get("min_clearance_m") is not None and clearance["min_clearance_m"] is None:
        raise PlanDamage(f"summary.min_clearance_m: {summary['min_clearance_m']!r:.60}, but the plan's shot has "
                         "no keep-out object")
    figures = {"duration_s": traj.duration, "dt_s": traj.dt, "stages": traj.stages,
               **metrics.summary_figures(traj, shot),
               **({"min_clearance_m": clearance["min_clearance_m"]} if clearance["min_clearance_m"] is not None
                  else {})}
    # The vehicle's limits the summary quotes are figures too, one level down.
    flat = {}
    for key, value in figures.items():
        flat.update({f"{key}.{sub}": v for sub, v in value.items()} if isinstance(value, dict) else {key: value})
    for name, computed in flat.items():
        found = summary
        for part in name.split("."):
            found = found.get(part) if isinstance(found, dict) else None
        if found is None:  # a plan of an older version may lack a figure; nothing reads it from the file
            continue
        tolerance = SUMMARY_TOLERANCE * (1 + abs(computed)) + _rounding_bound(name, traj.dt, shot.vehicle.mass)
        if not _is_number(found) or not abs(found - computed) <= tolerance:
            raise PlanDamage(f"summary.{name}: {found!r:.60}, but the samples give {computed:.6g}")
    times = summary.get("keyframe_times_s")
    if not (isinstance(times, list) and len(times) == len(shot.keyframes)
            and all(map(_is_number, times))
            and np.allclose(times, shot.times, rtol=0, atol=DYNAMICS_TOLERANCE)):
        raise PlanDamage(f"summary.keyframe_times_s: {times!r:.80}, but the plan's shot has "
                         f"{[round(float(t), 3) for t in shot.times]}")


def _rounding_bound(figure: str, dt: float, mass: float) -> float:
    """How far the file's rounding of the samples can move a summary figure that differences them,
    twice over (the floating point around it): a mean of |jerk| moves by at most the largest change
    of one stage's jerk. The position's jerk is a first difference of the forces over the mass and
    dt; the camera's, a third difference of the heading (body heading + gimbal yaw, two rounded
    columns) and the pitch (one) over dt^3, in degrees: 0.14 deg/s^3 at dt 0.005, 1.4e-4 at 0.05."""
    if figure == "mean_jerk_mps3":
        return 2 * math.sqrt(3) * 2 * ROUNDING / (mass * dt)
    if figure == "mean_angular_jerk_dps3":
        return 2 * 8 * math.hypot(2, 1) * ROUNDING / dt**3
    return 0.0


def compare_replanned(s: _Samples, replanned, traj) -> None:
    """Check 8: the worst column and row against the re-planned samples. The QP's solution is only as
    exact as the solver's tolerances, and which solver converged first may differ from run to run, so
    samples that differ but cost no more than the re-plan (the shot's own objective) are its plan too."""
    from wyfiwyg_cli.optimiser.planner import stacked

    qp = replanned.qp
    again_cost = qp.objective(stacked(replanned.trajectory))
    if qp.objective(stacked(traj)) <= again_cost + OBJECTIVE_TOLERANCE * max(abs(again_cost), 1e-9):
        return
    again = replanned.trajectory.to_samples()
    worst = None
    for col in ("east", "north", "up", "body_heading", "gimbal_yaw", "gimbal_pitch"):
        tol = REPLAN_TOLERANCE_DEG if _is_deg(col) else REPLAN_TOLERANCE_M
        diff = np.abs(s.cols[col] - np.asarray(again[col])) / tol
        i = int(np.argmax(diff))
        if diff[i] > 1 and (worst is None or diff[i] > worst[0]):
            worst = (diff[i], col, i, again[col][i], tol)
    if worst is not None:
        _, col, i, value, tol = worst
        raise PlanDamage(f"{s.where(col, i)}: {s.value(col, i)}, but re-planning the plan's shot gives "
                         f"{value:.6g} {UNITS[col]} (tolerance {tol:g} {UNITS[col]}): the samples are not the "
                         "plan of the shot they carry")


def replan_skipped(stages: int, generator) -> str | None:
    """Why a plan is not re-planned to compare, or None when it is."""
    from wyfiwyg_cli.base import __version__

    made_by = generator.get("version") if isinstance(generator, dict) else None
    if made_by != __version__:
        return (f"planned by wyfiwyg {made_by}, this is {__version__}: not re-planned to compare (its planner "
                "may differ); checked against its dynamics and limits")
    if stages > REPLAN_MAX_STAGES:
        return (f"{stages} stages, more than the {REPLAN_MAX_STAGES} re-planned at every load (seconds of "
                "solving): not re-planned to compare; checked against its dynamics and limits")
    return None


def verify(data: dict, shot, file: str, replan: bool = True, qp=None):
    """Checks 1 to 8 of a plan file's parsed JSON whose shot parsed as `shot`; returns the trajectory
    and the notes to show (why it was not re-planned). `qp` is the shot's QP when the caller has it."""
    from wyfiwyg_cli.optimiser.planner import plan_shot
    from wyfiwyg_cli.optimiser.qp import build_qp, stage_count
    from wyfiwyg_cli.optimiser.trajectory import Trajectory

    vehicle = shot.vehicle
    check_vehicle_block(data["vehicle"], vehicle)
    s = read_columns(data["samples"])
    stages = stage_count(shot.duration, shot.timing.dt)
    dt = shot.duration / stages
    check_time_grid(s, stages, dt, shot)
    check_magnitudes(s, vehicle)
    check_dynamics(s, dt, vehicle)
    check_derived(s, vehicle)
    traj = Trajectory.from_samples(s.cols, vehicle.mass, vehicle.yaw_inertia, shot.times,
                                   [k.name for k in shot.keyframes])
    notes = []
    replanned = None
    if replan:
        why = replan_skipped(stages, data.get("generator"))
        if why is None:
            try:
                replanned = plan_shot(shot)
            except InfeasibleError as exc:
                raise PlanDamage(f"re-planning the plan's shot to compare: {exc.message}") from None
            qp = replanned.qp
        else:
            notes.append(why)
    check_limits(s, qp if qp is not None else build_qp(shot), traj)
    check_summary(data["summary"], traj, shot)
    if replanned is not None:
        compare_replanned(s, replanned, traj)
    return traj, notes
