"""experiments/compare_studies.py, the refactoring check of docs/extending.md: two runs that
differ only where a run differs from any other (times, the run token, the machine) are
identical; a changed score, a missing row or a changed EXR is a difference that names the
field or file."""

import json
from pathlib import Path

import pytest
from conftest import load_script


@pytest.fixture(scope="module")
def compare():
    return load_script("compare_studies")


def study(root: Path, rows: list[dict], exr: bytes = b"exr") -> Path:
    (root / "rows").mkdir(parents=True)
    (root / "images").mkdir()
    for job in {r["job"] for r in rows}:
        (root / "rows" / f"{job}.json").write_text(json.dumps([r for r in rows
                                                               if r["job"] == job]))
    (root / "results.json").write_text(json.dumps(rows))
    (root / "images" / "a.exr").write_bytes(exr)
    return root


def row(job, rmse, run="r1", host="h1", time=1.0):
    return {"job": job, "protocol": 3, "timing_group": "g", "timing_run": run, "host": host,
            "rmse": rmse, "time_median_s": time, "time_ratio": time}


def test_two_runs_of_one_study_are_identical(compare, tmp_path, capsys):
    a = study(tmp_path / "a", [row("j1", 0.5), row("j1", 0.25), row("j2", float("nan"))])
    b = study(tmp_path / "b", [row("j1", 0.5, "r2", "h2", 2.0), row("j1", 0.25, "r2"),
                               row("j2", float("nan"), "r3", time=3.0)])
    assert compare.compare(a, b) == []
    assert compare.main([str(a), str(b)]) == 0
    assert "identical: 2 row files, 1 EXRs compared" in capsys.readouterr().out


def test_a_changed_score_a_missing_row_and_a_changed_image_are_named(compare, tmp_path):
    a = study(tmp_path / "a", [row("j1", 0.5), row("j1", 0.25), row("j2", 0.1)])
    b = study(tmp_path / "b", [row("j1", 0.5), row("j1", 0.3)], exr=b"other")
    problems = compare.compare(a, b)
    assert any("row 1 of job j1 differs in 1 field(s): rmse: 0.25 against 0.3" in p
               for p in problems), problems
    assert "row 0 of job j2 is only in" in " ".join(problems)
    assert any(p.startswith("row file only in") and "j2.json" in p for p in problems)
    assert "images/a.exr: differs" in problems
    assert compare.main([str(a), str(b)]) == 1
