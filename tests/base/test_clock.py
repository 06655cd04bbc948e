"""The program's clock (wyfiwyg_cli/base/clock.py): the real one unless a test runs it faster, and
then every wait and every flight over a link keeps its meaning in the clock's seconds."""

from __future__ import annotations

import os
import time

import pytest

from tests.mav_peer import Faults, Peer
from wyfiwyg_cli.base import clock
from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.mavlink.abort import LinkLost
from wyfiwyg_cli.mavlink.link import connect
from wyfiwyg_cli.mavlink.state import survey
from wyfiwyg_cli.mavlink.stream import StreamOptions, stream
from wyfiwyg_cli.mission import legs

EKF = (47.3977, 8.5456, 488.0)


@pytest.fixture
def ten_times():
    clock.set_rate(10.0)
    yield
    clock.set_rate(1.0)


def test_by_default_it_is_the_real_clock():
    assert abs(clock.monotonic() - time.monotonic()) < 0.05
    assert abs(clock.time() - time.time()) < 0.05


def test_faster_it_sleeps_and_waits_a_tenth_and_counts_ten_times(ten_times):
    began, real = clock.monotonic(), time.monotonic()
    clock.sleep(1.0)
    assert 0.09 < time.monotonic() - real < 0.6
    assert clock.monotonic() - began >= 1.0
    read, write = os.pipe()
    try:
        real = time.monotonic()
        clock.wait_readable(read, 1.0)  # nothing to read: the whole timeout, a tenth of it on the wall
        assert 0.09 < time.monotonic() - real < 0.6
        os.write(write, b"x")
        real = time.monotonic()
        clock.wait_readable(read, 100.0)  # something to read: at once
        assert time.monotonic() - real < 0.5
    finally:
        os.close(read)
        os.close(write)
    wall = clock.time()
    clock.sleep(2.0)
    assert clock.time() - wall >= 2.0


def test_back_at_the_real_rate_it_is_the_real_clock_again():
    clock.set_rate(10.0)
    clock.sleep(0.5)
    clock.set_rate(1.0)
    assert abs(clock.monotonic() - time.monotonic()) < 0.05 and abs(clock.time() - time.time()) < 0.05


def test_a_rate_must_be_positive():
    with pytest.raises(ValueError, match="positive"):
        clock.set_rate(0.0)


def line_setpoints(duration: float):
    from tests.mavlink.test_fly import line

    return legs.from_trajectory(line(duration=duration), 20.0)


def test_a_flight_on_a_faster_clock_takes_its_time_in_a_fraction_of_the_wall_time(ten_times):
    sp = line_setpoints(4.0)
    with Peer(position=(0.0, 0.0, -10.0)) as peer:
        link = connect(peer.url, timeout=3)
        info = survey(link, Origin(*EKF))
        real = time.monotonic()
        report = stream(link, sp, info.frame, StreamOptions(rate_hz=20.0, corridor_m=1000.0))
        took = time.monotonic() - real
        link.close()
        peer.wait_until(lambda: len(peer.setpoints) >= report.sent)
    assert report.duration_s == pytest.approx(4.0, abs=0.5)
    # Every setpoint sent or, where the loop fell behind, skipped on schedule; the vehicle heard them
    # at the plan's pace in its own (the same) clock.
    assert report.sent + report.skipped == len(sp.t) and len(peer.setpoints) == report.sent
    assert peer.setpoints[-1].t - peer.setpoints[0].t == pytest.approx(4.0, abs=0.5)
    assert took < 2.0  # 0.4 s of the wall, on a loaded machine perhaps more


@pytest.mark.parametrize(("fault", "words"), [("silent_after", "no heartbeat"),
                                              ("position_silent_after", "no position")])
def test_link_loss_is_judged_in_the_clocks_seconds(ten_times, fault, words):
    """The vehicle falls silent (or stops reporting its position) 1 s into the stream; the link's 2 s
    limit holds it at t = 3 s, neither at once nor later (pymavlink stamps what it receives with the
    real wall clock, which a faster clock outruns: the age of a position is the link's own)."""
    with Peer(position=(0.0, 0.0, -10.0), faults=Faults(**{fault: 1.0})) as peer:
        link = connect(peer.url, timeout=3)
        info = survey(link, Origin(*EKF))
        with pytest.raises(LinkLost, match=words) as caught:
            stream(link, line_setpoints(6.0), info.frame, StreamOptions(rate_hz=20.0, corridor_m=1000.0,
                                                                        link_timeout_s=2.0))
        link.close()
    at = float(caught.value.message.split("at t = ")[1].split(" s")[0])
    assert 2.9 <= at <= 4.0, caught.value.message
