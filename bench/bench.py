"""`make bench`: speed and quality figures of every part, as tables (medians of repeats).

Never run by the tests: these machines are shared and noisy, so figures are measured here and quoted
in notes, not asserted. `python bench/bench.py --quick` skips the largest problems.
"""

from __future__ import annotations

import argparse
import importlib
import statistics
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from wyfiwyg_cli.optimiser.planner import solve_checked  # noqa: E402
from wyfiwyg_cli.optimiser.qp import build_qp  # noqa: E402
from wyfiwyg_cli.optimiser.solver import PiqpSolver, Solver  # noqa: E402
from wyfiwyg_cli.shotfile.load import load_shot, parse_shot  # noqa: E402
from wyfiwyg_cli.shotfile.types import MAX_COORDINATE_M  # noqa: E402
from wyfiwyg_cli.shotfile.yamlmarks import Marks  # noqa: E402

AREAS = ["bench_export", "bench_preview", "bench_import", "bench_stream", "bench_watch", "bench_terrain"]


def table(title: str, header: list[str], rows: list[list]) -> str:
    cells = [header] + [[str(c) for c in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    lines = [f"\n## {title}", "| " + " | ".join(h.ljust(w) for h, w in zip(header, widths, strict=True)) + " |",
             "|" + "|".join("-" * (w + 2) for w in widths) + "|"]
    for r in cells[1:]:
        lines.append("| " + " | ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)) + " |")
    return "\n".join(lines)


def synthetic_shot(duration: float, dt: float, seed: int = 1, every: float = 5.0):
    return parse_shot(synthetic_data(duration, dt, seed, every), Marks(file=f"<synthetic {duration:g}s>"))


def synthetic_data(duration: float, dt: float, seed: int = 1, every: float = 5.0) -> dict:
    """A wandering camera path with a keyframe every `every` seconds, headings following the path."""
    rng = np.random.default_rng(seed)
    m = max(2, int(round(duration / every)) + 1)
    pos = [np.array([0.0, 0.0, 20.0])]
    heading = 0.0
    for _ in range(m - 1):
        heading += rng.uniform(-40, 40)
        step = rng.uniform(8, 22)
        h = np.radians(heading)
        p = pos[-1] + np.array([step * np.sin(h), step * np.cos(h), rng.uniform(-3, 3)])
        p[2] = np.clip(p[2], 10, 60)
        pos.append(p)
    times = np.linspace(0, duration, m)
    kfs = [{"position": [round(float(x), 2) for x in p], "heading": round(float(heading_i), 1),
            "pitch": round(float(rng.uniform(-30, 0)), 1), "time": round(float(t), 3)}
           for p, heading_i, t in zip(pos, np.cumsum(rng.uniform(-20, 20, m)), times, strict=True)]
    return {"version": 1, "name": f"synthetic {duration:g}s", "timing": {"dt": dt},
            "limits": {"max_altitude": 120}, "keyframes": kfs}


def scene_shot(duration: float = 20.0, keep_out: bool = True):
    """The synthetic shot with three objects near its path (version 2): beside it at a quarter, half
    and three quarters of the way, on the outside of its turn, each reaching 1 m into the path's 2 m
    clearance (a tower, a block turned along the path, a tower), so that every one moves the plan."""
    data = synthetic_data(duration, 0.05)
    traj = solve_checked(parse_shot(data, Marks(file="<synthetic>"))).trajectory
    scene = []
    for frac, kind in zip((0.25, 0.5, 0.75), ("cylinder", "box", "cylinder"), strict=True):
        pose = traj.at_time(frac * traj.duration)
        v = pose.velocity[:2] / np.linalg.norm(pose.velocity[:2])
        side = np.array([v[1], -v[0]])  # to the right
        if side @ pose.acceleration[:2] > 0:  # turning right: the outside is on the left
            side = -side
        reach = 3.0 if kind == "cylinder" else 2.0  # radius, or half the block's width
        c = pose.position[:2] + side * (reach + 2.0 - 1.0)
        height = float(pose.position[2]) + 10
        if kind == "cylinder":
            body = {"center": [*c.round(3).tolist(), height / 2], "radius": reach, "height": height}
        else:
            body = {"center": [*c.round(3).tolist(), height / 2], "size": [4.0, 8.0, height],
                    "heading": float(np.degrees(np.arctan2(v[0], v[1])))}
        scene.append({"name": f"{kind} {frac:g}", kind: body, "keep_out": keep_out})
    data.update(version=2, name=f"synthetic {duration:g}s, 3 objects", scene=scene)
    return parse_shot(data, Marks(file="<synthetic scene>"))


def median_time(fn, repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def bench_solver(quick: bool) -> str:
    cases = [(10, 0.05), (20, 0.05), (60, 0.05), (120, 0.05), (300, 0.05), (600, 0.05),
             (10, 0.02), (20, 0.02), (60, 0.02), (120, 0.02)]
    if not quick:
        cases += [(300, 0.02), (600, 0.02)]
    rows = []
    per_stage = {}
    for duration, dt in cases:
        shot = synthetic_shot(duration, dt)
        repeats = 5 if duration <= 120 else 3
        build_s, qp = median_time(lambda s=shot: build_qp(s), repeats)
        ref = PiqpSolver(qp, {"eps_abs": 1e-9, "eps_rel": 1e-10}).solve().objective
        row = [f"{duration:g} s", dt, qp.layout.stages, f"{build_s * 1e3:.1f}"]
        for backend in ("osqp", "piqp"):
            def run(b=backend, s=shot, q=qp):
                solver = Solver(q) if b == "osqp" else PiqpSolver(q)
                sol = solver.solve()
                return solver.setup_time, sol

            samples = [run() for _ in range(repeats)]
            setup = statistics.median(s for s, _ in samples)
            solve = statistics.median(sol.solve_time for _, sol in samples)
            sol = samples[-1][1]
            gap = abs(sol.objective - ref) / abs(ref)
            polish = f" p{sol.raw['polish']}" if backend == "osqp" else ""
            row += [f"{setup * 1e3:.1f}", f"{solve * 1e3:.1f}", f"{(build_s + setup + solve) * 1e3:.1f}",
                    f"{sol.iterations}{polish}", f"{gap:.0e}"]
            if backend == "osqp":
                per_stage.setdefault(dt, []).append((qp.layout.stages, build_s + setup + solve))
        auto_s, solved = median_time(lambda s=shot: solve_checked(s), repeats)
        row += [f"{auto_s * 1e3:.1f}", solved.solver.name]
        rows.append(row)
    out = table("Plan: assembly + setup + solve (ms, medians); gap = |objective - tight PIQP| / objective",
                ["shot", "dt", "stages", "build", "osqp setup", "osqp solve", "osqp total", "osqp it", "osqp gap",
                 "piqp setup", "piqp solve", "piqp total", "piqp it", "piqp gap", "auto (checked)", "auto used"],
                rows)
    lines = []
    for dt, pts in per_stage.items():
        pts.sort()
        us = [f"{t / n * 1e6:.0f}" for n, t in pts]
        lines.append(f"dt {dt}: osqp total per stage (us) from N={pts[0][0]} to N={pts[-1][0]}: {', '.join(us)}")
    return out + "\n" + "\n".join(lines)


def bench_bundled() -> str:
    rows = []
    per_stage = {"osqp": [], "piqp": []}
    for path in sorted((ROOT / "shots").glob("*.yaml")):
        shot = load_shot(path)
        t, solved = median_time(lambda s=shot: solve_checked(s), 5)
        rows.append([path.name, f"{shot.duration:.0f} s", len(shot.keyframes), solved.qp.layout.stages,
                     f"{t * 1e3:.1f}", solved.solver.name, solved.solution.iterations])
        # The long valley's factorisations cost more per stage; keep-out rounds (PIQP's by design) are
        # the keep-out table's.
        rounds = solved.keep_out.rounds if solved.keep_out is not None else 0
        if solved.qp.layout.stages <= 1000 and not rounds:
            per_stage[solved.solver.name].append(t / solved.qp.layout.stages)
    out = table("Bundled shots: plan (assemble + solve + check), ms median of 5",
                ["shot", "T", "keyframes", "stages", "ms", "solver", "iterations"], rows)
    if per_stage["osqp"] and per_stage["piqp"]:
        plain, fell = (statistics.median(per_stage[k]) * 1e6 for k in ("osqp", "piqp"))
        out += (f"\nup to 1 000 stages, per stage: {plain:.0f} us plain (OSQP), {fell:.0f} us where OSQP's attempt "
                f"gave up (at its probe, or failed) and PIQP solved: {fell / plain:.1f}x")
    return out


def _turns(b: dict, a: dict) -> str:
    """Whether evening out the motion kept the camera's turns even (the angular jerk not up by > 10%)."""
    change = (a["mean_angular_jerk_dps3"] - b["mean_angular_jerk_dps3"]) / b["mean_angular_jerk_dps3"]
    return f"{change:+.0%}" + ("" if change <= 0.10 else " (turns un-evened)")


def timing_shots() -> list[tuple[str, object]]:
    """Even times, uneven distances; the last two with a speed limit held for part of the shot."""
    city = (ROOT / "shots" / "uneven_city.yaml").read_text()
    slow = city.replace("vehicle: default", "vehicle: {base: default, max_horizontal_speed: 7}")
    return [(name, load_shot(ROOT / "shots" / f"{name}.yaml")) for name in ("uneven_coast", "uneven_city",
                                                                        "uneven_river")] + [
        ("uneven_city at 7 m/s", load_shot("uneven_city_7mps.yaml", slow))]


def bench_timing() -> str:
    from wyfiwyg_cli.optimiser.timing import optimize_times

    rows = []
    ratios = []
    for name, shot in timing_shots():
        results = {}
        for gradient in ("envelope", "fd") if name in ("uneven_coast", "uneven_city") else ("envelope",):
            repeats = 3 if gradient == "envelope" else 1
            t, r = median_time(lambda g=gradient, s=shot: optimize_times(s, keep_duration=True, gradient=g), repeats)
            results[gradient] = (t, r)
            b, a = r.before.summary, r.after.summary
            rows.append([name, len(shot.keyframes), f"{shot.duration:g} s", gradient, f"{t:.2f}", r.evaluations,
                         r.piqp_solves, f"{b['mean_jerk_mps3']:.3f} -> {a['mean_jerk_mps3']:.3f}",
                         f"{(a['mean_jerk_mps3'] - b['mean_jerk_mps3']) / b['mean_jerk_mps3']:+.0%}",
                         f"{b['mean_angular_jerk_dps3']:.2f} -> {a['mean_angular_jerk_dps3']:.2f}", _turns(b, a),
                         f"{a['max_position_error_m']:.3f}", r.stop_reason])
        if "fd" in results:
            ratios.append(f"{name}: fd / envelope end-to-end = {results['fd'][0] / results['envelope'][0]:.1f}x")
        for w in (0.25, 1.0, 4.0) if name == "uneven_city" else ():
            t, r = median_time(lambda s=shot, w=w: optimize_times(s, time_weight=w), 1)
            b, a = r.before.summary, r.after.summary
            rows.append([name, len(shot.keyframes), f"{shot.duration:g} s", f"W={w:g}", f"{t:.2f}", r.evaluations,
                         r.piqp_solves, f"{b['mean_jerk_mps3']:.3f} -> {a['mean_jerk_mps3']:.3f}",
                         f"T {a['duration_s']:.1f} s", f"{b['mean_angular_jerk_dps3']:.2f} -> "
                         f"{a['mean_angular_jerk_dps3']:.2f}", _turns(b, a), f"{a['max_position_error_m']:.3f}",
                         r.stop_reason])
    return table("Time optimisation (keep-duration unless W given): seconds end to end, median; PIQP = solves "
                 "that fell back to it (of the search's and the plans before and after)",
                 ["shot", "kf", "T", "gradient", "s", "solves", "PIQP", "jerk m/s^3", "change", "ang jerk deg/s^3",
                  "ang change", "pos err m", "stop"], rows) + "\n" + "\n".join(ratios)


def bench_keepout() -> str:
    """Keep-out rounds against the same shot without them (its objects keep_out: false)."""
    from wyfiwyg_cli.optimiser import keepout
    from wyfiwyg_cli.shotfile import scene

    cases = [("synthetic 20 s, 3 objects", scene_shot(), scene_shot(keep_out=False))]
    for path in sorted((ROOT / "shots").glob("*.yaml")):
        shot = load_shot(path)
        if scene.keep_out(shot.scene):
            off = load_shot(path)
            off.scene = [replace(o, keep_out=False) for o in off.scene]
            cases.append((path.name, shot, off))
    rows = []
    for name, shot, off in cases:
        t_on, solved = median_time(lambda s=shot: solve_checked(s), 7)
        t_off, _ = median_time(lambda s=off: solve_checked(s), 7)
        near, _ = keepout.closest(solved.trajectory, scene.keep_out(shot.scene))
        rows.append([name, solved.qp.layout.stages, len(scene.keep_out(shot.scene)), solved.keep_out.rounds,
                     f"{t_off * 1e3:.1f}", f"{t_on * 1e3:.1f}", f"{t_on / t_off:.1f}x",
                     f"{near.distance:.2f} ({near.object.name})"])
    return table("Keep-out: plan with the scene's objects kept out against without (ms, median of 7); "
                 "targets: at most 4x, the synthetic 20 s shot at most 100 ms",
                 ["shot", "stages", "objects", "rounds", "without", "with", "ratio", "closest m"], rows)


def relief_shots(duration: float) -> tuple[object, object]:
    """The synthetic shot over rolling ridges (30 m high, 150 m apart: steeper than most real ground),
    its keyframes 11 m above the ground under them, so that the clearance binds between them; and the
    same shot with those heights but no model."""
    from dataclasses import replace as replaced

    from wyfiwyg_cli.terrain.model import Terrain

    e = np.arange(-1000.0, 1000.01, 10.0)
    ee, nn = np.meshgrid(e, e)
    ridges = Terrain.from_grid(500 + 15 * (1 + np.sin(ee / 24.0) * np.cos(nn / 31.0)), 10.0, -1000.0, -1000.0)
    flat = synthetic_shot(duration, 0.05)
    for k in flat.keyframes:
        k.position[2] = float(ridges.height(k.position[0], k.position[1])) - 500 + 11.0
    over = synthetic_shot(duration, 0.05)
    for k, f in zip(over.keyframes, flat.keyframes, strict=True):
        k.position = f.position.copy()
    over.terrain, over.ground_alt = ridges, 500.0
    # no altitude band, as a shot with a terrain model has unless it gives one
    over.limits = replaced(over.limits, min_altitude=-MAX_COORDINATE_M, max_altitude=MAX_COORDINATE_M)
    return over, flat


def bench_ground() -> str:
    """Plans over a terrain model against the same shots without one."""
    from wyfiwyg_cli.optimiser import ground

    rows = []
    for duration, repeats in ((20.0, 7), (180.0, 3)):
        over, flat = relief_shots(duration)
        t_on, solved = median_time(lambda s=over: solve_checked(s), repeats)
        t_off, plain = median_time(lambda s=flat: solve_checked(s), repeats)
        low = float(ground.clearance_along(over, solved.trajectory)[2].min())
        low_plain = float(ground.clearance_along(over, plain.trajectory)[2].min())
        rows.append([f"synthetic {duration:g} s over ridges", solved.qp.layout.stages, f"{t_off * 1e3:.1f}",
                     f"{t_on * 1e3:.1f}", f"{t_on / t_off:.1f}x",
                     f"{low:.2f} (clearance {over.limits.ground_clearance:g})", f"{low_plain:.2f}"])
    return table("Ground: plan over a terrain model against the same shot without one (ms, median); targets: at "
                 "most 3x, the 20 s shot at most 100 ms", ["shot", "stages", "without", "with", "ratio",
                                                           "lowest above ground m", "without the model"], rows)


def bench_startup() -> str:
    exe = ROOT / ".venv" / "bin" / "wyfiwyg"
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "wyfiwyg_cli"]
    rows = []
    for args in (["--help"], ["validate", str(ROOT / "shots" / "reveal.yaml")]):
        times = []
        for _ in range(7):
            t0 = time.perf_counter()
            subprocess.run(cmd + args, capture_output=True, check=False)
            times.append(time.perf_counter() - t0)
        rows.append([" ".join(["wyfiwyg"] + [Path(a).name for a in args]), f"{statistics.median(times) * 1e3:.0f}"])
    return table("Start-up (ms, median of 7, whole process)", ["command", "ms"], rows)


def bench_areas() -> str:
    out = []
    for name in AREAS:
        try:
            mod = importlib.import_module(name)
            rows = mod.run()
        except Exception as exc:  # noqa: BLE001 - one area failing must not hide the others
            out.append(f"\n## {name}: failed: {type(exc).__name__}: {exc}")
            continue
        out.append(table(name.replace("bench_", "").capitalize(), ["measure", "value"], [list(r) for r in rows]))
    return "\n".join(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="skip the 30 000-stage problems")
    parser.add_argument("--only", choices=["solver", "bundled", "keepout", "ground", "timing", "startup", "areas"],
                        action="append")
    args = parser.parse_args()
    parts = {"solver": lambda: bench_solver(args.quick), "bundled": bench_bundled, "keepout": bench_keepout,
             "ground": bench_ground, "timing": bench_timing, "startup": bench_startup, "areas": bench_areas}
    print(f"# wyfiwyg benchmarks ({time.strftime('%Y-%m-%d %H:%M')}, {sys.platform}, "
          f"python {sys.version.split()[0]})")
    for name, fn in parts.items():
        if args.only and name not in args.only:
            continue
        print(fn(), flush=True)


if __name__ == "__main__":
    main()
