"""More of the files the tool writes (see test_outputs.py): outputs of one command that
name one file, paths that are no regular file, figure names without a format."""
import os

import pytest

from tests.ocp.cli_run import run_cli


def _one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("semiactive: error: "), err
    return lines[0]


def _never(*args, **kwargs):
    raise AssertionError("the work ran before its outputs were checked")


@pytest.mark.parametrize("verb, link", [("simulate", False), ("simulate", True),
                                        ("sweep", False)])
def test_two_outputs_naming_one_file_are_refused_before_the_work(capsys, monkeypatch,
                                                                  tmp_path, verb, link):
    for name in ("simulate", "run_sweep"):
        monkeypatch.setattr(f"ocp.cli.commands.{name}", _never)
    table = tmp_path / "same.png"
    plot = table
    if link:
        plot = tmp_path / "link.png"
        os.symlink(table, plot)
    code, out, err = run_cli(capsys, verb, "--duration", "0.5", "--out", str(table),
                             "--plot", str(plot))
    assert code == 2 and out == ""
    assert "name the same file" in _one_error_line(err)
    assert not table.exists()
