"""``servosize motor``: table, JSON keys and values, plot, unknown names."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from servosize.cli import app

runner = CliRunner()


def _json(*args: str) -> dict:
    result = runner.invoke(app, ["motor", *args, "--json"])
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def test_json_keys_and_thesis_values():
    info = _json("SH-10030100", "--catalog", "thesis-elau-sh100")
    tc = info["torque_current"]
    assert tc["linear"]["k_t"] == 1.62  # Table 3.1
    q = tc["quadratic"]
    # sec. 3.3.2: k_t1 = 1.6275, k_t2 = -0.0116 (abs 5e-5); I'_0 = 6.43 (truncated), I'_n = 5.03, I'_max = 32.3 A
    assert q["k_t1"] == pytest.approx(1.6275, abs=5e-5)
    assert q["k_t2"] == pytest.approx(-0.0116, abs=5e-5)
    assert q["i_0_a"] == pytest.approx(6.43, abs=1e-2)
    assert q["i_n_a"] == pytest.approx(5.03, abs=5e-3)
    assert q["i_max_a"] == pytest.approx(32.3, abs=5e-2)
    losses = info["losses"]
    # Tables 3.3 (three-point, rel 1e-3) and 3.4 (two-point, rel 1e-4)
    assert losses["quadratic"]["three_point"]["k_f1_w_rpm"] == pytest.approx(4.268e-3, rel=1e-3)
    assert losses["quadratic"]["three_point"]["k_f2_w_rpm2"] == pytest.approx(3.439e-6, rel=1e-3)
    assert losses["linear"]["three_point"]["k_f1_w_rpm"] == pytest.approx(3.558e-3, rel=1e-3)
    assert losses["linear"]["three_point"]["k_f2_w_rpm2"] == pytest.approx(3.134e-6, rel=1e-3)
    assert losses["quadratic"]["two_point"]["k_f1_w_rpm"] == pytest.approx(14.5877e-3, rel=1e-4)
    assert losses["linear"]["two_point"]["k_f1_w_rpm"] == pytest.approx(12.962e-3, rel=1e-4)
    for model in ("quadratic", "linear"):
        assert losses[model]["p_loss_star_w"] > 0
    assert 0.9 < info["efficiency_rated"] < 1.0
    assert "inverter" in info and info["inverter"] is None  # the thesis inverter table has no I_max
    assert "total_energy" in info["skipped"]
    assert info["catalog"] == "thesis-elau-sh100"


def test_json_for_a_motor_with_missing_data_has_nulls_and_reasons():
    info = _json("SH-07060030")  # found in the default catalog (thesis Tables 4.2 + 5.1)
    assert info["catalog"] == "thesis-elau-sh"
    assert info["torque_current"]["quadratic"]["method"] == "catalog"
    assert info["losses"]["quadratic"]["three_point"]["k_f1_w_rpm"] is None
    assert info["losses"]["quadratic"]["used"]["k_f1_w_rpm"] == pytest.approx(0.0024, rel=1e-12)  # Table 5.1
    assert info["efficiency_rated"] is None
    assert set(info["skipped"]) == {"peak_torque", "motor_energy", "total_energy"}


def test_table_output():
    result = runner.invoke(app, ["motor", "SH-10030100", "-c", "thesis-elau-sh100"])
    assert result.exit_code == 0, result.output
    assert "k_t1" in result.output and "1.6275" in result.output and "skipped total_energy" in result.output


def test_unknown_motor_lists_close_names():
    result = runner.invoke(app, ["motor", "SH-1003010"])
    assert result.exit_code == 2
    assert "no motor 'SH-1003010'" in result.output and "SH-10030100" in result.output


def test_unknown_catalog_lists_valid_names():
    result = runner.invoke(app, ["motor", "X", "--catalog", "no-such-catalog"])
    assert result.exit_code == 2
    assert "thesis-elau-sh" in result.output and "yaskawa-sigma7" in result.output


def test_plot_writes_a_png(tmp_path):
    out = tmp_path / "sh100.png"
    result = runner.invoke(app, ["motor", "SH-10030100", "-c", "thesis-elau-sh100", "--plot", str(out)])
    assert result.exit_code == 0, result.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 20_000


def test_plot_refused_without_the_data(tmp_path):
    out = tmp_path / "m6.png"
    result = runner.invoke(app, ["motor", "SH-07060030", "--plot", str(out)])
    assert result.exit_code == 2
    assert "cannot plot" in result.output and not out.exists()
