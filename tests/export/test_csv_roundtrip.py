"""The tool reads its own trajectory CSV: `export --format csv` -> `import-flight` and `compare`."""

from __future__ import annotations

import json

import numpy as np

from tests.conftest import SHOTS_DIR, planned, run_cli


def _exported(tmp_path) -> tuple:
    from wyfiwyg_cli.base.fileio import write_json_atomic
    from wyfiwyg_cli.optimiser.planfile import plan_to_dict

    result = planned("reveal")
    plan = tmp_path / "reveal.plan.json"
    write_json_atomic(plan, plan_to_dict(result))
    csv = tmp_path / "reveal.csv"
    assert run_cli("export", plan, "--format", "csv", "-o", csv).exit_code == 0
    return result, plan, csv


def test_the_trajectory_csv_reads_back_as_the_same_flight(tmp_path):
    from wyfiwyg_cli.recordings import detect_format, read_track

    result, _, csv = _exported(tmp_path)
    assert detect_format(str(csv)) == "csv"
    track = read_track(str(csv), None, 0.0)
    traj = result.trajectory
    np.testing.assert_allclose(track.t, traj.t, atol=1e-4)
    np.testing.assert_allclose(track.enu, traj.position, atol=1e-4)
    np.testing.assert_allclose(track.heading_rad, traj.heading_rad, atol=1e-5)
    np.testing.assert_allclose(track.pitch_rad, traj.pitch_rad, atol=1e-5)
    origin = result.shot.origin
    assert abs(track.origin.lat - origin.lat) < 1e-7 and abs(track.origin.lon - origin.lon) < 1e-7
    assert abs(track.origin.alt - origin.alt) < 1e-3


def test_import_flight_and_compare_take_an_exported_csv(tmp_path):
    from wyfiwyg_cli.shotfile.load import load_shot

    result, plan, csv = _exported(tmp_path)
    shot = tmp_path / "again.yaml"
    imported = run_cli("import-flight", csv, "-o", shot)
    assert imported.exit_code == 0, imported.stderr
    again = load_shot(shot)
    assert abs(again.duration - result.trajectory.duration) < 1e-3
    assert abs(again.origin.lat - result.shot.origin.lat) < 1e-7
    compared = run_cli("compare", plan, csv, "--json")
    assert compared.exit_code == 0, compared.stderr
    s = json.loads(compared.stdout)
    assert s["position_error_m"]["rms"] < 1e-3 and s["heading_error_deg"]["max"] < 0.01
    assert run_cli("compare", SHOTS_DIR / "reveal.yaml", csv, "--format", "csv").exit_code == 0
