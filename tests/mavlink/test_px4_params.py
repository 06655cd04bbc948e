"""PX4's integer parameters: their bytes ride in PARAM_VALUE's float field, and a PARAM_SET must carry
the parameter's own type (PX4 refuses a mismatch), while ArduPilot's integers are plain floats."""

from __future__ import annotations

import pytest

from tests.mav_peer import ARDUPILOT, PX4, Peer
from wyfiwyg_cli.mavlink import params
from wyfiwyg_cli.mavlink.link import connect
from wyfiwyg_cli.mavlink.state import read_param, set_param

pytestmark = [pytest.mark.usefixtures("fast_clock"), pytest.mark.timeout(30)]


def test_px4_integer_parameters_are_read_and_set_bytewise(tmp_path):
    with Peer(PX4, params={"COM_OBL_RC_ACT": 0, "NAV_RCL_ACT": 2}) as peer:
        link = connect(peer.url, timeout=5)
        assert read_param(link, "NAV_RCL_ACT") == 2.0  # not the denormal 2.8e-45 its bytes make as a float
        assert read_param(link, "MPC_XY_VEL_MAX") == 12.0
        assert set_param(link, "COM_OBL_RC_ACT", 5) == 5.0
        assert peer.params["COM_OBL_RC_ACT"] == 5
        record = tmp_path / "params.json"
        assert params.apply(link, {"COM_OBL_RC_ACT": 1.0}, record) == {"COM_OBL_RC_ACT": (5.0, 1.0)}
        assert params.restore(link, record) == {"COM_OBL_RC_ACT": 5.0}
        assert peer.params["COM_OBL_RC_ACT"] == 5


def test_px4_refuses_a_set_in_the_wrong_type_and_fly_learns_the_type_first():
    with Peer(PX4) as peer:
        link = connect(peer.url, timeout=5)
        link.mav.param_set_send(1, 1, b"COM_OBL_RC_ACT", 5.0, 9)  # REAL32 for an INT32: refused, no echo
        assert link.recv("PARAM_VALUE", 0.5) is None
        assert peer.params["COM_OBL_RC_ACT"] == 0
        assert "COM_OBL_RC_ACT" not in link.param_types
        assert set_param(link, "COM_OBL_RC_ACT", 5) == 5.0  # reads the type, then sets in it


def test_ardupilot_integers_stay_plain_floats():
    with Peer(ARDUPILOT) as peer:
        link = connect(peer.url, timeout=5)
        assert read_param(link, "WPNAV_SPEED") == 1000.0
        assert set_param(link, "RTL_ALT", 2000) == 2000.0
