"""`semiactive reproduce`: the thesis' tables beside ours."""
import json

import numpy as np
import pytest

from models.vehicles import QuarterCar
from ocp.cli import main
from ocp.plots import plot_reproduction
from ocp.studies.reproduce import reproduce
from ocp.studies.thesis import ROADS, THESIS


@pytest.fixture(scope="module")
def rep():
    return reproduce(progress=False)


def test_every_table_cell_is_filled(rep):
    assert len(rep.rows) == 2 * len(ROADS) * 3
    for row in rep.rows:
        th = THESIS[row["vehicle"]][row["road"]][row["controller"]]
        assert (row["thesis_acc"], row["thesis_tire"]) == th
        assert np.isfinite(row["acc"]) and np.isfinite(row["tire"])


def test_passive_sine_is_the_closed_form(rep):
    """The fully specified case: steady-state RMS = |H(j2π·1 Hz)|·0.07/√2 (5.340 m/s²)."""
    car = QuarterCar()
    h = car.linear.frequency_response([1.0])[0][car.output_names.index("body_acc")]
    closed_form = abs(h) * 0.07 / np.sqrt(2)
    assert closed_form == pytest.approx(5.340, abs=5e-4)
    ours = next(r["acc"] for r in rep.rows if (r["vehicle"], r["road"], r["controller"])
                == ("quarter_car", "sine", "passive"))
    assert ours == pytest.approx(closed_form, rel=0.01)  # 10 s incl. the start-up


def test_seat_tables_report_both_baselines(rep):
    seat = [r for r in rep.rows if r["vehicle"] == "quarter_car_seat"]
    assert all("fair_acc_ratio" in r for r in seat)
    passive = [r for r in seat if r["controller"] == "passive"]
    assert all(r["fair_acc_ratio"] == pytest.approx(1.0) for r in passive)


def test_improvement_tables_follow_the_rows(rep):
    imp = rep.improvements()
    assert set(imp) == {"7.5", "7.10"}
    qc_fuzzy = next(r for r in rep.rows if (r["vehicle"], r["road"], r["controller"])
                    == ("quarter_car", "step", "fuzzy"))
    assert imp["7.5"]["step"]["comfort_ours"] == pytest.approx(100 * (1 - qc_fuzzy["acc_ratio"]))
    assert imp["7.5"]["step"]["comfort_thesis"] == pytest.approx(17.4, abs=0.1)


def test_text_and_figure(rep, tmp_path):
    text = rep.text()
    for number in ("7.1", "7.4", "7.6", "7.9", "7.5", "7.10"):
        assert f"Table {number}:" in text
    assert "Choices where the thesis is silent" in text
    plot_reproduction(rep, tmp_path / "f.png")
    assert (tmp_path / "f.png").stat().st_size > 20_000


def test_cli_reproduce_json(capsys):
    assert main(["reproduce", "--duration", "2", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert len(data["rows"]) == 24 and data["choices"]
