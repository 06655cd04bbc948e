"""`wyfiwyg fly SHOT|PLAN --connect URL [--mode mission|stream] …`: preflight, then upload or stream."""

from __future__ import annotations

import contextlib
import math
from pathlib import Path

import typer

from wyfiwyg_cli.base import clock
from wyfiwyg_cli.commands._common import (
    complete_shot_or_plan,
    err,
    force_large_option,
    handles_errors,
    is_terminal,
    note,
    origin_option,
    out,
    out_json,
    terrain_option,
    vehicle_option,
    warn,
)


@handles_errors
def command(
    source: Path = typer.Argument(
        ..., autocompletion=complete_shot_or_plan, help="A shot (YAML) or a plan file (*.plan.json)."),
    connect: str | None = typer.Option(None, "--connect", help="udpin:HOST:PORT, udpout:HOST:PORT, "
                                       "tcp:HOST:PORT, tcpin:HOST:PORT, or a serial device with an optional "
                                       "baud rate: /dev/ttyUSB0, /dev/ttyUSB0:57600, COM3,115200."),
    mode: str = typer.Option("mission", "--mode", help="mission: upload, read back and compare a waypoint "
                             "mission; stream: fly the timed trajectory as setpoints (GUIDED / OFFBOARD)."),
    baud: int | None = typer.Option(None, "--baud", help="Serial baud rate when --connect names none "
                                    "(default 57600)."),
    firmware: str = typer.Option("auto", "--firmware", help="auto (from the heartbeat), ardupilot or px4; "
                                 "a dry run with auto assumes ardupilot."),
    end: str = typer.Option("hold", "--end", help="After the last keyframe: hold, rtl or land."),
    fence: bool = typer.Option(False, "--fence", help="Also upload the shot's fence and altitude band as "
                               "the vehicle's geofence (read back and compared)."),
    arm: bool = typer.Option(False, "--arm", help="Arm and take off (stream) or start the mission; asks "
                             "for confirmation unless --yes."),
    yes: bool = typer.Option(False, "--yes", "-y", help="Do not ask before arming."),
    dry_run: bool = typer.Option(False, "--dry-run", help="Check and print what would be sent; no connection."),
    rate: float = typer.Option(10.0, "--rate", help="Stream rate, Hz (10 to 50)."),
    corridor: float = typer.Option(5.0, "--corridor", help="Hold when the vehicle is farther than this "
                                   "from the plan, m."),
    link_timeout: float = typer.Option(3.0, "--link-timeout", help="Hold when no heartbeat arrives for "
                                       "this long, s."),
    max_home_distance: float = typer.Option(50.0, "--max-home-distance", help="Largest distance between "
                                            "the shot origin and the vehicle's home, m."),
    origin: str | None = origin_option(),
    vehicle: str | None = vehicle_option(),
    terrain: str | None = terrain_option(),
    tolerance_m: float = typer.Option(1.0, "--tolerance-m", help="Mission: largest waypoint-engine "
                                      "deviation from the plan, m."),
    tolerance_deg: float = typer.Option(3.0, "--tolerance-deg", help="Mission: largest heading/pitch "
                                        "deviation, deg."),
    gimbal: str = typer.Option("auto", "--gimbal", help="Gimbal commands: auto, manager, mount (mission items) or "
                                                         "none (no camera angles, in either mode)."),
    video: bool = typer.Option(True, "--video/--no-video", help="Mission: start and stop recording."),
    ready_timeout: float = typer.Option(60.0, "--ready-timeout", "--connect-timeout", help="Wait this long "
                                        "for the vehicle to be ready: its heartbeat, EKF origin, home and "
                                        "local position (an ArduCopter needs about 40 s after boot; a PX4 "
                                        "its position estimate too and, to arm, its arming checks: about 5 s), "
                                        "s."),
    accept_timing: bool = typer.Option(False, "--accept-timing", help="Mission: fly it even when ArduCopter's "
                                       "waypoint engine is predicted to miss the plan's timing (duration "
                                       "off by more than 5%, or more than 1 m rms from the plan at equal time)."),
    accept_missed: bool = typer.Option(False, "--accept-missed", help="Fly a plan even when it misses keyframes "
                                       "beyond the tolerance it was planned with (0.5 m, 3 deg unless planned "
                                       "with others): the flight is then not the shot asked."),
    onboard: bool = typer.Option(True, "--onboard/--waypoints", help="ArduPilot mission on a vehicle that runs "
                                 "Lua scripts (SCR_ENABLE 1): the vehicle plays the plan's setpoints on board, "
                                 "on the plan's clock (one NAV_SCRIPT_TIME item; the script and setpoints go "
                                 "by MAVLink FTP to its scripts folder). --waypoints: a waypoint mission, as "
                                 "for a vehicle without scripting."),
    tlog: Path | None = typer.Option(None, "--tlog", help="Record the MAVLink traffic with the vehicle, both "
                                     "directions, to this .tlog file (for compare and import-flight)."),
    param_record: Path | None = typer.Option(None, "--param-record", help="Where the original values of "
                                             "parameters fly changes are kept until restored (default: "
                                             "$XDG_STATE_HOME/wyfiwyg/fly-params.json)."),
    json_out: bool = typer.Option(False, "--json", help="Print checks and results as JSON."),
    force_large: bool = force_large_option(),
):
    """Fly a plan over MAVLink, safely. Preflight checks run first (origin near home, altitude band,
    fence, endurance with approach and end action, firmware speed limits; over a terrain model the
    ground, and on ArduPilot the vehicle's terrain database filled from the model; failures are exit 3). Then
    --mode mission uploads the waypoint mission, reads it back and compares it item by item (with
    --arm, starts it and watches it to its last waypoint); --mode stream sends the timed trajectory
    as position+velocity+acceleration+yaw setpoints with gimbal commands.
    Ctrl-C, a lost link or leaving the corridor commands a hold and exits 1."""
    from wyfiwyg_cli.base.errors import InputError, ResultError
    from wyfiwyg_cli.base.geo import parse_origin_option
    from wyfiwyg_cli.mavlink.flight import FIRMWARE_CHOICES, FlyOptions, prepare
    from wyfiwyg_cli.optimiser.planfile import load_shot_or_plan

    options = FlyOptions(mode, end, fence, arm, rate, corridor, link_timeout, max_home_distance, tolerance_m,
                         tolerance_deg, gimbal, video, param_record, accept_timing, onboard, accept_missed)
    options.check()
    if not (math.isfinite(ready_timeout) and ready_timeout > 0):
        raise InputError(f"--ready-timeout: expected a positive number of seconds, found {ready_timeout:g}")
    if firmware not in FIRMWARE_CHOICES:
        raise InputError(f"--firmware: expected auto, ardupilot or px4, found {firmware!r}")
    if connect is None and not dry_run:
        raise InputError("fly needs --connect URL (for example udpin:0.0.0.0:14550), or --dry-run")
    if connect is not None:
        from wyfiwyg_cli.mavlink.link import check_url

        check_url(connect, baud)  # a dry run too: the string it checks is the one that will fly
    if tlog is not None:
        from wyfiwyg_cli.base.fileio import check_outputs

        check_outputs([("--tlog", str(tlog))], [source])  # before the vehicle is spoken to
    origin_opt = parse_origin_option(origin) if origin is not None else None
    result = load_shot_or_plan(source, origin=origin_opt, vehicle=vehicle, origin_for=f"{source}: fly",
                               terrain=terrain)
    for w in result.warnings:  # a shot planned here; a plan file's were said when it was planned
        warn(source, w)
    for text in result.notes:
        note(source, text)

    if dry_run:
        if firmware == "auto":
            err("dry run: no vehicle to ask, assuming ArduPilot (use --firmware px4 for PX4)")
        prepared = prepare(result, options, "ardupilot" if firmware == "auto" else firmware)
        report = _report(result, prepared, options, dry_run=True)
        report["would_send"] = _would_send(result, prepared, options)
        _print(report, json_out)
        _fail_on_checks(prepared, ResultError)
        return 0

    from wyfiwyg_cli.mavlink.link import connect as open_link

    ready_deadline = clock.monotonic() + ready_timeout
    link = open_link(connect, baud=baud, timeout=ready_timeout)
    with contextlib.ExitStack() as stack:
        stack.callback(link.close)
        if tlog is not None:
            from wyfiwyg_cli.base.fileio import growing_file

            link.record(stack.enter_context(growing_file(tlog)))
            stack.callback(err, f"wrote {tlog}")
        ask = None if not arm or yes else (f"Arm the vehicle on {connect} and "
                                           f"{'start the mission' if mode == 'mission' else 'take off'}?")
        report = _fly(link, result, options, firmware, ask, json_out, ready_deadline, ready_timeout)
    if json_out:
        out_json(report)
    else:
        _print_result(report)
    return 0


def _fly(link, result, options, firmware: str, ask: str | None, json_out: bool, ready_deadline: float,
         ready_timeout: float) -> dict:
    """Survey, preflight, confirm (`ask` is the question, None for no prompt), then fly."""
    from wyfiwyg_cli.base.errors import ResultError, WyfiwygError
    from wyfiwyg_cli.mavlink.flight import execute, prepare
    from wyfiwyg_cli.mavlink.onboard import enable_scripting, wants_scripting
    from wyfiwyg_cli.mavlink.state import in_failsafe, survey
    from wyfiwyg_cli.mavlink.terrain import load_on_vehicle, serve

    if firmware != "auto" and link.firmware != firmware:
        raise WyfiwygError(f"--firmware {firmware}, but the vehicle's heartbeat says {link.firmware}")
    if link.firmware not in ("ardupilot", "px4"):
        raise WyfiwygError("the vehicle's autopilot is neither ArduPilot nor PX4: not flying it")
    from wyfiwyg_cli.mavlink import params

    record = options.param_record or params.default_record_path()
    restored = params.restore(link, record)
    if restored:
        err(f"restored parameters an earlier flight left changed ({record}): "
            + ", ".join(f"{k} = {v:g}" for k, v in restored.items()))
    if in_failsafe(link) and params.pending(link, record):
        err(f"the vehicle is in a failsafe: parameters an earlier flight changed stay as they are until it "
            f"has ended ({record})")
    terrain = serve(link, result.shot)  # the vehicle asks for its ground from now on, the whole flight
    info = survey(link, result.shot.origin, ready_deadline=ready_deadline, on_wait=_Waiting(ready_timeout),
                  arming=options.arm)
    enabled = {}
    if wants_scripting(options, link, info):
        err("the vehicle does not run Lua scripts (SCR_ENABLE 0), which a mission played on board needs: "
            "setting SCR_ENABLE 1 for this flight (restored after it) and rebooting the autopilot "
            "(--waypoints flies a waypoint mission instead)")
        enabled = enable_scripting(link, record, ready_timeout)
        if terrain is not None:
            terrain.start()  # a rebooted vehicle has forgotten the stream it was asked for
        info = survey(link, result.shot.origin, ready_deadline=clock.monotonic() + ready_timeout,
                      on_wait=_Waiting(ready_timeout), arming=options.arm)
    prepared = prepare(result, options, link.firmware, info)
    if not prepared.failed:
        loaded = load_on_vehicle(link, terrain, result.shot, prepared, info, options.end, ready_timeout)
        if loaded is not None:
            prepared.checks.append(loaded)
    report = _report(result, prepared, options, dry_run=False)
    if prepared.failed:
        _print(report, json_out)
        _fail_on_checks(prepared, ResultError)
    if not json_out:
        _print_checks(report["checks"])
    if ask is not None and not _confirm(ask):
        raise WyfiwygError("arming not confirmed: nothing was sent")
    report.update(execute(link, result, prepared, options, info, progress=_progress, on_hold=_held, on_note=err))
    if terrain is not None:
        report["terrain_blocks_sent"] = terrain.sent
    if enabled:
        report["params_set"] = {**{k: list(v) for k, v in enabled.items()}, **report.get("params_set", {})}
    if report.get("fence_enabled") is False:
        warn(result.shot.file, "the fence is uploaded but FENCE_ENABLE is 0: the vehicle enforces it only "
             "once it is enabled")
    return report


def _confirm(question: str) -> bool:
    import sys

    from wyfiwyg_cli.base.errors import InputError

    if not is_terminal(sys.stdin):
        # Scripts and CI never get a prompt: they must say --yes.
        raise InputError("--arm without --yes: no terminal to confirm at; pass --yes to arm without asking")
    try:
        return typer.confirm(question, default=False, err=True)
    except typer.Abort:  # end of input or Ctrl-C at the prompt: a no
        return False


def _report(result, prepared, options, dry_run: bool) -> dict:
    return {"file": str(result.shot.file), "name": result.shot.name, "mode": options.mode,
            "firmware": prepared.firmware, "dry_run": dry_run,
            "checks": [c.as_dict() for c in prepared.checks],
            "duration_s": round(prepared.setpoints.duration, 3),
            "shot_s": round(prepared.setpoints.phase_duration("shot"), 3),
            **({"predicted": prepared.prediction.as_dict()} if prepared.prediction is not None else {})}


def _would_send(result, prepared, options) -> dict:
    from wyfiwyg_cli.export.mavlink_items import describe
    from wyfiwyg_cli.mavlink.fence import altitude_params, fence_items
    from wyfiwyg_cli.mavlink.flight import setpoint_rows

    sent: dict = {}
    if options.mode == "mission":
        sent["mission"] = [describe(item) for item in prepared.items]
        wp = prepared.waypoint_plan
        sent["waypoints"] = len(wp.waypoints)
        sent["max_deviation_m"] = round(wp.max_deviation_m, 3)
        sent["max_deviation_deg"] = round(wp.max_deviation_deg, 3)
        if prepared.onboard is not None:
            from wyfiwyg_cli.export.ardupilot_script import DATA_NAME, SCRIPT_NAME

            shot = prepared.onboard
            sent["onboard_files"] = {SCRIPT_NAME: "the script shipped with wyfiwyg",
                                     DATA_NAME: f"{len(shot.setpoints.t)} setpoints, {len(shot.data)} bytes, "
                                                f"tag {shot.tag}"}
    else:
        sp = prepared.setpoints
        sent["setpoints"] = len(sp.t)
        sent["rate_hz"] = options.rate_hz
        sent["message"] = ("SET_POSITION_TARGET_LOCAL_NED type_mask 0 (position, velocity, acceleration, yaw, "
                           "yaw rate) + GIMBAL_MANAGER_SET_PITCHYAW")
        sent["samples"] = setpoint_rows(sp, result.shot.origin)
    if options.fence:
        sent["fence"] = [describe(item) for item in fence_items(result.shot.limits, result.shot.origin,
                                                                 prepared.excluded)]
        if prepared.fence_notes:
            sent["fence_skipped"] = prepared.fence_notes
        sent["fence_params"] = altitude_params(result.shot.limits, prepared.firmware)
    return sent


def _fail_on_checks(prepared, error) -> None:
    failed = prepared.failed
    if failed:
        raise error(f"preflight: {len(failed)} check(s) failed; nothing was sent",
                    [f"preflight failed: {c.name}: {c.detail}" for c in failed] + ["nothing was sent"])


def _print(report: dict, json_out: bool) -> None:
    if json_out:
        out_json(report)
        return
    _print_checks(report["checks"])
    sent = report.get("would_send")
    if sent is None:
        return
    out(f"would send ({report['mode']}, {report['firmware']}, dry run):")
    if "mission" in sent:
        out(f"  {len(sent['mission'])} mission items ({sent['waypoints']} waypoints, deviation up to "
            f"{sent['max_deviation_m']:.2f} m, {sent['max_deviation_deg']:.2f} deg)")
        for seq, line in enumerate(sent["mission"]):
            out(f"  {seq:3d} {line}")
    else:
        out(f"  {sent['setpoints']} setpoints at {sent['rate_hz']:g} Hz ({report['duration_s']:.1f} s): "
            f"{sent['message']}")
        out("      t  phase      lat           lon            alt  vN    vE    vD    yaw    pitch")
        for r in sent["samples"]:
            out(f"  {r['t_s']:5.1f}  {r['phase']:<9} {r['lat']:.8f}  {r['lon']:.8f}  {r['alt_rel_m']:5.1f} "
                f"{r['v_north_mps']:5.1f} {r['v_east_mps']:5.1f} {r['v_down_mps']:5.1f} {r['yaw_deg']:6.1f} "
                f"{r['gimbal_pitch_deg']:6.1f}")
    for seq, line in enumerate(sent.get("fence", [])):
        out(f"  fence {seq:3d} {line}")
    for line in sent.get("fence_skipped", []):
        out(f"  fence: {line}")
    for name, value in sent.get("fence_params", {}).items():
        out(f"  param {name} = {value:g}")


def _print_checks(checks: list[dict]) -> None:
    out("preflight:")
    for c in checks:
        out(f"  {c['status']:<8} {c['name']:<18} {c['detail']}")


def _print_result(report: dict) -> None:
    keys = [k for k in report if k not in ("checks", "file", "name", "dry_run")]
    width = max(len(k) for k in keys)
    for key in keys:
        out(f"{key:<{width}}  {report[key]}")


def _progress(t: float, total: float, phase: str, distance) -> None:
    dist = "-" if distance is None else f"{distance:.2f} m"
    line = f"t {t:6.1f} / {total:.1f} s  {phase:<8}  distance to plan {dist}"
    if is_terminal():
        typer.echo("\r" + line, err=True, nl=False)
    else:
        err(line)


class _Waiting:
    """Says what the vehicle has not reported yet, when that changes and every few seconds."""

    EVERY_S = 5.0

    def __init__(self, timeout: float):
        self.timeout = timeout
        self.said: tuple = ()
        self.said_at = -self.EVERY_S

    def __call__(self, missing: tuple, waited: float) -> None:
        from wyfiwyg_cli.mavlink.state import READY_PARTS

        if missing == self.said and waited - self.said_at < self.EVERY_S:
            return
        self.said, self.said_at = missing, waited
        err(f"waiting for the vehicle ({waited:.0f} s of {self.timeout:g}): "
            f"{', '.join(READY_PARTS[k] for k in missing)}")


def _held(what: str) -> None:
    err(f"\nabort: {what}" if is_terminal() else f"abort: {what}")
