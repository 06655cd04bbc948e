"""The MAVLink mission protocol, GCS side: upload, download, read-back comparison.

Timeouts and retries follow the mission service spec (1500 ms default, 250 ms per item, at most 5
retries; a timeout is not an error, any NACK cancels). Vehicles that ask with the deprecated
MISSION_REQUEST (ArduCopter does, during uploads) are answered with MISSION_ITEM_INT all the same.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from wyfiwyg_cli.base import clock
from wyfiwyg_cli.base.errors import LinkError
from wyfiwyg_cli.mission.items import FRAME_GLOBAL, FRAME_GLOBAL_RELATIVE_ALT, FRAME_MISSION, MissionItem

MISSION = 0
FENCE = 1
TYPE_NAMES = {MISSION: "mission", FENCE: "fence"}
CMD_NAV_WAYPOINT = 16
CMD_NAV_TAKEOFF = 22
# AP_Mission keeps only param1 of these (hold seconds, minimum pitch): the rest reads back as 0.
_AP_PARAM1_ONLY = (CMD_NAV_WAYPOINT, CMD_NAV_TAKEOFF)
# (command, param index) holding a heading in degrees: PX4 stores it as wrap_2pi(radians), so 360 reads
# back as 0 and -10 as 350.
_YAW_PARAMS = {(16, 3), (21, 3), (22, 3), (115, 0)}
OPERATION_CANCELLED = 15  # MAV_MISSION_RESULT
INVALID_SEQUENCE = 13

# float-message frame ids (MissionItem) <-> the _INT ids sent in MISSION_ITEM_INT
_TO_INT_FRAME = {FRAME_GLOBAL: 5, FRAME_GLOBAL_RELATIVE_ALT: 6, 10: 11}
_FROM_INT_FRAME = {v: k for k, v in _TO_INT_FRAME.items()}


@dataclass(frozen=True)
class Timeouts:
    default: float = 1.5
    item: float = 0.25
    retries: int = 5


def mission_result_words(code: int) -> str:
    from wyfiwyg_cli.mavlink.link import mavutil

    entry = mavutil().mavlink.enums["MAV_MISSION_RESULT"].get(code)
    if entry is None:
        return f"unknown result {code}"
    return f"{entry.name} ({entry.description.rstrip('.').lower()})"


def _send_item(link, item: MissionItem, seq: int, mission_type: int) -> None:
    frame = _TO_INT_FRAME.get(item.frame, item.frame)
    # A command's own x and y (NAV_SCRIPT_TIME's arg3 and arg4) are integers as they are.
    scale = 1e7 if item.is_positional else 1
    x, y = round(item.x * scale), round(item.y * scale)
    link.mav.mission_item_int_send(
        link.target_system, link.target_component, seq, frame, item.command, 0, int(item.autocontinue),
        *(float(p) for p in item.params), x, y, float(item.z), mission_type)


def _item_from_msg(msg) -> MissionItem:
    is_int = msg.get_type() == "MISSION_ITEM_INT"
    frame = _FROM_INT_FRAME.get(msg.frame, msg.frame)
    scale = 1e-7 if is_int and frame != FRAME_MISSION else 1.0
    params = (msg.param1, msg.param2, msg.param3, msg.param4)
    return MissionItem(command=msg.command, frame=frame, params=params, x=msg.x * scale, y=msg.y * scale,
                       z=msg.z, autocontinue=bool(msg.autocontinue))


def _cancel(link, mission_type: int) -> None:
    """Giving up: tell the vehicle, so it returns to idle now rather than after its own timeouts."""
    link.mav.mission_ack_send(link.target_system, link.target_component, OPERATION_CANCELLED, mission_type)


def upload(link, items: list[MissionItem], mission_type: int = MISSION,
           timeouts: Timeouts = Timeouts()) -> None:
    """Send `items` (seq 0 first, exactly as the vehicle should store them) and wait for the ACK.
    Raises LinkError with the vehicle's reason in words on a NACK, or after the retries run out."""
    kind = TYPE_NAMES.get(mission_type, str(mission_type))
    count = len(items)
    requests = {"MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"}

    def ours(msg) -> bool:
        return getattr(msg, "mission_type", 0) == mission_type

    def resend_last(last_seq: int) -> None:
        if last_seq < 0:
            link.mav.mission_count_send(link.target_system, link.target_component, count, mission_type)
        else:
            _send_item(link, items[last_seq], last_seq, mission_type)

    link.send_gcs_heartbeat(force=True)
    last_sent = -1  # -1: MISSION_COUNT
    answered: set[int] = set()
    resend_last(last_sent)
    retries = 0
    while True:
        wait = timeouts.default if last_sent < 0 else timeouts.item
        msg = link.recv(requests, wait, condition=ours)
        if msg is None:
            retries += 1
            if retries > timeouts.retries:
                _cancel(link, mission_type)
                step = "MISSION_COUNT" if last_sent < 0 else f"item {last_sent}"
                raise LinkError(f"{kind} upload: no answer to {step} after {timeouts.retries} retries; "
                                "the vehicle may be busy or the link one-way (nothing was confirmed)")
            resend_last(last_sent)
            continue
        if msg.get_type() == "MISSION_ACK":
            if msg.type == INVALID_SEQUENCE:
                # ArduPilot's answer to a duplicate item (sent twice for a duplicated request); it keeps
                # requesting the item it wants, so this is no refusal.
                continue
            if msg.type == 0:
                if len(answered) < count:
                    raise LinkError(f"{kind} upload: the vehicle accepted after only {len(answered)} of "
                                    f"{count} items")
                return
            raise LinkError(f"{kind} upload refused by the vehicle at item {max(last_sent, 0)} of {count}: "
                            f"{mission_result_words(msg.type)}")
        seq = msg.seq
        if not 0 <= seq < count:
            # A request outside the mission is a vehicle fault; the spec's answer is to cancel.
            link.mav.mission_ack_send(link.target_system, link.target_component, INVALID_SEQUENCE, mission_type)
            raise LinkError(f"{kind} upload: the vehicle asked for item {seq} of a {count}-item mission")
        _send_item(link, items[seq], seq, mission_type)
        last_sent = seq
        answered.add(seq)
        retries = 0


def download(link, mission_type: int = MISSION, timeouts: Timeouts = Timeouts()) -> list[MissionItem]:
    """Read the vehicle's stored items (seq 0 first). Raises LinkError after the retries."""
    kind = TYPE_NAMES.get(mission_type, str(mission_type))

    def ours(msg) -> bool:
        return getattr(msg, "mission_type", 0) == mission_type

    def answer(msg) -> bool:
        # A late duplicate ACCEPTED from the upload before is not an answer to this request.
        return ours(msg) and not (msg.get_type() == "MISSION_ACK" and msg.type == 0)

    count_msg = None
    for _ in range(timeouts.retries + 1):
        link.mav.mission_request_list_send(link.target_system, link.target_component, mission_type)
        count_msg = link.recv({"MISSION_COUNT", "MISSION_ACK"}, timeouts.default, condition=answer)
        if count_msg is not None:
            break
    if count_msg is None:
        raise LinkError(f"{kind} download: no MISSION_COUNT after {timeouts.retries} retries")
    if count_msg.get_type() == "MISSION_ACK":
        raise LinkError(f"{kind} download refused: {mission_result_words(count_msg.type)}")
    items: list[MissionItem] = []
    for seq in range(count_msg.count):
        for _attempt in range(timeouts.retries + 1):
            link.mav.mission_request_int_send(link.target_system, link.target_component, seq, mission_type)
            msg = link.recv({"MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK"}, timeouts.item,
                            condition=lambda m, s=seq: answer(m) and getattr(m, "seq", s) == s)
            if msg is not None:
                break
        else:
            _cancel(link, mission_type)
            raise LinkError(f"{kind} download: no item {seq} after {timeouts.retries} retries")
        if msg.get_type() == "MISSION_ACK":
            raise LinkError(f"{kind} download cancelled by the vehicle: {mission_result_words(msg.type)}")
        items.append(_item_from_msg(msg))
    link.mav.mission_ack_send(link.target_system, link.target_component, 0, mission_type)
    return items


def _same(a: float, b: float, tol: float, nan_is_zero: bool = False) -> bool:
    if math.isnan(a) or math.isnan(b):
        other = b if math.isnan(a) else a
        return math.isnan(other) or (nan_is_zero and other == 0.0)
    return abs(a - b) <= tol


def _same_heading(a: float, b: float, tol: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs((a - b + 180.0) % 360.0 - 180.0) <= tol


def compare(sent: list[MissionItem], stored: list[MissionItem], firmware: str,
            mission_type: int = MISSION) -> list[str]:
    """Differences between what was sent and what the vehicle stores, after the normalisations a
    vehicle is allowed: float32 rounding of params, 1e-7 degree positions, ArduPilot's real home at
    seq 0 of a mission, its frame 0 for non-positional items, its unstored NAV_WAYPOINT and NAV_TAKEOFF
    param2-4, its integer storage of some params (waypoint hold seconds, gimbal angles and rates; NaN
    stored as 0), headings stored modulo 360, and a fence item's autocontinue, which it does not store
    (MissionItemProtocol_Fence reads back 0)."""
    ardupilot = firmware == "ardupilot"
    fence = mission_type == FENCE
    param_tol = 1.0 if ardupilot else 0.0
    problems = []
    if len(sent) != len(stored):
        return [f"the vehicle stores {len(stored)} items, {len(sent)} were sent"]
    for seq, (a, b) in enumerate(zip(sent, stored, strict=True)):
        if ardupilot and seq == 0 and not fence:
            continue
        diffs = []
        if a.command != b.command:
            diffs.append(f"command {a.command} -> {b.command}")
        do_frame_zeroed = ardupilot and a.frame == FRAME_MISSION and b.frame == FRAME_GLOBAL
        if a.frame != b.frame and not do_frame_zeroed:
            diffs.append(f"frame {a.frame} -> {b.frame}")
        for i, (pa, pb) in enumerate(zip(a.params, b.params, strict=True)):
            if ardupilot and a.command in _AP_PARAM1_ONLY and i > 0:
                continue
            tol = max(param_tol, 1e-6 * abs(float(pa)))  # float32 on the wire
            if (a.command, i) in _YAW_PARAMS and _same_heading(float(pa), float(pb), max(tol, 1e-4)):
                continue
            if not _same(float(pa), float(pb), tol, ardupilot):
                diffs.append(f"param{i + 1} {pa:g} -> {pb:g}")
        if a.is_positional:
            if abs(a.x - b.x) > 1.5e-7 or abs(a.y - b.y) > 1.5e-7:
                diffs.append(f"position {a.x:.7f},{a.y:.7f} -> {b.x:.7f},{b.y:.7f}")
            if not _same(a.z, b.z, 0.01):  # ArduPilot stores centimetres
                diffs.append(f"altitude {a.z:g} -> {b.z:g}")
        else:
            # ArduPilot reads a command back in frame 0, which our reader scales as degrees.
            bx, by = (b.x * 1e7, b.y * 1e7) if do_frame_zeroed else (b.x, b.y)
            if (round(a.x), round(a.y)) != (round(bx), round(by)):
                diffs.append(f"x, y {a.x:g}, {a.y:g} -> {bx:g}, {by:g}")
        if a.autocontinue != b.autocontinue and not (ardupilot and fence):
            diffs.append("autocontinue")
        if diffs:
            problems.append(f"item {seq}: " + ", ".join(diffs))
    return problems


def upload_verified(link, items: list[MissionItem], mission_type: int = MISSION,
                    timeouts: Timeouts = Timeouts()) -> float:
    """Upload, read back and compare; returns the seconds it took. Raises LinkError on any mismatch."""
    start = clock.monotonic()
    upload(link, items, mission_type, timeouts)
    stored = download(link, mission_type, timeouts)
    problems = compare(items, stored, link.firmware, mission_type)
    if problems:
        kind = TYPE_NAMES.get(mission_type, str(mission_type))
        raise LinkError(f"{kind} read back differs from what was sent", problems=[
            f"{kind} read back differs from what was sent:", *problems])
    return clock.monotonic() - start
