"""Putting a shot on an ArduPilot vehicle for its mission to play on board (export/ardupilot_script.py).

The script and the setpoints are written to the scripts folder by MAVLink FTP (pymavlink's MAVFTP),
each read back and compared. Then the vehicle's scripts are restarted
(MAV_CMD_SCRIPTING), so that the new script runs and reads the new file. `fly` waits until the script
says it holds this shot: the setpoint file's tag, in a STATUSTEXT. The scripts folder is /APM/scripts
on a board's SD card; SITL uses ./scripts beside it, which MAVFTP calls /scripts.
"""

from __future__ import annotations

import io

from wyfiwyg_cli.base import clock
from wyfiwyg_cli.base.errors import LinkError

SCRIPT_DIRS = ("/APM/scripts", "/scripts")
MAV_CMD_SCRIPTING = 42701
MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN = 246
REBOOT_QUIET_S = 3.0  # after the reboot's ACK: the autopilot is gone before it is asked again
SCRIPTING_CMD_STOP_AND_RESTART = 3
FTP_TIMEOUT_S = 30.0
READY_TIMEOUT_S = 15.0
FTP_ATTEMPTS, FTP_RETRY_S = 3, 1.0
FTP_SETTINGS = {"write_size": 239, "write_qsize": 20, "burst_read_size": 239, "idle_detection_time": 1.5}


def _ftp(link):
    from pymavlink.mavftp import MAVFTP

    ftp = MAVFTP(link.conn, link.target_system, link.target_component)
    # Whole payloads, more of them in flight, and a shorter quiet spell to call a transfer done: on SITL
    # 100 kB then take 4 s to write instead of 7, and each step 1 s less.
    for name, value in FTP_SETTINGS.items():
        setattr(ftp.ftp_settings, name, value)
    return ftp


def _scripts_dir(ftp) -> str:
    for folder in SCRIPT_DIRS:
        if ftp.cmd_list([folder]).error_code == 0:
            return folder
    raise LinkError("the vehicle has no scripts folder (/APM/scripts): is SCR_ENABLE 1 and was the vehicle "
                    "rebooted since, with an SD card in?")


def _put(link, path: str, data: bytes) -> None:
    """Write `data` to `path` and read it back: what the vehicle holds is what was sent. MAVFTP's
    sessions race now and then (a read opened while the write's session is still closing is refused),
    so a failed round is tried again, each with a fresh client."""
    problem = ""
    for _ in range(FTP_ATTEMPTS):
        ftp = _ftp(link)
        ret = ftp.cmd_put([path.rsplit("/", 1)[-1], path], fh=io.BytesIO(data))
        if ret.error_code == 0:
            ret = ftp.process_ftp_reply("CreateFile", timeout=FTP_TIMEOUT_S)
        if ret.error_code != 0:
            problem = f"could not write it ({ret.operation_name}: {getattr(ret.error_code, 'name', ret.error_code)})"
            clock.sleep(FTP_RETRY_S)
            continue
        back = _ftp(link).read(path, len(data))
        if back is not None and bytes(back) == data:
            return
        problem = f"read back {'nothing' if back is None else f'{len(back)} bytes that differ'} of {len(data)}"
        clock.sleep(FTP_RETRY_S)
    raise LinkError(f"{path} on the vehicle by MAVLink FTP: {problem}, {FTP_ATTEMPTS} times")


def load(link, files: dict[str, str], tag: str, timeout_s: float = READY_TIMEOUT_S) -> dict:
    """Write `files` (name -> text) to the vehicle's scripts folder, restart its scripts and wait for
    ours to report `tag` ready (the script says so only once the file checks out against its tag).
    Raises LinkError naming what failed. Returns what was done."""
    started = clock.monotonic()
    ftp = _ftp(link)
    folder = _scripts_dir(ftp)
    size = 0
    for name, text in files.items():
        data = text.encode("utf-8")
        _put(link, f"{folder}/{name}", data)
        size += len(data)
    link.require(MAV_CMD_SCRIPTING, (SCRIPTING_CMD_STOP_AND_RESTART,), what="restarting the vehicle's scripts")
    said: list[str] = []
    ready = f"shot {tag} ready"

    def ours(msg) -> bool:
        text = msg.text.rstrip("\x00")
        if text.startswith("wyfiwyg:"):
            said.append(text)
            return ready in text or "no shot" in text
        return False

    msg = link.recv("STATUSTEXT", timeout_s, condition=ours)
    if msg is not None and "no shot" in msg.text:
        raise LinkError(f"the vehicle's script refuses the setpoints it was sent ({said[-1]}): not flying")
    if msg is None or ready not in msg.text:
        heard = f" (it said: {said[-1]})" if said else ""
        raise LinkError(f"the vehicle's script did not report shot {tag} within {timeout_s:g} s of restarting "
                        f"its scripts{heard}: scripting may need SCR_ENABLE 1 and a reboot, or more memory "
                        f"(SCR_HEAP_SIZE)")
    return {"onboard_folder": folder, "onboard_bytes": size, "onboard_tag": tag,
            "onboard_load_s": round(clock.monotonic() - started, 3)}


def wants_scripting(options, link, info) -> bool:
    """An ArduPilot mission to be played on board, on a vehicle whose firmware has scripting but does
    not run it (SCR_ENABLE 0), disarmed (a reboot is possible)."""
    from wyfiwyg_cli.export.ardupilot_script import SCRIPTING_PARAM

    return (options.mode == "mission" and options.onboard and link.firmware == "ardupilot"
            and info.capabilities.get(SCRIPTING_PARAM) == 0.0 and not link.armed)


def enable_scripting(link, record, timeout_s: float) -> dict[str, tuple[float, float]]:
    """SCR_ENABLE 1 (recorded first, restored after the flight: params.apply), then a reboot, which is
    when ArduPilot reads it, and the link opened again. Returns what changed."""
    from wyfiwyg_cli.export.ardupilot_script import SCRIPTING_PARAM
    from wyfiwyg_cli.mavlink import params

    changed = params.apply(link, {SCRIPTING_PARAM: 1.0}, record)
    link.require(MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, (1,), what="rebooting the autopilot")
    clock.sleep(REBOOT_QUIET_S)
    link.reopen(timeout_s)
    return changed
