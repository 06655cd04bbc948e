"""Re-planning off the request path: one worker thread plans the shots saved, in turn, and publishes
each section's new state to whoever waits on the hub (the page's event streams, the terminal). A save
supersedes what an older one started: an older plain plan still running (tens of milliseconds) is
dropped when it ends, an older re-timing (seconds, in a process of its own) is killed at once. A save
that does not load or plan shows its errors and keeps the last good plan on screen.

One thread plans, never two: the solvers' output capture (interrupt.native_output) points the process's
stdout elsewhere while they run, which two solves at once would leave pointed wrong."""

from __future__ import annotations

import _thread
import json
import pickle
import subprocess
import sys
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

from wyfiwyg_cli.watch.frames import PlanFrames
from wyfiwyg_cli.watch.payload import plan_payload

STOP_WAIT_S = 0.5  # for a plan under way to end; a longer one is left to the process's end


@dataclass(frozen=True)
class PlanOptions:
    tolerance_m: float = 0.5
    tolerance_deg: float = 3.0
    optimize_time: bool = False
    terrain: str | None = None  # --terrain: one model for every shot watched, instead of each one's own


@dataclass
class Section:
    """One shot file's part of the page."""

    index: int
    file: str
    generation: int = 0  # saves seen (the first load counts as one)
    version: int = 0  # states published
    status: str = "planning"  # planning, ok, re-timing, error
    errors: list[str] = field(default_factory=list)  # of the latest save; the plan shown is older then
    notes: list[str] = field(default_factory=list)
    plan: dict | None = None  # the page data of the plan on screen, the last good one
    plan_version: int = 0  # of that plan: the page's frame addresses carry it
    frames: PlanFrames | None = None

    def state(self) -> dict:
        return {"index": self.index, "file": self.file, "version": self.version, "status": self.status,
                "errors": self.errors, "notes": self.notes, "plan": self.plan, "plan_version": self.plan_version}


class Hub:
    """The sections and a condition that wakes every waiter when one changes."""

    def __init__(self, files: list[str]):
        self.sections = [Section(i, f) for i, f in enumerate(files)]
        self.cond = threading.Condition()
        self.closed = False

    def publish(self, section: Section, **changes) -> None:
        """Change a section (the caller holds `cond`) and wake the waiters."""
        for key, value in changes.items():
            setattr(section, key, value)
        section.version += 1
        self.cond.notify_all()

    def close(self) -> None:
        with self.cond:
            self.closed = True
            self.cond.notify_all()


@dataclass(frozen=True)
class Outcome:
    """What one job did, for the terminal: the new plan's result, or the error that kept the old one."""

    section: Section
    result: object | None
    error: BaseException | None
    retimed: bool = False


def error_lines(exc: BaseException) -> list[str]:
    """An error as the page shows it: the lines `validate` and `plan` print."""
    from wyfiwyg_cli.base.errors import WyfiwygError

    lines = exc.lines() if isinstance(exc, WyfiwygError) else [f"internal error: {type(exc).__name__}: {exc}"]
    return [line if line.startswith(("error", "warning")) else f"error: {line}" for line in lines]


class Replanner:
    """Plans the sections saved; `report(outcome)` runs in the worker after each publish (the
    terminal's lines), `table(summary)` formats a summary as `plan` prints it."""

    def __init__(self, hub: Hub, options: PlanOptions, table: Callable[[dict], str],
                 report: Callable[[Outcome], None] = lambda outcome: None):
        self.hub, self.options, self.table, self.report = hub, options, table, report
        self._pending: dict[int, tuple] = {}  # section index -> the job its newest save asks for
        self._retimes: dict[int, subprocess.Popen] = {}
        self.worker = threading.Thread(target=self._run, name="wyfiwyg-replan", daemon=True)

    def saved(self, index: int) -> None:
        """Section `index`'s file changed: plan it again, and stop what an older save started."""
        with self.hub.cond:
            section = self.hub.sections[index]
            section.generation += 1
            self._pending[index] = ("plan", section.generation)
            self._cancel_retime(index)
            self.hub.cond.notify_all()

    def start(self) -> None:
        self.worker.start()

    def stop(self) -> None:
        self.hub.close()
        with self.hub.cond:
            for index in list(self._retimes):
                self._cancel_retime(index)
        if self.worker.is_alive():
            self.worker.join(timeout=STOP_WAIT_S)

    def _run(self) -> None:
        try:
            while self.step(wait=True):
                pass
        except KeyboardInterrupt:  # a solver caught the Ctrl-C meant for the main thread: hand it on
            _thread.interrupt_main()

    def step(self, wait: bool = False) -> bool:
        """Run the next pending job (waiting for one with `wait`); False once the hub is closed or, without
        `wait`, when nothing is pending."""
        with self.hub.cond:
            while not self._pending and not self.hub.closed and wait:
                self.hub.cond.wait()
            if self.hub.closed or not self._pending:
                return False
            index = next(iter(self._pending))
            job = self._pending.pop(index)
        section = self.hub.sections[index]
        if job[0] == "plan":
            self._plan(section, job[1])
        else:
            self._retimed(section, *job[1:])
        return True

    def _solve(self, shot_or_file):
        """(result, None) of planning a shot (or loading then planning a file), or (None, the error):
        never raises but for an interrupt."""
        from wyfiwyg_cli.optimiser.planner import plan_shot
        from wyfiwyg_cli.shotfile.load import load_shot

        try:
            shot = (load_shot(shot_or_file, terrain=self.options.terrain) if isinstance(shot_or_file, str)
                    else shot_or_file)
            result = plan_shot(shot, tolerance_m=self.options.tolerance_m, tolerance_deg=self.options.tolerance_deg)
        except Exception as exc:  # noqa: BLE001 - the watcher outlives any one save
            return None, exc
        return result, None

    def _plan(self, section: Section, generation: int) -> None:
        result, error = self._solve(section.file)
        with self.hub.cond:
            if generation != section.generation or self.hub.closed:
                return  # a newer save came while this one planned: its own job is pending
            if error is not None:
                self.hub.publish(section, status="error", errors=error_lines(error))
            else:
                retiming = self.options.optimize_time
                self._show(section, result, "re-timing" if retiming else "ok", [])
                if retiming:
                    self._start_retime(section, generation, result.shot)
        self.report(Outcome(section, result, error))

    def _show(self, section: Section, result, status: str, notes: list[str]) -> None:
        plan = plan_payload(result, self.table(result.summary))
        self.hub.publish(section, status=status, errors=[], notes=notes, plan=plan,
                         plan_version=section.plan_version + 1, frames=PlanFrames(result))

    # ---- --optimize-time: the re-timing runs in a process of its own (wyfiwyg_cli.watch.retime)
    def _start_retime(self, section: Section, generation: int, shot) -> None:
        """Start re-timing `shot` (the caller holds the hub's condition)."""
        proc = subprocess.Popen(
            [sys.executable, "-m", "wyfiwyg_cli.watch.retime", str(self.options.tolerance_m),
             str(self.options.tolerance_deg)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL, start_new_session=True)  # a terminal's Ctrl-C is ours to act on
        self._retimes[section.index] = proc
        threading.Thread(target=self._await_retime, args=(section, generation, shot, proc), daemon=True).start()

    def _await_retime(self, section: Section, generation: int, shot, proc: subprocess.Popen) -> None:
        try:
            out, _ = proc.communicate(pickle.dumps(shot))
            answer = json.loads(out) if proc.returncode == 0 else None
        except (OSError, ValueError):
            answer = None
        with self.hub.cond:
            if self._retimes.get(section.index) is proc:
                del self._retimes[section.index]
            if generation != section.generation or self.hub.closed:
                return  # killed by a newer save or by the end
            if answer is None:  # it died by itself (memory?): the plain plan stays, and the page says so
                answer = {"error": [f"the re-timing process ended without an answer (exit {proc.returncode})"]}
            self._pending[section.index] = ("retimed", generation, shot, answer)
            self.hub.cond.notify_all()

    def _retimed(self, section: Section, generation: int, shot, answer: dict) -> None:
        from wyfiwyg_cli.base.errors import WyfiwygError

        if "error" in answer:
            lines = [f"--optimize-time: {line}" for line in answer["error"]]
            result, error = None, WyfiwygError(lines[0], problems=lines)
        else:
            result, error = self._solve(shot.with_times(answer["times"]))
        with self.hub.cond:
            if generation != section.generation or self.hub.closed:
                return
            if error is not None:
                self.hub.publish(section, status="error", errors=error_lines(error))
            else:
                self._show(section, result, "ok", [f"--optimize-time: {answer['change']}"])
        self.report(Outcome(section, result, error, retimed=True))

    def _cancel_retime(self, index: int) -> None:
        proc = self._retimes.pop(index, None)
        if proc is not None and proc.poll() is None:
            proc.kill()
