"""Planning many shots: output paths, collisions, parallel workers, per-shot results."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.base.fileio import check_out_dir, check_outputs, file_stem


@dataclass(frozen=True)
class PlanJob:
    shot: str
    out: str
    strict: bool
    tolerance_m: float
    tolerance_deg: float
    optimize_time: bool = False
    vehicle: str | None = None  # a profile replacing the shot's own
    fit_timing: bool = False
    terrain: str | None = None  # a terrain model replacing the shot's own


def output_paths(shots: list[str], out: str | None, out_dir: str | None, suffix: str = ".plan.json") -> list[str]:
    """Where each shot's plan goes; colliding outputs are a usage error before anything is solved."""
    if out and out_dir:
        raise InputError("-o/--out and --out-dir: give one or the other")
    if out and len(shots) > 1:
        raise InputError(f"-o/--out names one file but {len(shots)} shots were given: use --out-dir DIR")
    if out_dir:
        check_out_dir(out_dir)
    # Relative to the working directory when the user's paths are: reported as they were given.
    paths = [out] if out else [str(Path(out_dir or "") / (file_stem(s) + suffix)) for s in shots]
    check_outputs([(f"the plan of {s}", p) for s, p in zip(shots, paths, strict=True)], shots,
                  hint="plan them into different --out-dir folders or rename one")
    return paths


def run_job(job: PlanJob) -> dict:
    """Plan one shot and write its plan file; never raises (the result says what happened, its
    `diagnostics` every warning, note and problem as records)."""
    from wyfiwyg_cli.base.diagnostics import Coded, Diagnostic, of_error
    from wyfiwyg_cli.base.errors import ResultError, WyfiwygError
    from wyfiwyg_cli.base.fileio import write_json_atomic
    from wyfiwyg_cli.optimiser.planfile import checked_plan_dict
    from wyfiwyg_cli.optimiser.planner import missed_keyframes, plan_shot
    from wyfiwyg_cli.shotfile.checks import shot_diagnostics
    from wyfiwyg_cli.shotfile.hints import angle_notes
    from wyfiwyg_cli.shotfile.load import load_shot

    summary = None
    notes, found = [], []
    try:
        shot = load_shot(job.shot, vehicle=job.vehicle, terrain=job.terrain)
        notes += [Coded(n.code, f"{n} ({shot.marks.where(n.path)})", n.path) for n in angle_notes(shot)]
        if job.optimize_time:
            from wyfiwyg_cli.optimiser.timing import optimize_untimed

            retimed = optimize_untimed(shot, tolerance_m=job.tolerance_m, tolerance_deg=job.tolerance_deg)
            notes.append(Coded("retimed", f"--optimize-time: {retimed.change()}"))
            # The re-timed shot's plan was made by the optimisation already.
            result = retimed.after
        elif job.fit_timing:
            from wyfiwyg_cli.optimiser.fit_timing import fit_timing

            fitted = fit_timing(shot, tolerance_m=job.tolerance_m, tolerance_deg=job.tolerance_deg)
            notes.append(Coded("retimed", f"--fit-timing: {fitted.change()}"))
            notes += [Coded("retimed", f"--fit-timing: {s.first} -> {s.last} {s.asked_s:.3f} -> {s.needed_s:.3f} s "
                            f"({s.why})") for s in fitted.segments if s.needed_s > s.asked_s]
            result = fitted.after
        else:
            result = plan_shot(shot, tolerance_m=job.tolerance_m, tolerance_deg=job.tolerance_deg)
        result.summary["file"] = job.shot
        write_json_atomic(job.out, checked_plan_dict(result))
        summary = dict(result.summary)
        summary["output"] = job.out
        found = shot_diagnostics(result.shot, notes) + shot_diagnostics(result.shot, result.warnings)
        if job.strict:
            missed = missed_keyframes(result, job.tolerance_m, job.tolerance_deg)
            if missed:
                message = (f"{job.shot}: --strict: {', '.join(m.label for m in missed)} missed beyond the tolerance "
                           f"({job.tolerance_m:g} m, {job.tolerance_deg:g} deg); plan written to {job.out}")
                raise ResultError(message, diagnostics=[Diagnostic("keyframe-missed-strict", "error", message)])
        return {"ok": True, "summary": summary, "notes": notes, "diagnostics": [d.to_dict() for d in found]}
    except WyfiwygError as exc:
        found += of_error(exc, job.shot)
        return {"ok": False, "file": job.shot, "error": exc.lines(), "exit_code": exc.exit_code,
                "summary": summary, "notes": notes, "diagnostics": [d.to_dict() for d in found]}
    except Exception as exc:  # noqa: BLE001 - a worker must report, not die
        return {"ok": False, "file": job.shot, "error": [f"internal error: {type(exc).__name__}: {exc}"],
                "exit_code": 1, "diagnostics": [d.to_dict() for d in of_error(exc, job.shot)]}
    except KeyboardInterrupt as exc:
        from wyfiwyg_cli.base.interrupt import end_worker_process

        end_worker_process(exc)
        raise


def run_jobs(jobs: list[PlanJob], workers: int) -> list[dict]:
    """Run jobs in order-preserving parallel worker processes (or in-process for one)."""
    from wyfiwyg_cli.base import progress

    def done(count: int) -> None:
        if len(jobs) > 1:
            progress.report("planning shots", count, len(jobs))

    if workers <= 1 or len(jobs) <= 1:
        results = []
        for job in jobs:
            results.append(run_job(job))
            done(len(results))
        return results
    from concurrent.futures import ProcessPoolExecutor, as_completed

    from wyfiwyg_cli.base.interrupt import pool_job, signals_held, worker_process_init

    results: list[dict | None] = [None] * len(jobs)
    pool = ProcessPoolExecutor(max_workers=min(workers, len(jobs)), initializer=worker_process_init)
    try:
        with signals_held():  # the workers are forked by the first submit
            futures = {pool.submit(pool_job, run_job, job): i for i, job in enumerate(jobs)}
        for count, fut in enumerate(as_completed(futures), 1):
            results[futures[fut]] = fut.result()
            done(count)
    except BaseException:
        # Ctrl-C or SIGTERM: no queued shot starts, running ones end now (their SIGTERM handler removes
        # their temporary files), and nothing more is written.
        workers = list((pool._processes or {}).values())  # shutdown forgets them
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in workers:
            proc.terminate()
        raise
    pool.shutdown()
    return results
