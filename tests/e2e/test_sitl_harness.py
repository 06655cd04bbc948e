"""The SITL harnesses without a SITL: what `make sitl-test` says when it cannot fly (exit 2 and how to
get one), and the table both print."""

from __future__ import annotations

import pytest

from tests.sitl import common, px4


def test_without_a_px4_it_says_how_to_get_one(capsys, tmp_path, monkeypatch):
    monkeypatch.delenv("PX4_DIR", raising=False)
    assert px4.main([]) == 2
    assert "set PX4_DIR" in capsys.readouterr().err
    assert px4.main(["--px4-dir", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert f"{tmp_path}/build/{{px4_sitl_offline,px4_sitl_default}}/bin/px4" in err
    assert "docs/autopilots.md" in err and "make sitl-test PX4_DIR=" in err


def test_without_a_network_namespace_it_says_so(capsys, tmp_path, monkeypatch):
    exe = tmp_path / "build" / "px4_sitl_default" / "bin" / "px4"
    exe.parent.mkdir(parents=True)
    exe.touch()
    monkeypatch.setattr(px4, "isolate", lambda: "unshare(CLONE_NEWNET): Operation not permitted")
    assert px4.binary(tmp_path) == exe
    assert px4.main(["--px4-dir", str(tmp_path)]) == 2
    assert "network namespace" in capsys.readouterr().err


@pytest.mark.parametrize("source", ["dataflash", "ulog"])
def test_both_autopilots_print_one_table(source):
    figures = {"position_error_m": {"rms": 0.5, "max": 1.25}, "duration_s": {"plan": 20.0, "flown": 20.4}}
    row = {"flight": "reveal-mission", source: figures, "tlog": {"error": "no tlog"},
           "predicted": {"position_rms_m": 0.3, "duration_s": 20.1}}
    lines = common.table([row]).splitlines()
    assert lines[0].split()[:3] == ["flight", "log", "pos"]
    assert lines[1].split() == ["reveal-mission", source, "0.50/1.25", "-", "-", "-", "20.0/20.4", "0.30", "m", "rms,",
                                "20.1", "s"]
    assert lines[2].split() == ["reveal-mission", "tlog", "no", "tlog"]
