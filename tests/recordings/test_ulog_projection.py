"""PX4's local x, y are its own projection about the EKF origin (a 6371 km sphere), not WGS84 metres:
the ULog reader turns them back with that projection (the hillside flight on PX4 SITL, read as metres,
came 1.75 m east of its global position 750 m out)."""

from __future__ import annotations

import numpy as np

from tests.recording_files import px4_local_ned
from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.recordings.ulog import _ekf_frame

HILLSIDE = Origin(-35.363261, 149.165230, 584.0)


def test_px4_local_positions_are_read_back_through_px4s_projection():
    enu = np.array([[750.0, 0.0, 20.0], [-700.0, 90.0, 45.0], [0.0, 600.0, 10.0]])
    local = px4_local_ned(enu, HILLSIDE)
    assert abs(local[0, 1] - 750.0) > 1.5  # PX4's own metres are not WGS84's
    n = len(enu)
    rows = {"x": local[:, 0], "y": local[:, 1], "z": local[:, 2], "ref_lat": np.full(n, HILLSIDE.lat),
            "ref_lon": np.full(n, HILLSIDE.lon), "ref_alt": np.full(n, HILLSIDE.alt)}
    back, origin = _ekf_frame(rows, [])
    assert origin == HILLSIDE
    np.testing.assert_allclose(back, enu, atol=0.01)
