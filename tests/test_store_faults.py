"""Faults injected into a study's result store: a rerun verifies what it keeps, redoes
broken jobs and says so in one line naming the file, and nothing is silently lost or wrong.

Most tests work on a copy of one tiny finished study (the ``template`` fixture, run once
per module) so that each fault costs only the rerun of the job it breaks.
"""

import os
import stat

import pytest

pytest.importorskip("mitsuba")

from lowdisc import images  # noqa: E402
from lowdisc.study import store  # noqa: E402


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


@pytest.mark.parametrize("umask", [0o022, 0o027])
def test_outputs_follow_the_umask(tmp_path, umask):
    import numpy as np
    old = os.umask(umask)
    try:
        store.atomic_write_text(tmp_path / "a.txt", "text")
        written = [tmp_path / "a.txt",
                   images.write_exr(tmp_path / "b.exr", np.zeros((2, 2), np.float32)),
                   images.write_png(tmp_path / "c.png", np.zeros((2, 2))),
                   images.write_error_png(tmp_path / "d.png", np.ones((2, 2)), np.zeros((2, 2)))]
        st = store.ResultStore(tmp_path)
        st.put("job", [{"a": 1}])
        written.append(st.row_path("job"))
    finally:
        os.umask(old)
    assert {p.name: _mode(p) for p in written} == {p.name: 0o666 & ~umask for p in written}
    assert not list(tmp_path.rglob("*.part"))


def test_figures_are_written_atomically_and_follow_the_umask(tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig = plt.figure()
    old = os.umask(0o027)
    try:
        path = images.save_figure(fig, tmp_path / "plots" / "f.png")
    finally:
        os.umask(old)
        plt.close(fig)
    assert path.read_bytes().startswith(b"\x89PNG") and _mode(path) == 0o640
    assert [p.name for p in path.parent.iterdir()] == ["f.png"]
