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


def test_json_shows_the_two_point_fallback_when_the_three_point_fit_is_rejected(tmp_path):
    """SH100 with M_2 = 7 N m at 2000 rpm (below M_n at a lower speed): eq. 3.39 gives k_f2 < 0.

    The model falls back to the two-point fit (eq. 3.41); the JSON must not show the rejected
    three-point coefficients as if they were in use, and every block must tell the same story.
    """
    row = "SH-BAD3,3000,10.0,40.5,7.9,6.2,32.3,5.3,1.62,1.81,4.22,6000,7.0,2000,4"
    header = (
        "Name,n_n [rpm],M_0 [N m],M_max [N m],M_n [N m],I_0 [A],I_max [A],I_n [A],k_t [N m/A],R_pp [ohm],"
        "J_m [kg cm^2],n_max [rpm],M_2 [N m],n_2 [rpm],poles"
    )
    path = tmp_path / "bad3.csv"
    path.write_text(header + "\n" + row + "\n")
    info = _json("SH-BAD3", "--catalog", str(path))
    for model in ("quadratic", "linear"):
        block = info["losses"][model]
        three, two, used = block["three_point"], block["two_point"], block["used"]
        assert three["status"] == "rejected"
        assert three["k_f1_w_rpm"] is None and three["k_f2_w_rpm2"] is None
        assert f"{model} model: three-point iron losses gave a negative coefficient" in three["note"]
        assert three["note"] in info["notes"]
        assert two["status"] == "fitted" and two["k_f2_w_rpm2"] == 0.0
        assert used["method"] == "two_point"
        assert used["k_f1_w_rpm"] == two["k_f1_w_rpm"] and used["k_f2_w_rpm2"] == 0.0
    # the two-point coefficients are the thesis' Table 3.4 ones (M_2 does not enter eq. 3.41)
    assert info["losses"]["quadratic"]["used"]["k_f1_w_rpm"] == pytest.approx(14.5877e-3, rel=1e-4)
    assert info["losses"]["linear"]["used"]["k_f1_w_rpm"] == pytest.approx(12.962e-3, rel=1e-4)


def test_json_fit_status_for_an_accepted_three_point_fit():
    info = _json("SH-10030100", "--catalog", "thesis-elau-sh100")
    for model in ("quadratic", "linear"):
        block = info["losses"][model]
        assert block["three_point"]["status"] == "fitted" and block["three_point"]["note"] is None
        assert block["used"]["method"] == "three_point"
        assert block["used"]["k_f2_w_rpm2"] == block["three_point"]["k_f2_w_rpm2"]
