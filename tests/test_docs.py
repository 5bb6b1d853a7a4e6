"""The repository's docs stay true to the code: every test the fault table names exists, in
a file its row names."""
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FAULTS = ROOT / "docs" / "faults.md"


def _test_files(row: str) -> list:
    """Test files a table row names, by path or by file name."""
    files = []
    for name in re.findall(r"(?:tests/[\w/]+/)?test_\w+\.py", row):
        found = [ROOT / name] if "/" in name else list((ROOT / "tests").rglob(name))
        assert found and all(f.is_file() for f in found), f"no test file {name}: {row[:80]}"
        files += found
    return files


def test_every_test_the_fault_table_names_exists():
    rows = [line for line in FAULTS.read_text().splitlines()
            if line.startswith("| ") and "test_" in line]
    assert len(rows) >= 25
    for row in rows:
        files = _test_files(row)
        defined = {m for f in files for m in re.findall(r"^def (test_\w+)", f.read_text(),
                                                        re.MULTILINE)}
        named = set(re.findall(r"::(test_\w+)", row))
        assert named <= defined, f"{sorted(named - defined)} not in {[f.name for f in files]}"


def test_the_users_docs_cite_only_what_the_repository_holds():
    """README, notebooks and the packages' docstrings cite no file of the developers'
    shared folder (DESIGN.md, STYLE.md): a user has only the repository."""
    sources = [p for package in ("models", "controllers", "ocp")
               for p in sorted((ROOT / package).rglob("*.py"))]
    for path in [ROOT / "README.md", *sorted((ROOT / "notebooks").glob("*.ipynb")), *sources]:
        text = path.read_text()
        for name in ("DESIGN.md", "STYLE.md"):
            assert name not in text, f"{path.name} cites {name}"
