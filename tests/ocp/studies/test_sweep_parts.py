"""What an interrupted sweep keeps, and what it refuses: a kept part that was damaged —
bytes flipped, rows removed, another task's part copied over it, its checksum lost — is
run again, with one warning line naming it, and the resumed table is the undisturbed
one; a second sweep into the same table is refused while the first holds it, and not
after that one's process died; a table path that is a folder, and a sweep too large for
memory, are refused before anything runs or is allocated."""
import os
import re
import shutil
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import pandas as pd
import pytest

from ocp.studies.sweep import run_sweep
from ocp.studies.sweep_store import DamagedPartWarning, check_table_path, read_table
from tests.ocp.studies.test_sweep import interrupt_after, small

ROOT = Path(__file__).parents[3]


@pytest.fixture(scope="module")
def reference():
    """The undisturbed local run of the small sweep (9 tasks)."""
    return run_sweep(small())


def flip_64_bytes(part: Path, other: Path) -> None:
    data = bytearray(part.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 64] = bytes(b ^ 0xFF for b in data[middle:middle + 64])
    part.write_bytes(bytes(data))


def remove_a_row(part: Path, other: Path) -> None:
    """Still valid Parquet, one run short."""
    pd.read_parquet(part).iloc[:-1].to_parquet(part, index=False)


def copy_the_other_part(part: Path, other: Path) -> None:
    shutil.copyfile(other, part)


def copy_the_other_part_and_its_checksum(part: Path, other: Path) -> None:
    shutil.copyfile(other, part)
    shutil.copyfile(other.with_suffix(".json"), part.with_suffix(".json"))


def lose_the_checksum(part: Path, other: Path) -> None:
    """As a sweep killed between keeping a part and its checksum leaves it."""
    part.with_suffix(".json").unlink()


@pytest.mark.parametrize("damage", [flip_64_bytes, remove_a_row, copy_the_other_part,
                                    copy_the_other_part_and_its_checksum, lose_the_checksum])
def test_a_damaged_part_is_run_again_and_named(tmp_path, reference, damage):
    """Three tasks kept, the second of them damaged: the resumed sweep runs it and the six
    never run, warns once (one line, naming the part) and gives the undisturbed table."""
    out = tmp_path / "r.parquet"
    done = []
    with pytest.raises(KeyboardInterrupt):
        run_sweep(small(), out=out, on_task=interrupt_after(3, done))
    first, victim = (out.with_name(out.name + ".parts") / f"task-{i:05d}.parquet"
                     for i in sorted(done)[:2])
    damage(victim, first)
    again = []
    with pytest.warns(DamagedPartWarning, match=re.escape(str(victim))) as record:
        table = run_sweep(small(), out=out, on_task=lambda task, frame: again.append(task.index))
    assert len(record) == 1
    w = record[0]  # one line on stderr as Python prints a warning: no source line under it
    assert warnings.formatwarning(w.message, w.category, w.filename, w.lineno,
                                  w.line).count("\n") == 1
    assert sorted(again) == sorted(set(range(9)) - set(done) | {sorted(done)[1]})
    assert table.equals(reference)
    assert read_table(out).equals(reference)
    assert sorted(p.name for p in tmp_path.iterdir()) == [out.name]


_HOLDER = """
import sys, time
from ocp.studies.sweep_store import PartStore
from tests.ocp.studies.test_sweep import small
store = PartStore(sys.argv[1], small().to_dict())
store.open([])
print("holding", flush=True)
time.sleep(600)
"""


def test_a_second_sweep_is_refused_while_another_holds_the_table(tmp_path, reference):
    out = tmp_path / "r.parquet"
    holder = subprocess.Popen([sys.executable, "-c", _HOLDER, str(out)], cwd=ROOT,
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline() == "holding\n"
        ran = []
        with pytest.raises(ValueError, match=re.escape(
                f"another sweep is writing {out} (pid {holder.pid})")):
            run_sweep(small(), out=out, on_task=lambda task, frame: ran.append(task))
        assert ran == []
    finally:
        os.kill(holder.pid, signal.SIGKILL)  # the kernel releases its lock
        holder.wait()
    assert run_sweep(small(), out=out).equals(reference)


def test_a_folder_for_the_table_is_refused_before_a_run(tmp_path):
    folder = tmp_path / "r.parquet"
    folder.mkdir()
    with pytest.raises(ValueError, match="it is a folder"):
        check_table_path(folder)
    ran = []
    with pytest.raises(ValueError, match="it is a folder"):
        run_sweep(small(), out=folder, on_task=lambda task, frame: ran.append(task))
    assert ran == [] and list(tmp_path.iterdir()) == [folder] and not any(folder.iterdir())


def test_a_sweep_too_large_for_memory_is_refused_before_its_seeds_exist():
    """10¹¹ seeds: a tuple of them alone would take 800 GB (a MemoryError)."""
    with pytest.raises(ValueError, match=re.escape(
            "a sweep of 1,200,000,000,000 runs (3 configuration(s) x 400,000,000,000 roads) "
            "needs about ") + r"[\d.]+ [KMGTP]iB of memory, but only .* is available"):
        small(seeds=10 ** 11)
