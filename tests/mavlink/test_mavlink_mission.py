"""Mission protocol against the simulated vehicle on loopback UDP, with injected faults."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tests.mav_peer import Faults, Peer
from wyfiwyg_cli.base.errors import LinkError
from wyfiwyg_cli.mavlink import mission as mp
from wyfiwyg_cli.mavlink.link import check_url, connect
from wyfiwyg_cli.mission.items import MissionItem

pytestmark = pytest.mark.timeout(20)
FAST = mp.Timeouts(default=0.15, item=0.05, retries=5)


def items(n: int = 6) -> list[MissionItem]:
    home = MissionItem(16, 0, (0, 0, 0, 0), 47.3977, 8.5456, 488.0)
    out = [home, MissionItem(22, 3, (0, 0, 0, math.nan), 47.3977, 8.5456, 20.0),
           MissionItem(178, 2, (1, 4.5, -1, 0))]
    for k in range(n - 3):
        out.append(MissionItem(16, 3, (0, 0.5, 0, 90.0 + k), 47.3977 + 1e-4 * k, 8.5456 + 2e-4 * k, 20.0 + k))
    return out


def roundtrip(faults: Faults, firmware_ap: bool = True, n: int = 6):
    with Peer(3 if firmware_ap else 12, faults) as peer:
        link = connect(peer.url, timeout=3)
        try:
            sent = items(n)
            mp.upload_verified(link, sent, mp.MISSION, FAST)
            return peer, link, sent
        finally:
            link.close()


def test_clean_upload_stores_exact_items_and_reads_back():
    peer, link, sent = roundtrip(Faults())
    stored = peer.missions[0]
    assert [m.seq for m in stored] == list(range(len(sent)))
    assert stored[3].command == 16 and stored[3].frame == 6  # relative-altitude INT frame
    assert stored[3].x == round(sent[3].x * 1e7) and abs(stored[3].z - sent[3].z) < 1e-5
    assert stored[2].frame == 2 and stored[2].x == 0
    assert math.isnan(stored[1].param4)
    assert link.firmware == "ardupilot"


def test_upload_survives_dropped_duplicated_and_out_of_order_requests():
    faults = Faults(drop_requests={0, 3}, duplicate_requests={1, 4}, out_of_order={2})
    peer, _, sent = roundtrip(faults, n=8)
    assert [m.seq for m in peer.missions[0]] == list(range(len(sent)))
    assert ("dropped", 0) in peer.requests_sent and ("dropped", 3) in peer.requests_sent
    assert [m.param4 for m in peer.missions[0][3:]] == [90.0 + k for k in range(5)]


def test_legacy_mission_request_like_arducopter_and_normalised_readback():
    peer, _, sent = roundtrip(Faults(legacy_requests=True, ardupilot_readback=True))
    assert {kind for kind, _ in peer.requests_sent} == {"legacy"}
    assert len(peer.missions[0]) == len(sent)


def test_nack_is_reported_in_words():
    with pytest.raises(LinkError, match=r"item 3 of 6: MAV_MISSION_NO_SPACE \(mission items exceed storage"):
        roundtrip(Faults(nack_at=3))


def test_silence_gives_up_after_the_retries_and_cancels():
    with Peer(faults=Faults(mission_silent=True)) as peer:
        link = connect(peer.url, timeout=3)
        with pytest.raises(LinkError, match="no answer to MISSION_COUNT after 5 retries"):
            mp.upload(link, items(), mp.MISSION, FAST)
        link.close()
        assert peer.wait_until(lambda: peer.acks_received == [15])  # MAV_MISSION_OPERATION_CANCELLED


def test_readback_mismatch_is_an_error():
    # PX4 reads back exactly, so a vehicle that changes a waypoint's yaw must be caught.
    sent = items()
    stored = list(sent)
    stored[4] = MissionItem(16, 3, (0, 0.5, 0, 12.0), sent[4].x, sent[4].y, sent[4].z)
    problems = mp.compare(sent, stored, "px4")
    assert problems == ["item 4: param4 91 -> 12"]
    assert mp.compare(sent, sent[:-1], "px4")[0].startswith("the vehicle stores 5 items")


def test_compare_allows_ardupilot_normalisation_only():
    sent = items()
    normalised = [MissionItem(16, 0, (0, 0, 0, 0), 1.0, 2.0, 3.0)] + [
        MissionItem(m.command, 0 if m.frame == 2 else m.frame,
                    (m.params[0], 0, 0, 0) if m.command == 16 else m.params, m.x, m.y, m.z) for m in sent[1:]]
    assert mp.compare(sent, normalised, "ardupilot") == []
    assert mp.compare(sent, normalised, "px4") != []


def test_fence_type_is_kept_apart_from_the_mission():
    fence = [MissionItem(5003, 0, (50.0, 0, 0, 0), 47.3977, 8.5456, 0.0)]
    with Peer(12) as peer:
        link = connect(peer.url, timeout=3)
        try:
            mp.upload_verified(link, items(), mp.MISSION, FAST)
            mp.upload_verified(link, fence, mp.FENCE, FAST)
        finally:
            link.close()
    assert peer.missions[1][0].command == 5003 and peer.missions[1][0].mission_type == 1
    assert len(peer.missions[0]) == 6


@pytest.mark.parametrize("url", ["udpin:127.0.0.1:14550", "udpout:10.0.0.2:14550", "tcp:127.0.0.1:5760",
                                 "/dev/ttyACM0"])
def test_connection_strings_accepted(url):
    assert check_url(url) == url


@pytest.mark.parametrize("url", ["flight.tlog", "udpin:14550", "http://x"])
def test_bad_connection_strings_are_input_errors(url):
    from wyfiwyg_cli.base.errors import InputError

    with pytest.raises(InputError, match="--connect: expected"):
        check_url(url)


def test_ardupilot_compare_still_catches_real_changes():
    sent = items()
    moved = list(sent)
    moved[3] = MissionItem(16, 3, sent[3].params, sent[3].x + 1e-5, sent[3].y, sent[3].z + 0.5)
    moved[2] = MissionItem(178, 2, (1, 7.0, -1, 0))
    problems = mp.compare(sent, moved, "ardupilot")
    assert len(problems) == 2
    assert problems[0].startswith("item 2: param2 4.5 -> 7")
    assert "position" in problems[1] and "altitude 20 -> 20.5" in problems[1]


def test_gcs_listening_with_udpin_hears_a_vehicle_that_sends():
    import threading
    import time

    from tests.mav_peer import free_udp_port
    from wyfiwyg_cli.mavlink.link import mavutil

    port = free_udp_port()
    stop = threading.Event()

    def vehicle():
        conn = mavutil().mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=7, source_component=1)
        while not stop.is_set():
            conn.mav.heartbeat_send(2, 12, 1, 0, 4)
            time.sleep(0.05)
        conn.close()

    thread = threading.Thread(target=vehicle, daemon=True)
    thread.start()
    try:
        link = connect(f"udpin:127.0.0.1:{port}", timeout=3)
        assert (link.target_system, link.firmware) == (7, "px4")
        link.close()
    finally:
        stop.set()
        thread.join(timeout=2)


@given(st.text(max_size=40))
def test_any_connection_text_is_accepted_or_an_input_error(text):
    from wyfiwyg_cli.base.errors import InputError

    try:
        assert check_url(text) == text.strip()
    except InputError as exc:
        assert exc.message.startswith("--connect: expected")


def test_a_commands_own_x_and_y_are_compared_as_integers():
    """NAV_SCRIPT_TIME carries the setpoint file's tag in x and y; ArduPilot reads it back in frame 0."""
    home = MissionItem(16, 0, x=47.0, y=8.0, z=400.0)
    sent = [home, MissionItem(42702, 2, (1, 30, 0, 0), -9805, 12345)]
    assert mp.compare(sent, [home, MissionItem(42702, 0, (1, 30, 0, 0), -9805e-7, 12345e-7)], "ardupilot") == []
    problems = mp.compare(sent, [home, MissionItem(42702, 2, (1, 30, 0, 0), -9805, 0)], "ardupilot")
    assert problems and "x, y -9805, 12345 -> -9805, 0" in problems[0]
