"""The Lua script that plays a shot on board an ArduCopter (export/lua/wyfiwyg_shot.lua), run in Lua 5.3
(ArduPilot's version, through lupa) with stand-ins for the bindings it calls: vehicle, mount, gcs,
millis and Vector3f. SITL flies it for real (tests/sitl); here its clock, its reading of the setpoint
file and its hand-over of the item are checked on every run."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import planned
from wyfiwyg_cli.base.geo import Origin, enu_to_geodetic
from wyfiwyg_cli.base.projection import to_north_east
from wyfiwyg_cli.export.ardupilot_script import DATA_NAME, check_s, checksum, data_text, script_text, tag_words
from wyfiwyg_cli.mavlink.state import VehicleFrame
from wyfiwyg_cli.mission import legs

lupa = pytest.importorskip("lupa.lua53")


# The vehicle's EKF origin, 30 m north and 20 m east of the shot's origin, 4 m above it.
EKF_OFFSET_ENU = (20.0, 30.0, 4.0)
VM_INSTRUCTIONS = 10000  # ArduPilot's SCR_VM_I_COUNT default


def ekf_frame(origin) -> VehicleFrame:
    lat, lon, alt = enu_to_geodetic(np.array(EKF_OFFSET_ENU), origin)
    return VehicleFrame(origin, Origin(float(lat), float(lon), float(alt)), np.zeros(3), "ardupilot", "EKF origin")


class Location:
    """ArduPilot's Location, as far as the script uses it: get_vector_from_origin_NEU_cm with
    ArduPilot's own math (projection.py's, which stream mode uses too)."""

    def __init__(self, ekf):
        self.ekf, self.lat_e7, self.lng_e7, self.alt_cm = ekf, 0, 0, 0

    def lat(self, v):
        self.lat_e7 = v

    def lng(self, v):
        self.lng_e7 = v

    def alt(self, v):
        self.alt_cm = v

    def get_vector_from_origin_NEU_cm(self):  # noqa: N802
        ne = to_north_east(self.lat_e7 * 1e-7, self.lng_e7 * 1e-7, self.ekf.lat, self.ekf.lon, "ardupilot")
        return Vec(100 * ne[0], 100 * ne[1], self.alt_cm - 100 * self.ekf.alt)


class Ahrs:
    """Where the vehicle is (NED m from the EKF origin): `here`, or None for an AHRS without a position."""

    def __init__(self, clock, here):
        self.clock, self.here = clock, here

    def get_relative_position_NED_origin(self):  # noqa: N802
        return None if self.here is None else Vec(*self.here)


class Vec:
    def __init__(self, x, y, z):
        self._v = (float(x), float(y), float(z))

    def x(self):
        return self._v[0]

    def y(self):
        return self._v[1]

    def z(self):
        return self._v[2]


class Vehicle:
    """AUTO with a NAV_SCRIPT_TIME item current from `item_at` (ms) until the script says it is done.
    (lupa passes a Python object's `vehicle:method()` calls without the object.)"""

    def __init__(self, clock, tag: str, item_at: float = 500.0):
        self.clock, self.item_at, self.args = clock, item_at, tag_words(tag)
        self.targets: list[tuple] = []
        self.done_at: float | None = None

    def nav_script_time(self):
        if self.clock[0] < self.item_at or self.done_at is not None:
            return None
        return 7, 1, 0.0, 0.0, *self.args

    def nav_script_time_done(self, ident):
        assert ident == 7
        self.done_at = self.clock[0]

    def set_target_posvelaccel_NED(self, pos, vel, acc, use_yaw, yaw, use_rate, rate, relative):  # noqa: N802
        self.targets.append((self.clock[0], pos.xyz, vel.xyz, acc.xyz, yaw, rate))
        return True


def run_script(tmp_path, monkeypatch, data: str | None, until_ms: float, ekf=None, item_tag: str = "0badf00d",
               here=None, item_at: float = 500.0):
    """Load the script as ArduPilot does (its chunk returns the first update and its delay), then
    call updates on their own schedule, the mission's NAV_SCRIPT_TIME current from `item_at` (ms).
    Returns (vehicle, mount angles, texts)."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "scripts").mkdir(exist_ok=True)
    if data is not None:
        (tmp_path / "scripts" / DATA_NAME).write_text(data)
    lua = lupa.LuaRuntime(unpack_returned_tuples=True)  # a binding returns several values, as in C++
    clock = [0.0]
    vehicle, angles, texts = Vehicle(clock, item_tag, item_at), [], []
    g = lua.globals()
    lua.execute("""
        Vector3f = function()
            local v = { xyz = {0, 0, 0} }
            function v:x(a) self.xyz[1] = a end
            function v:y(a) self.xyz[2] = a end
            function v:z(a) self.xyz[3] = a end
            return v
        end
    """)
    g.vehicle = vehicle
    g.Location = lambda: Location(ekf)
    g.ahrs = Ahrs(clock, here)
    g.mount = lua.table(set_angle_target=lambda _self, inst, roll, pitch, yaw, earth: angles.append(
        (clock[0], pitch, yaw, earth)))
    g.gcs = lua.table(send_text=lambda _self, severity, text: texts.append(text))
    g.millis = lambda: lua.table(tofloat=lambda _self: clock[0])
    # ArduPilot runs each resumption of a script under SCR_VM_I_COUNT VM instructions (10000 unless set)
    # and stops the script for good beyond that: so does this harness.
    budgeted = lua.eval("""function(f, steps, ...)
        debug.sethook(function() error("Exceeded CPU time") end, "", steps)
        local next_update, delay = f(...)
        debug.sethook()
        return next_update, delay
    end""")
    update, delay = budgeted(lua.eval("load")(script_text()), VM_INSTRUCTIONS)
    while clock[0] < until_ms:
        clock[0] += delay
        update, delay = budgeted(update, VM_INSTRUCTIONS)
    return vehicle, angles, texts


def xyz(v) -> np.ndarray:
    return np.array([v[1], v[2], v[3]])


@pytest.fixture(scope="module")
def orbit():
    result = planned("orbit")
    sp = legs.from_trajectory(result.trajectory, 10.0)
    text, tag = data_text(sp, result.shot.origin)
    return sp, text, tag, ekf_frame(result.shot.origin)


def test_the_script_plays_the_setpoints_on_the_autopilot_clock(tmp_path, monkeypatch, orbit):
    sp, text, tag, frame = orbit
    start = frame.to_local_ned(sp.position[0]) + [0.3, -0.2, 0.1]  # settled at the first pose
    item_at = 2000.0
    vehicle, angles, texts = run_script(tmp_path, monkeypatch, text, item_at + 1000 * sp.duration + 3000,
                                        frame.anchor, tag, here=start, item_at=item_at)
    # Ready once it has checked the whole file at boot, 8 rows every 10 ms.
    assert texts[0].startswith(f"wyfiwyg: shot {tag} ready, {len(sp.t)} setpoints")
    assert f"wyfiwyg: shot {tag} started" in texts and f"wyfiwyg: shot {tag} flown" in texts
    # As the item starts it checks the file again (AUTO holds meanwhile), then starts the shot's clock.
    began = vehicle.targets[0][0]
    checking = 1000 * check_s(len(sp.t))
    assert item_at < began < item_at + checking
    # It hands the item back once, after the last setpoint (no later than one update after it).
    assert vehicle.done_at == pytest.approx(began + 1000 * sp.duration, abs=20.0)
    t = np.array([(c - began) / 1000 for c, *_ in vehicle.targets])
    assert t[0] == 0.0 and np.all(np.diff(t) > 0)
    pos = np.array([xyz(p) for _, p, *_ in vehicle.targets])
    vel = np.array([xyz(v) for _, _, v, *_ in vehicle.targets])
    # Between two rows the target is the earlier one moved on by its velocity and acceleration: the
    # plan itself at the update's time, in the vehicle's frame as a stream places it, to a centimetre
    # or so (the rows are 0.1 s apart, the positions a mission item's 1e-7 deg).
    plan = frame.to_local_ned(np.column_stack([np.interp(t, sp.t, sp.position[:, k]) for k in range(3)]))
    assert np.max(np.linalg.norm(pos - plan, axis=1)) < 0.02
    speed = np.linalg.norm(vel, axis=1)
    assert np.max(np.abs(speed - np.interp(t, sp.t, np.linalg.norm(sp.velocity, axis=1)))) < 0.02
    yaw = np.array([y for *_, y, _ in vehicle.targets])
    assert np.all(np.abs(yaw) <= 180.0)
    heading = np.degrees(np.interp(t, sp.t, np.unwrap(sp.yaw)))
    assert np.max(np.abs((yaw - heading + 180) % 360 - 180)) < 0.05
    # The camera, with each target: earth-frame pitch, and its heading in the earth frame too (the
    # body's yaw and the pan), so that the mount pans by what the body trails.
    assert len(angles) == len(vehicle.targets) and all(earth for *_, earth in angles)
    pitch = np.array([p for _, p, _, _ in angles])
    assert np.max(np.abs(pitch - np.degrees(np.interp(t, sp.t, sp.gimbal_pitch_rad)))) < 0.05
    camera = np.array([y for _, _, y, _ in angles])
    want = heading + np.degrees(np.interp(t, sp.t, sp.gimbal_yaw_rad))
    assert np.all(np.abs(camera) <= 180.0) and np.max(np.abs((camera - want + 180) % 360 - 180)) < 0.05
    # Once done it sends nothing more.
    assert max(c for c, *_ in vehicle.targets) <= vehicle.done_at


def test_without_its_file_the_script_says_so_and_ends_the_item(tmp_path, monkeypatch):
    vehicle, angles, texts = run_script(tmp_path, monkeypatch, None, 2000.0)
    assert "no shot to fly" in texts[0]
    assert vehicle.targets == [] and angles == []
    assert vehicle.done_at is not None and vehicle.done_at < 1000.0  # the mission goes on at once


def test_a_damaged_file_is_not_flown(tmp_path, monkeypatch, orbit):
    _, text, _, _ = orbit
    vehicle, _, texts = run_script(tmp_path, monkeypatch, "wyfiwyg-setpoints 9 " + text.split(" ", 2)[2], 2000.0)
    assert "no shot to fly" in texts[0] and vehicle.targets == [] and vehicle.done_at is not None


def test_the_setpoint_file_holds_the_plan_in_wgs84(orbit):
    sp, text, tag, frame = orbit
    header, *rows = text.splitlines()
    peak = np.ceil(10 * np.max(np.linalg.norm(sp.velocity, axis=1))) / 10
    assert header == f"wyfiwyg-setpoints 2 {tag} {len(sp.t)} {sp.duration:.3f} {peak:.1f}"
    # The tag is the checksum of all that follows it, the rest of the header included.
    assert tag == checksum(text.split(" ", 3)[3].encode())
    table = np.array([[float(v) for v in row.split()] for row in rows])
    assert table.shape == (len(sp.t), 14)
    lat, lon, alt = enu_to_geodetic(sp.position, frame.shot_origin)
    assert np.allclose(table[:, 1], lat * 1e7, atol=0.5) and np.allclose(table[:, 2], lon * 1e7, atol=0.5)
    assert np.allclose(table[:, 3], alt * 100, atol=0.5)
    assert np.allclose(table[:, 13], np.degrees(sp.gimbal_yaw_rad), atol=6e-3)


def test_a_mission_for_another_shot_flies_nothing(tmp_path, monkeypatch, orbit):
    _, text, tag, frame = orbit
    vehicle, angles, texts = run_script(tmp_path, monkeypatch, text, 2000.0, frame.anchor, item_tag="12345678")
    assert vehicle.targets == [] and angles == [] and vehicle.done_at is not None
    assert any(f"not for shot {tag}" in t for t in texts)


@pytest.mark.parametrize("tag", ["00000000", "7fff8000", "ffffffff", "8000ffff", "d9b3c8d7"])
def test_the_tag_fits_the_items_two_signed_16_bit_words(tag):
    hi, lo = tag_words(tag)
    assert -32768 <= hi <= 32767 and -32768 <= lo <= 32767
    assert f"{hi & 0xFFFF:04x}{lo & 0xFFFF:04x}" == tag


def test_a_vehicle_away_from_the_shots_start_is_not_flown_there(tmp_path, monkeypatch, orbit):
    sp, text, tag, frame = orbit
    away = frame.to_local_ned(sp.position[0]) + [6.0, 0.0, 0.0]  # a mission resumed elsewhere, say
    vehicle, angles, texts = run_script(tmp_path, monkeypatch, text, 2000.0, frame.anchor, tag, here=away)
    assert vehicle.targets == [] and angles == [] and vehicle.done_at is not None
    assert any("6.0 m from the shot's start" in t for t in texts)


def tampered(text: str, change, retag: bool = False) -> str:
    """`text` with its rows changed by `change` (a list of row lines, header out) and its header kept,
    or, with `retag`, given the tag the changed rows would have (a writer gone wrong, not an edit)."""
    header, *rows = text.splitlines(keepends=True)
    rows = change(rows)
    if not retag:
        return header + "".join(rows)
    first, rest = header.split(" ", 3)[:3], header.split(" ", 3)[3]
    body = rest + "".join(rows)
    return " ".join([*first[:2], checksum(body.encode())]) + " " + body


def refused(tmp_path, monkeypatch, orbit, data: str, item_tag: str | None = None) -> list[str]:
    """Run `data` with the vehicle at the shot's start and the item for the shot's tag: nothing may
    be flown, the item must end, and the vehicle must say why at boot and as the item starts."""
    sp, _, tag, frame = orbit
    item_tag = item_tag or tag
    vehicle, angles, texts = run_script(tmp_path, monkeypatch, data, 4000.0, frame.anchor, item_tag,
                                        here=frame.to_local_ned(sp.position[0]), item_at=2000.0)
    assert vehicle.targets == [] and angles == []
    assert vehicle.done_at is not None and vehicle.done_at < 2000.0 + 1000 * check_s(len(sp.t))
    assert texts[0].startswith(f"wyfiwyg: no shot to fly: {DATA_NAME} "), texts
    assert texts[-1].startswith(f"wyfiwyg: {DATA_NAME} ") and texts[-1].endswith(": not flying it"), texts
    assert not any("ready" in t or "started" in t for t in texts)
    return texts


def with_row(rows, index: int, column: int, change):
    values = rows[index].split(" ")
    values[column] = change(values[column])
    rows[index] = " ".join(values)
    return rows


def test_a_row_moved_5_000_000_on_its_latitude_is_not_flown(tmp_path, monkeypatch, orbit):
    _, text, _, _ = orbit
    data = tampered(text, lambda rows: with_row(rows, 199, 1, lambda v: str(int(v) + 5_000_000)))
    texts = refused(tmp_path, monkeypatch, orbit, data)
    assert all("row 200 leaps 55660 m in 0.10 s" in t for t in (texts[0], texts[-1])), texts


def test_a_leap_is_refused_even_where_the_checksum_is_right(tmp_path, monkeypatch, orbit):
    _, text, _, _ = orbit
    data = tampered(text, lambda rows: with_row(rows, 199, 1, lambda v: str(int(v) + 300)), retag=True)
    tag = data.split(" ", 3)[2]
    texts = refused(tmp_path, monkeypatch, orbit, data, item_tag=tag)  # the mission made for it, too
    assert "row 200 leaps 4 m in 0.10 s (1.0 m at most)" in texts[-1], texts  # from orbit's peak speed (7.1 m/s)


def test_a_truncated_file_is_not_flown(tmp_path, monkeypatch, orbit):
    sp, text, _, _ = orbit
    data = tampered(text, lambda rows: rows[: len(rows) // 3])
    texts = refused(tmp_path, monkeypatch, orbit, data)
    assert f"holds {len(sp.t) // 3} of its {len(sp.t)} setpoints" in texts[-1], texts
    cut = text[: len(text) // 3]  # mid-row
    texts = refused(tmp_path, monkeypatch, orbit, cut)
    assert "is damaged" in texts[-1], texts


def test_two_rows_swapped_are_not_flown(tmp_path, monkeypatch, orbit):
    _, text, _, _ = orbit

    def swap(rows):
        rows[100], rows[300] = rows[300], rows[100]
        return rows

    texts = refused(tmp_path, monkeypatch, orbit, tampered(text, swap))
    assert "row 102 goes back in time (10.10 s after 30.00 s)" in texts[-1], texts


def test_any_other_edit_fails_the_checksum(tmp_path, monkeypatch, orbit):
    _, text, tag, _ = orbit
    data = tampered(text, lambda rows: with_row(rows, 249, 12, lambda v: f"{float(v) + 1:.2f}"))  # camera pitch
    texts = refused(tmp_path, monkeypatch, orbit, data)
    assert f"fails its checksum: it is not shot {tag}" in texts[-1], texts
    # The header's counts are in the checksum too: a duration shortened to match a shortened file fails.
    header, *rows = text.splitlines(keepends=True)
    words = header.split(" ")
    words[3], words[4] = str(len(rows) - 10), rows[-11].split(" ")[0]
    texts = refused(tmp_path, monkeypatch, orbit, " ".join(words) + "".join(rows[:-10]))
    assert "fails its checksum" in texts[-1], texts


class SaidLink:
    """A link whose vehicle's script says `texts` once its scripts restart (onboard.load's view of it)."""

    def __init__(self, texts):
        self.texts = list(texts)

    def require(self, *args, **kwargs):
        pass

    def recv(self, kind, timeout, condition=None):
        from types import SimpleNamespace

        for text in self.texts:
            msg = SimpleNamespace(text=text)
            if condition(msg):
                return msg
        return None


@pytest.mark.parametrize("said", [
    "wyfiwyg: no shot to fly: wyfiwyg_shot.txt fails its checksum: it is not shot 1f95c936",
    "wyfiwyg: no shot to fly: wyfiwyg_shot.txt row 200 leaps 55660 m in 0.10 s (1.1 m at most)",
])
def test_fly_stops_on_the_ground_when_the_script_refuses_its_file(monkeypatch, said):
    from wyfiwyg_cli.base.errors import LinkError
    from wyfiwyg_cli.mavlink import onboard

    monkeypatch.setattr(onboard, "_ftp", lambda link: None)
    monkeypatch.setattr(onboard, "_scripts_dir", lambda ftp: "/APM/scripts")
    monkeypatch.setattr(onboard, "_put", lambda link, path, data: None)
    # A refusal that names the tag is no "ready".
    with pytest.raises(LinkError, match="refuses the setpoints it was sent") as caught:
        onboard.load(SaidLink([said]), {DATA_NAME: "x"}, "1f95c936", 1.0)
    assert said in str(caught.value)
    ready = "wyfiwyg: shot 1f95c936 ready, 492 setpoints, 49.0 s"
    assert onboard.load(SaidLink([ready]), {DATA_NAME: "x"}, "1f95c936", 1.0)["onboard_tag"] == "1f95c936"
