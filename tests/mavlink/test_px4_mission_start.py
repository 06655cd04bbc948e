"""A mission mode the vehicle never shows: the error says what it showed instead."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from wyfiwyg_cli.base.errors import LinkError
from wyfiwyg_cli.mavlink.watch import watch_mission


class _StuckInHold:
    """A PX4 that acknowledged MISSION but whose heartbeats say HOLD (4/3), with a status text."""

    firmware = "px4"

    def __init__(self):
        self.heartbeat = SimpleNamespace(custom_mode=(4 << 16) | (3 << 24))
        self.latest = {"STATUSTEXT": SimpleNamespace(text="Mission rejected: too far\t")}
        self.received = {}
        self.last_heartbeat = float("inf")

    def recv(self, kind, timeout):
        return None

    def send_gcs_heartbeat(self):
        pass


def test_not_entering_mission_names_the_mode_and_the_status_text(monkeypatch):
    from wyfiwyg_cli.base import clock

    now = [0.0]

    def tick():
        now[0] += 0.5
        return now[0]

    monkeypatch.setattr(clock, "monotonic", tick)
    with pytest.raises(LinkError, match=r"did not enter MISSION .*in HOLD; it said: Mission rejected: too far\)"):
        watch_mission(_StuckInHold(), None, None, 3, 10.0, 5.0, 3.0)


def test_mission_waits_for_px4_to_check_the_upload_and_reads_its_second_answer(tmp_path):
    """PX4 SITL answered a MISSION commanded before it had checked the mission ACCEPTED and then
    TEMPORARILY_REJECTED; fly waits for the checked mission, and tries again while PX4 says not yet."""
    import json

    from tests.mav_peer import PX4, Faults, Peer
    from tests.mavlink.test_fly import run, shot_text

    shot_file = tmp_path / "tiny.yaml"
    shot_file.write_text(shot_text())
    with Peer(PX4, Faults(mission_check_s=4.0)) as peer:  # longer than the wait: the retries must do it
        r = run(shot_file, "--connect", peer.url, "--json", "--arm", "--yes")
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["started"]
    modes = [c.msg for c in peer.commands if c.msg.command == 176]
    assert len(modes) >= 2  # refused at first, then entered
    with Peer(PX4, Faults(mission_check_s=1.0)) as peer:  # within the wait: MISSION only once it is checked
        r = run(shot_file, "--connect", peer.url, "--json", "--arm", "--yes")
        checked = peer.mission_checked_at
    assert r.exit_code == 0, r.stderr
    missions = [c for c in peer.commands if c.msg.command == 176 and c.msg.param3 == 4]
    assert checked is None and missions  # reported checked (MISSION_CURRENT sent) before MISSION was asked
    assert len(missions) <= 2  # and once more at most: PX4 refuses MISSION for ~0.1 s after arming
