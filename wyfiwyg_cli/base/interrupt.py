"""Ctrl-C and SIGTERM always win: they end any command at once with exit 130 or 143.

Python raises KeyboardInterrupt in the main thread only between bytecodes, so a long call into C (a
QP factorisation, a solve) would hold it back, and OSQP replaces the SIGINT handler while it solves,
then reports "interrupted" as a status that a fallback solver could take for a failure. So native work
runs in a worker thread (`in_worker`) while the main thread holds the signals back and takes them
itself, at once, an "interrupted" status is raised as KeyboardInterrupt, and a solver's own prints are
captured (`native_output`): never in stdout, which belongs to --json. SIGTERM is
turned into `Terminated` (a KeyboardInterrupt) so that the same clean-up runs: temporary files removed,
the vehicle told to hold. Only the first signal is raised: a second one (a double Ctrl-C, `timeout`
signalling the process and its group) lets that clean-up finish and the first's exit code stand, and
once the command is done it ends the process at once, quietly.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import tempfile
import threading

WAIT_STEP_S = 0.1
_ABANDONED: list[threading.Thread] = []  # workers left running by an interrupt


def leave(code: int, at_once: bool = False) -> None:
    """End the process with `code`. A worker abandoned in native code cannot be stopped, and letting
    the interpreter finalise around it can abort the process (C++ frames unwound by pthread_exit:
    "terminate called without an active exception"), so then exit at once, output flushed; so too
    (`at_once`) after an import cut short, whose half-made module state finalisation can hang on."""
    if at_once or any(w.is_alive() for w in _ABANDONED):
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()
        os._exit(code)
    sys.exit(code)


def abandon(thread: threading.Thread) -> None:
    """A daemon thread that may still be in native code when the process ends (leave() then exits at once)."""
    _ABANDONED.append(thread)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the program is so that it cleans up as for Ctrl-C."""


def interrupt_in(exc: BaseException) -> KeyboardInterrupt | None:
    """The interrupt behind `exc`, if one is: Python wraps a KeyboardInterrupt raised in some places
    (a class body's __set_name__ while a module imports) in a RuntimeError."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def exit_code(exc: BaseException) -> int:
    return 128 + (signal.SIGTERM if isinstance(exc, Terminated) else signal.SIGINT)


_MAIN_PID: list[int] = []  # the process install() ran in (a batch's forked workers are others)
_TAKEN: list[int] = []  # the signal the process is ending on, once raised: its clean-up is running
_LEAVING: list[int] = []  # the exit code main() is leaving with, once the command is done
_IN_JOB: list[bool] = []  # a batch worker running a job (pool_job)


def taken(signum: int) -> None:
    """`signum` is being acted on (raised as KeyboardInterrupt or Terminated): a later signal lets its
    clean-up finish (temporary files removed, the vehicle told to hold) and its exit code stand."""
    if not _TAKEN:
        _TAKEN.append(signum)


def leaving(code: int) -> None:
    """The command is done and the process ends with `code`: a signal now ends it at once with that
    code (or 128 + the signal's number after a success, whose output may be cut short), quietly."""
    _LEAVING[:] = [code]


def rearm() -> None:
    """A new command in this process (the CLI's test runner runs many): signals raise again."""
    _TAKEN.clear()
    _LEAVING.clear()


def _on_signal(signum, frame):
    """SIGINT and SIGTERM: raise KeyboardInterrupt or Terminated where the program is, once. Never in
    a batch worker outside a job (idle, or still starting): there it ends the process quietly."""
    if _MAIN_PID and os.getpid() != _MAIN_PID[0] and not _IN_JOB:
        os._exit(128 + signum)
    if _LEAVING:
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()
        os._exit(_LEAVING[0] or 128 + signum)
    if _TAKEN:
        return
    taken(signum)
    raise Terminated() if signum == signal.SIGTERM else KeyboardInterrupt


def install() -> None:
    """SIGTERM raises Terminated and SIGINT KeyboardInterrupt, once (_on_signal), in the main thread:
    where signal handlers run. A SIGINT the process was started ignoring (a background job) stays so."""
    if threading.current_thread() is threading.main_thread():
        _MAIN_PID[:] = [os.getpid()]
        signal.signal(signal.SIGTERM, _on_signal)
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            signal.signal(signal.SIGINT, _on_signal)


_IN_POOL = []  # set in a batch's worker process


STOPPING = {signal.SIGINT, signal.SIGTERM}


@contextlib.contextmanager
def signals_held():
    """Ctrl-C and SIGTERM held back while a pool forks its workers, and taken just after: one that came
    during a fork would be raised in an at-fork callback (logging's lock release), where Python prints
    and ignores it, and the batch would run to its end."""
    signal.pthread_sigmask(signal.SIG_BLOCK, STOPPING)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, STOPPING)


def worker_process_init() -> None:
    """A batch's worker process: Ctrl-C is for its parent to act on (it stops the pool and terminates
    the workers), SIGTERM raises Terminated in a job so that the worker cleans up, and ends an idle
    worker quietly. Its handlers are set before the signals its parent held back while forking it are
    let through."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _on_signal)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOPPING)
    _IN_POOL.append(True)


def pool_job(fn, *args):
    """fn(*args) as a batch worker's job: an interrupt in it ends the process once fn's clean-up has
    run (the pool's loop would take it for the job's result and start the next job); before and after
    it, the worker is idle and SIGTERM ends it quietly (no "Process ForkProcess-2: Traceback")."""
    try:
        try:
            _IN_JOB.append(True)
            return fn(*args)
        finally:
            _IN_JOB.clear()
    except KeyboardInterrupt as exc:
        os._exit(exit_code(exc))


def end_worker_process(exc: KeyboardInterrupt) -> None:
    """In a batch's worker process, an interrupt ends the process once its clean-up has run: the
    pool's own loop would take the exception as a job's result and start the next job."""
    if _IN_POOL:
        os._exit(exit_code(exc))


def in_worker(fn, *args, **kwargs):
    """fn(*args, **kwargs) in a worker thread, with SIGINT and SIGTERM held back from every thread while
    it runs: no handler runs at all (OSQP's neither, which would swallow a Ctrl-C that came too late
    for it to stop on), and the caller takes a pending signal itself at once and raises it. The
    worker wakes the caller with SIGUSR1 when it is done. An interrupted fn runs on unheard in a daemon
    thread, which does not hold the process at exit."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "pthread_sigmask"):
        return fn(*args, **kwargs)
    watched = {signal.SIGTERM}
    if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:  # a background job's Ctrl-C stays ignored
        watched.add(signal.SIGINT)
    main_id = threading.get_ident()
    box: dict = {}
    lock = threading.Lock()
    waiting = [True]

    def run():
        try:
            box["value"] = fn(*args, **kwargs)
        except BaseException as exc:  # noqa: BLE001 - handed to the caller as it is
            box["error"] = exc
        with lock:
            if waiting[0]:
                signal.pthread_kill(main_id, signal.SIGUSR1)

    old_mask = worker = None
    try:
        # SIGINT is held back even when ignored: OSQP would install its handler and take it. Blocked
        # inside the try: an interrupt that comes just before must still find the mask restored.
        old_mask = signal.pthread_sigmask(signal.SIG_BLOCK, watched | {signal.SIGINT, signal.SIGUSR1})
        worker = threading.Thread(target=run, daemon=True)  # inherits the mask: signals come to us
        worker.start()
        # In short waits: a thread that started before the mask (a BLAS pool's) may take the signal into
        # Python's handler instead, which raises it here the moment we run Python code again.
        got = None
        while got is None:
            info = signal.sigtimedwait(watched | {signal.SIGUSR1}, WAIT_STEP_S)
            got = info.si_signo if info is not None else None
            if got in (signal.SIGTERM, signal.SIGINT) and _TAKEN:
                got = None  # the clean-up of the signal the process ends on is running: let it finish
        with lock:
            waiting[0] = False
        if got in (signal.SIGTERM, signal.SIGINT):
            taken(got)
            raise Terminated() if got == signal.SIGTERM else KeyboardInterrupt
    finally:
        with lock:
            waiting[0] = False
        if not box and worker is not None:
            # Left before fn returned, by an interrupt taken here or raised by Python's handler: fn may
            # be in native code still, which the interpreter's finalisation must not unwind (leave()).
            abandon(worker)
        if old_mask is not None:
            signal.sigtimedwait({signal.SIGUSR1}, 0)  # a wake-up sent as we left must not fire later
            signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)
    if "error" in box:
        raise box["error"]
    return box["value"]


@contextlib.contextmanager
def held():
    """SIGINT and SIGTERM held back while the block runs (the renames that put several files in place
    together): one that comes meanwhile is raised as the block ends. (Their Python handlers are swapped,
    not the signals masked: any thread may take a signal into Python's handler, and a BLAS pool's
    threads do not share the main thread's mask.)"""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    previous = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        if callable(signal.getsignal(sig)):
            previous[sig] = signal.signal(sig, lambda signum, frame: pending.append(signum))
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if pending:
            previous[pending[0]](pending[0], None)


@contextlib.contextmanager
def native_output():
    """What C code prints with printf (OSQP's and PIQP's messages) while the block runs is kept out of
    stdout, which carries only our own output (a table, or JSON), and handed over as text in the list
    yielded, for the caller to turn into its own message. (stderr is left alone: a progress bar may be
    drawing on it from another thread.)"""
    printed: list[str] = []
    try:
        out_fd = sys.__stdout__.fileno()
    except (AttributeError, OSError, ValueError):  # no real descriptors (an embedding, a test runner)
        yield printed
        return
    with contextlib.suppress(Exception):
        sys.stdout.flush()
    saved = os.dup(out_fd)
    with tempfile.TemporaryFile() as sink:
        try:
            os.dup2(sink.fileno(), out_fd)
            yield printed
        finally:
            _flush_c_streams()  # a pipe's printf output waits in the C library's buffer
            os.dup2(saved, out_fd)
            os.close(saved)
            sink.seek(0)
            printed.append(sink.read(1 << 16).decode("utf-8", errors="replace"))


def _flush_c_streams() -> None:
    import ctypes

    with contextlib.suppress(Exception):
        ctypes.CDLL(None).fflush(None)
