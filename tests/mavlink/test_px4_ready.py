"""fly on PX4 as its SITL showed it behaves (docs/autopilots.md, PX4): readiness waited for by name
(its estimate and its arming checks, which come seconds after its EKF origin, home and a
LOCAL_POSITION_NED), arming refused for now then accepted, every DO_SET_MODE acknowledged twice,
OFFBOARD loss going to RTL unless COM_OBL_RC_ACT says Hold, and Ctrl-C holding at once."""

from __future__ import annotations

import json
import signal
import threading

import pytest

from tests.mav_peer import PX4, PX4_HOLD, PX4_MISSION, PX4_OFFBOARD, PX4_RTL, Faults, Peer
from tests.mavlink.test_fly import EKF, line, run, shot_text
from wyfiwyg_cli.base import clock
from wyfiwyg_cli.base.errors import LinkError
from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.mavlink import params, retry
from wyfiwyg_cli.mavlink.link import connect
from wyfiwyg_cli.mavlink.modes import set_mode
from wyfiwyg_cli.mavlink.state import survey
from wyfiwyg_cli.mavlink.stream import StreamOptions, stream
from wyfiwyg_cli.mission import legs

pytestmark = [pytest.mark.usefixtures("fast_clock"), pytest.mark.timeout(60)]
FAST = StreamOptions(rate_hz=20.0, corridor_m=1000.0, link_timeout_s=1.0)
SETTLING_S = 3.0  # the peer's estimate and checks pass this long after it starts (PX4 SITL: ~4.4 s)


@pytest.fixture(scope="module")
def shot_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("px4") / "tiny.yaml"
    path.write_text(shot_text())
    return path


def test_px4_readiness_waits_for_the_estimate_and_to_arm_for_its_checks():
    with Peer(PX4, estimate_after=SETTLING_S) as peer:
        link = connect(peer.url, timeout=3)
        said = []
        info = survey(link, Origin(*EKF), timeout=10, on_wait=lambda missing, s: said.append(missing), arming=True)
        waited = clock.monotonic() - peer.boot
    assert not info.missing and info.position_enu is not None
    assert waited >= SETTLING_S
    # Its origin, home and a LOCAL_POSITION_NED came at once; the position counts only with the estimate.
    assert said[0] == ("estimate", "position", "checks")
    assert info.needed == ("frame", "home", "estimate", "position", "checks")


def test_px4_not_ready_in_time_fails_preflight_naming_what_it_lacks(shot_file):
    with Peer(PX4, estimate_after=float("inf")) as peer:
        r = run(shot_file, "--connect", peer.url, "--mode", "stream", "--arm", "--yes", "--ready-timeout", "2")
    assert r.exit_code == 3
    assert "waiting for the vehicle" in r.stderr and "a horizontal position estimate (ESTIMATOR_STATUS)" in r.stderr
    assert ("has not reported a horizontal position estimate (ESTIMATOR_STATUS), a local position "
            "(LOCAL_POSITION_NED), its arming checks passing (HEARTBEAT system_status STANDBY); it has reported "
            "its EKF origin (GPS_GLOBAL_ORIGIN), its home (HOME_POSITION)") in r.stderr
    assert not peer.setpoints and 400 not in peer.command_ids()


def test_only_arming_waits_for_the_arming_checks(shot_file):
    with Peer(PX4, checks_after=float("inf")) as peer:
        uploaded = run(shot_file, "--connect", peer.url, "--ready-timeout", "2")
        armed = run(shot_file, "--connect", peer.url, "--arm", "--yes", "--ready-timeout", "2")
    assert uploaded.exit_code == 0, uploaded.stderr
    assert armed.exit_code == 3 and "has not reported its arming checks passing" in armed.stderr
    assert 400 not in peer.command_ids()


def test_fly_right_after_the_vehicle_starts_waits_and_flies(shot_file):
    with Peer(PX4, estimate_after=SETTLING_S) as peer:
        r = run(shot_file, "--connect", peer.url, "--mode", "stream", "--arm", "--yes", "--rate", "20", "--json")
    assert r.exit_code == 0, r.stderr
    arm = next(rec for rec in peer.commands if rec.msg.command == 400)
    assert arm.t - peer.boot >= SETTLING_S and peer.armed
    assert "its arming checks passing" in r.stderr


def test_a_temporarily_rejected_arm_is_tried_again_saying_why():
    with Peer(PX4, estimate_after=2.0) as peer:
        link = connect(peer.url, timeout=3)
        notes = []
        refused = retry.arm(link, notes.append)
        assert peer.armed and refused >= 1
    assert notes[0] == ("arming temporarily rejected (Preflight Fail: heading estimate invalid; Arming denied: "
                        "Resolve system health failures first): trying again (for up to 10 s)")


def test_an_arm_rejected_for_longer_than_the_retries_fails_with_the_reasons():
    with Peer(PX4, estimate_after=float("inf")) as peer:
        link = connect(peer.url, timeout=3)
        with pytest.raises(LinkError, match=r"refused arming after trying for \d+\.\d s: MAV_RESULT_TEMPORARILY_"
                           r"REJECTED.*\(Preflight Fail: heading estimate invalid; Arming denied"):
            retry.arm(link, retry_s=3.0)
        assert not peer.armed


def test_a_duplicate_mode_ack_never_answers_the_next_mode_command():
    """PX4 acknowledges DO_SET_MODE twice, ACCEPTED at once and then its verdict: neither the second ACK
    of OFFBOARD nor the first of HOLD may pass for HOLD's answer, which here is a refusal."""
    with Peer(PX4, faults=Faults(refuse_modes={PX4_HOLD})) as peer:
        link = connect(peer.url, timeout=3)
        set_mode(link, "OFFBOARD")
        peer.wait_until(lambda: peer.acks_sent.count(176) == 2)
        with pytest.raises(LinkError, match="refused the HOLD mode"):
            set_mode(link, "HOLD", retries=0)


def test_the_mission_mode_refused_right_after_arming_is_tried_again(shot_file):
    """PX4 SITL: MISSION 12 ms after the arm got ACCEPTED, then TEMPORARILY_REJECTED ("Switching to
    Mission is currently not available"): its navigator checks the mission again on arming."""
    with Peer(PX4, position=(0.0, 0.0, -10.0)) as peer:
        r = run(shot_file, "--connect", peer.url, "--arm", "--yes", "--json")
    assert r.exit_code == 0, r.stderr
    assert ("the MISSION mode temporarily rejected (Switching to Mission is currently not available): trying "
            "again") in r.stderr
    assert peer.modes().count(PX4_MISSION) >= 2 and json.loads(r.stdout)["started"]


@pytest.mark.parametrize(("obl_act", "lost_to"), [(0, PX4_RTL), (5, PX4_HOLD)])
def test_the_peer_loses_offboard_as_px4_did(obl_act, lost_to):
    """PX4 SITL: a stream that stopped went, COM_OF_LOSS_T (1 s) after its last setpoint, to RTL
    (COM_OBL_RC_ACT 0 without RC falls to NAV_RCL_ACT 2) or to HOLD (COM_OBL_RC_ACT 5)."""
    hold = legs.from_trajectory(line(duration=1.0, vel=(0.0, 0.0, 0.0)), 20.0)
    with Peer(PX4, position=(0.0, 0.0, -10.0), armed=True, params={"COM_OBL_RC_ACT": obl_act}) as peer:
        link = connect(peer.url, timeout=3)
        info = survey(link, Origin(*EKF))
        stream(link, hold, info.frame, FAST)
        set_mode(link, "OFFBOARD")
        stream(link, hold, info.frame, FAST)
        stopped = clock.monotonic()  # and nothing more, as when fly is killed
        assert link.recv("HEARTBEAT", 3.0, condition=lambda m: m.custom_mode == lost_to) is not None
        link.close()
    when, mode = peer.offboard_lost
    assert mode == lost_to and 1.0 <= when - stopped <= 2.0  # COM_OF_LOSS_T, and a loaded machine's slack


def test_a_px4_stream_holds_through_com_obl_rc_act_for_the_flight_and_restores_it(shot_file):
    with Peer(PX4, estimate_after=1.0) as peer:
        r = run(shot_file, "--connect", peer.url, "--mode", "stream", "--arm", "--yes", "--rate", "20", "--json")
    assert r.exit_code == 0, r.stderr
    report = json.loads(r.stdout)
    assert report["params_set"] == {"COM_OBL_RC_ACT": [0.0, 5.0]}
    assert report["params_restored"] == {"COM_OBL_RC_ACT": 0.0} and peer.params["COM_OBL_RC_ACT"] == 0
    sets = [rec for rec in peer.param_sets if rec[0] == "COM_OBL_RC_ACT"]
    first_setpoint = peer.setpoints[0].t
    assert sets[0][1] == 5 and sets[0][2] < first_setpoint  # held before the stream starts


def test_a_killed_stream_leaves_the_record_and_the_next_fly_restores_it(shot_file, tmp_path):
    record = tmp_path / "params.json"
    with Peer(PX4) as peer:
        link = connect(peer.url, timeout=3)
        params.apply(link, {"COM_OBL_RC_ACT": 5.0}, record)  # what a fly SIGKILLed mid-stream leaves
        link.close()
        assert peer.params["COM_OBL_RC_ACT"] == 5
        r = run(shot_file, "--connect", peer.url, "--param-record", record)
    assert r.exit_code == 0, r.stderr
    assert "restored parameters an earlier flight left changed" in r.stderr and "COM_OBL_RC_ACT = 0" in r.stderr
    assert peer.params["COM_OBL_RC_ACT"] == 0 and not params.ParamRecord.load(record).vehicles


def test_the_record_waits_while_px4_holds_in_its_offboard_loss_failsafe(shot_file, tmp_path):
    """On PX4 SITL the next fly after a SIGKILLed stream set COM_OBL_RC_ACT back to 0 while the vehicle
    held in its OFFBOARD-loss failsafe, and PX4 turned the hold into RTL: not any more."""
    record = tmp_path / "params.json"
    hold = legs.from_trajectory(line(duration=1.0, vel=(0.0, 0.0, 0.0)), 20.0)
    with Peer(PX4, position=(0.0, 0.0, -10.0), armed=True) as peer:
        link = connect(peer.url, timeout=3)
        params.apply(link, {"COM_OBL_RC_ACT": 5.0}, record)
        info = survey(link, Origin(*EKF))
        stream(link, hold, info.frame, FAST)
        set_mode(link, "OFFBOARD")
        stream(link, hold, info.frame, FAST)  # then fly is killed
        assert link.recv("HEARTBEAT", 3.0, condition=lambda m: m.system_status == 5) is not None
        link.close()
        r = run(shot_file, "--connect", peer.url, "--param-record", record)
        clock.sleep(0.3)
        assert peer.custom_mode == PX4_HOLD
    assert r.exit_code == 0, r.stderr
    assert "the vehicle is in a failsafe: parameters an earlier flight changed stay as they are" in r.stderr
    assert peer.params["COM_OBL_RC_ACT"] == 5 and params.ParamRecord.load(record).vehicles


@pytest.mark.parametrize("mode", ["stream", "mission"])
def test_ctrl_c_on_px4_commands_hold_at_once(shot_file, mode):
    """The hold is the first thing sent after Ctrl-C, well within a second (on PX4 SITL, streaming: sent
    within 1 ms of SIGINT, HOLD in its ULog 20 ms later)."""
    pressed = []
    flying = PX4_OFFBOARD if mode == "stream" else PX4_MISSION
    with Peer(PX4, position=(0.0, 0.0, -10.0), armed=True) as peer:
        def press_ctrl_c():
            if peer.wait_until(lambda: peer.custom_mode == flying and len(peer.setpoints) + len(peer.commands) > 8,
                               timeout=20):
                clock.sleep(0.2)
                pressed.append(clock.monotonic())
                signal.raise_signal(signal.SIGINT)

        presser = threading.Thread(target=press_ctrl_c)
        presser.start()
        r = run(shot_file, "--connect", peer.url, "--mode", mode, "--arm", "--yes", "--rate", "20")
        presser.join()
        peer.wait_until(lambda: PX4_HOLD in peer.modes())
    assert r.exit_code == 130, r.stderr
    assert "abort: commanded HOLD (acknowledged)" in r.stderr
    # The peer stamps a message when its loop turns, up to a few milliseconds before reading it.
    hold = next(rec for rec in peer.commands if rec.msg.command == 176 and peer._custom_mode(rec.msg) == PX4_HOLD)
    assert -0.05 < hold.t - pressed[0] < 0.5
    assert all(rec.msg.command in (176, 511, 512) for rec in peer.commands if rec.t > pressed[0] and rec.t < hold.t)
