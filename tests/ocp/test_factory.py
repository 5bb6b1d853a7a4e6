"""The names the CLI and the studies share (ocp.factory): overrides given twice are refused
as a sweep's --grid refuses them."""
import subprocess
import sys

import pytest

from ocp.factory import parse_overrides


def test_a_field_given_twice_is_refused_naming_both_values():
    assert parse_overrides(["ms=300", "bs=1500"]) == {"ms": "300", "bs": "1500"}
    with pytest.raises(ValueError, match=r"--set ms is given twice \(300 and 400\)"):
        parse_overrides(["ms=300", "ms = 400"])
    with pytest.raises(ValueError, match=r"--initial alpha is given twice"):
        parse_overrides(["alpha=1", "alpha=2"], option="--initial")
    with pytest.raises(ValueError, match="--set expects FIELD=VALUE"):
        parse_overrides(["ms"])


def test_the_cli_refuses_a_repeated_set_with_exit_2(tmp_path):
    run = subprocess.run([sys.executable, "-m", "ocp.cli", "simulate", "--set", "ms=300",
                          "--set", "ms=400", "--duration", "0.1"],
                         capture_output=True, text=True, cwd=tmp_path)
    assert run.returncode == 2
    assert run.stderr.strip() == ("semiactive: error: --set ms is given twice (300 and 400)")
