"""Faults injected into a study's result store: a rerun verifies what it keeps, redoes
broken jobs and says so in one line naming the file, and nothing is silently lost or wrong.

Most tests work on a copy of one tiny finished study (the ``template`` fixture, run once
per module) so that each fault costs only the rerun of the job it breaks.
"""

import json
import os
import re
import shutil
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import jit_variant

pytest.importorskip("mitsuba")

from lowdisc import images  # noqa: E402
from lowdisc.study import report, run_study, store  # noqa: E402
from lowdisc.study.specs import StudyConfig  # noqa: E402

UMASK = 0o027       # the template study runs under it (not the usual 022, to tell them apart)


def tiny_config():
    c = StudyConfig.quick()
    c.size, c.spp, c.seeds, c.repeats = 16, (4,), (0,), 1
    c.samplers, c.patterns, c.parts = ("sobol", "independent"), ("zoneplate",), ("patterns",)
    c.discrepancy_pixels = 2
    return c


@pytest.fixture(scope="module")
def template(tmp_path_factory, variant):
    """A finished tiny study (2 renders, 2 point sets), run under UMASK."""
    out = tmp_path_factory.mktemp("template")
    old = os.umask(UMASK)
    try:
        assert run_study(tiny_config(), out, variant=variant, progress=False)["ran"] == 4
    finally:
        os.umask(old)
    return out


@pytest.fixture
def study(template, tmp_path):
    """A copy of the template study to break."""
    return shutil.copytree(template, tmp_path / "study")


def rerun(out, variant, capfd):
    """Run the tiny study again in ``out``: (counts, stderr lines). capfd, not capsys:
    OpenEXR would print to the file descriptors themselves."""
    capfd.readouterr()
    counts = run_study(tiny_config(), out, variant=variant, progress=False)
    return counts, capfd.readouterr().err.splitlines()


def sobol_render(out):
    """(job id, rows) of the template's sobol render job."""
    for path in sorted((out / "rows").glob("render-sobol-*.json")):
        return path.stem, json.loads(path.read_text())
    raise AssertionError("no sobol render row")


def results(out):
    return json.loads((out / "results.json").read_text())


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


def test_a_whole_study_follows_the_umask(template):
    modes = {str(p.relative_to(template)): _mode(p) for p in template.rglob("*") if p.is_file()}
    assert len(modes) > 10 and set(modes.values()) == {0o666 & ~UMASK}, modes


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


def _empty_object(study, jid, image):
    (study / "rows" / f"{jid}.json").write_text("{}")


def _empty_list(study, jid, image):
    (study / "rows" / f"{jid}.json").write_text("[]")


def _truncated_row(study, jid, image):
    row = study / "rows" / f"{jid}.json"
    row.write_bytes(row.read_bytes()[:50])


def _deleted_image(study, jid, image):
    (study / image).unlink()


def _truncated_image(study, jid, image):
    path = study / image
    path.write_bytes(path.read_bytes()[:400])


@pytest.mark.parametrize("damage,says", [
    (_empty_object, "rows/{jid}.json holds a JSON dict, not a list of rows"),
    (_empty_list, "rows/{jid}.json holds no rows"),
    (_truncated_row, "rows/{jid}.json is not valid JSON"),
    (_deleted_image, "{image} is missing"),
    (_truncated_image, "{image} is not a readable EXR"),
])
def test_a_broken_job_is_redone_and_named_in_one_line(study, template, variant, capfd,
                                                      damage, says):
    jid, rows = sobol_render(study)
    image = rows[0]["image"]
    damage(study, jid, image)
    counts, err = rerun(study, variant, capfd)
    # the job and the other job of its timing group (sobol and independent, one spp)
    assert counts["ran"] == 2 and counts["skipped"] == 2
    assert len(err) == 1 and err[0].startswith(f"lowdisc: redoing {jid}: "
                                               + says.format(jid=jid, image=image)), err
    assert "and with it its timing group 'render zoneplate 16px 4spp" in err[0]
    assert images.read_exr(study / image).shape == (16, 16)   # rebuilt
    assert store.ResultStore(study).done(jid)
    assert len(results(study)) == len(results(template))
    assert (study / "previews" / f"{Path(image).stem}.png").is_file()


def test_an_intact_study_is_kept_whole(study, variant, capfd):
    counts, err = rerun(study, variant, capfd)
    assert counts["ran"] == 0 and counts["skipped"] == 4 and err == []


def test_report_skips_a_preview_whose_image_is_gone(study, capfd):
    rows = results(study)
    lost = next(r["image"] for r in rows if r.get("image"))
    (study / lost).unlink()
    capfd.readouterr()
    report.write_report(tiny_config(), rows, study)     # must not raise
    err = capfd.readouterr().err.splitlines()
    assert err == [f"lowdisc: report: no preview, {lost} is missing"]
    assert f"no preview ({lost} is missing)" in (study / "report.md").read_text()


def test_store_errors_name_the_file_in_one_line(tmp_path):
    st = store.ResultStore(tmp_path)
    st.put("a", [{"x": 1, "job": "a", "protocol": store.STORE_PROTOCOL,
                  "timing_group": "a", "timing_run": "r"}])
    assert st.check("a") is None
    (tmp_path / "rows" / "a.json").write_text('[{"x": 1}')
    with pytest.raises(store.StoreError, match=r"^rows/a\.json is not valid JSON"):
        st.get("a")
    assert st.check("never-run") == "rows/never-run.json is missing"
    with pytest.raises(ValueError, match="not a non-empty list of rows"):
        st.put("b", [])


def _fig12(**kw):
    from lowdisc.study import part_adaptive as progressive
    return progressive.fig12_job(("sobol", "gfsr"), **kw)


def _sphere_figures(**kw):
    from lowdisc.study import part_lights as lights
    return lights.figures_job(counts=(16,), **kw)


def _adaptive(**kw):
    from lowdisc.study import part_adaptive as progressive
    from lowdisc.study.specs import spec
    return progressive.adaptive_job("zoneplate", spec("sobol"), size=8, uniform_spp=(8,),
                                    targets=(0.1,), max_spp=16, replicates=2, seeds=(0,),
                                    **kw)


@pytest.mark.parametrize("job,colour", [(_fig12, "rgb"), (_sphere_figures, "rgb"),
                                        (_adaptive, "mono")])
def test_jobs_name_every_file_they_write(tmp_path, job, colour):
    """What a rerun verifies is what the rows name (store.FILE_KEYS): a file a job writes
    without naming it could be lost unnoticed."""
    from lowdisc import variants
    try:
        name = variants.set_variant(variants.in_colour(jit_variant(colour), colour))
    except variants.VariantError as err:
        pytest.skip(str(err))
    rows = job(variant=name, out_dir=tmp_path)
    written = {str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*") if p.is_file()}
    assert set(store.files_of(rows)) == written


def test_a_truncated_reference_is_recomputed(study, template, variant, capfd):
    jid, rows = sobol_render(study)
    (reference,) = (study / "references").glob("*.exr")
    reference.write_bytes(reference.read_bytes()[:300])
    (study / "rows" / f"{jid}.json").unlink()       # a job that needs the reference
    counts, err = rerun(study, variant, capfd)
    assert counts["ran"] == 2                       # with the other job of its timing group
    assert len(err) == 2 and err[0].startswith("lowdisc: redoing timing group "), err
    assert err[1].startswith(
        f"lowdisc: recomputing a reference: {reference} is not a readable EXR"), err
    again = store.ResultStore(study).get(jid)
    assert again[0]["rmse_paper_reference"] == rows[0]["rmse_paper_reference"]
    assert (images.read_exr(reference) == images.read_exr(template / "references" /
                                                          reference.name)).all()


def test_a_damaged_light_reference_is_recomputed(tmp_path, capfd):
    from lowdisc import variants
    from lowdisc.study import part_lights as lights
    try:
        variants.set_variant(variants.in_colour(jit_variant("rgb"), "rgb"))
    except variants.VariantError as err:
        pytest.skip(str(err))
    ref, _ = lights.reference("cornell_box", 4, tmp_path, spp=2)
    (path,) = (tmp_path / "references").glob("*.exr")
    path.write_bytes(b"not an EXR")
    capfd.readouterr()
    again, _ = lights.reference("cornell_box", 4, tmp_path, spp=2)
    err = capfd.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith(f"lowdisc: recomputing a reference: {path} "), err
    assert (again == ref).all() and (images.read_exr(path) == ref).all()


def _file(path, age_s=0.0):
    """A file at ``path`` last written ``age_s`` seconds ago."""
    path.write_text("half")
    t = time.time() - age_s
    os.utime(path, (t, t))
    return path


def test_stale_temporaries_are_removed_and_live_ones_kept(study, variant, capfd):
    stale = [_file(study / "rows" / ".x.json.abcd1234.part", 3600),
             _file(study / "images" / ".y.exr.0123abcd.part", 3600),
             _file(study / ".results.json.k3j_9xzq.part", 3600)]
    live = _file(study / "rows" / ".z.json.5678abcd.part")     # another study's write
    others = [_file(study / "rows" / "notes.part", 3600),       # not our temporaries
              _file(study / "images" / ".keep.part", 3600)]
    counts, err = rerun(study, variant, capfd)
    assert counts["ran"] == 0
    assert not any(p.exists() for p in stale)
    assert live.exists() and all(p.exists() for p in others)
    assert len(err) == 1 and err[0].startswith(
        "lowdisc: removed 3 temporary file(s) left by an interrupted run: "), err


def _cli_study(out, variant, samplers):
    return ["study", "--parts", "patterns", "--scenes", "zoneplate", "--samplers", samplers,
            "--size", "16", "--spp", "4", "--seeds", "1", "--repeats", "1",
            "--variant", variant, "--out", str(out), "--quiet"]


def _start(args):
    import lowdisc
    env = {**os.environ, "PYTHONPATH": str(Path(lowdisc.__file__).parents[1])}
    return subprocess.Popen([sys.executable, "-m", "lowdisc.cli", *args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _resume(args, capsys):
    from lowdisc import cli
    capsys.readouterr()
    assert cli.main(args) == 0
    out = capsys.readouterr()
    ran, kept = re.search(r"(\d+) jobs run, (\d+) kept from before", out.out).groups()
    return int(ran), int(kept), out.err


def test_a_killed_study_resumes_and_its_temporaries_go(tmp_path, variant, capsys,
                                                       monkeypatch):
    args = _cli_study(tmp_path, variant, "sobol,independent,halton,gfsr")   # 8 jobs
    proc = _start(args)
    deadline = time.time() + 120
    while len(list((tmp_path / "rows").glob("*.json"))) < 2 and proc.poll() is None:
        assert time.time() < deadline, "the study wrote no rows in 120 s"
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.communicate()
    kept = [p.stem for p in (tmp_path / "rows").glob("*.json")]
    assert 2 <= len(kept) < 8, "the kill came after the study had finished"
    st = store.ResultStore(tmp_path)
    assert all(st.check(jid) is None for jid in kept)       # nothing half-written
    monkeypatch.setattr(store, "STALE_TEMP_S", 0, raising=False)   # the kill left them
    ran, skipped, err = _resume(args, capsys)
    rows = json.loads((tmp_path / "results.json").read_text())
    assert len(rows) == 8
    # kept jobs are kept unless their timing group was cut short (then redone whole)
    group_of = {r["job"]: r["timing_group"] for r in rows}
    whole = [j for j in kept if all(k in kept for k, g in group_of.items()
                                    if g == group_of[j])]
    assert skipped == len(whole) and ran + skipped == 8, err
    assert not list(tmp_path.rglob("*.part"))


def _runs_per_group(out):
    runs = {}
    for row in results(out):
        runs.setdefault(row["timing_group"], set()).add(row["timing_run"])
    return runs


def test_two_studies_into_one_folder_at_once(tmp_path, variant, capsys):
    """The second run waits for the first (the folder's lock) and then keeps what it
    finished: the jobs are done once, every timing group from one run. (Unlocked, both
    runs did every job and groups ended up with rows of both.)"""
    args = _cli_study(tmp_path, variant, "sobol,independent")       # 4 jobs
    procs = [_start(args), _start(args)]
    ran = 0
    for proc in procs:
        out, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err
        assert err in ("", ) or re.fullmatch(
            r"lowdisc: waiting for the study running into .* \(process \d+\) to finish; "
            r"then the jobs it finished are kept\n", err), err
        ran += int(re.search(r"(\d+) jobs run", out).group(1))
    assert ran == 4                                        # not 8: no job done twice
    assert not list(tmp_path.rglob("*.part"))
    assert all(len(r) == 1 for r in _runs_per_group(tmp_path).values())
    ran, skipped, err = _resume(args, capsys)
    assert (ran, skipped, err) == (0, 4, "")


def test_a_waiter_names_the_holder_even_while_it_writes_its_number(tmp_path):
    """The holder writes its number just after taking the lock: a second run that reads
    the file in between found it empty and said "process ?" (seen in CI). It reads again
    until the number is there; an old, longer number never shows through."""
    import os
    import threading
    path = tmp_path / store.LOCK_NAME
    path.write_bytes(b"")
    fd = os.open(path, os.O_RDWR)
    try:
        late = threading.Timer(0.1, lambda: os.pwrite(fd, b"4242\n", 0))
        late.start()
        assert store._holder(fd) == "4242"
        late.join()
        reader = os.open(path, os.O_RDONLY)
        assert store._holder(reader, wait_s=0) == "4242"
        os.close(reader)
        os.ftruncate(fd, 0)
        assert store._holder(fd, wait_s=0.05) == "unknown"
    finally:
        os.close(fd)
    root = tmp_path / "s"
    root.mkdir()
    (root / store.LOCK_NAME).write_text("1234567\n")       # a longer number from before
    with store.ResultStore(root).lock():
        assert (root / store.LOCK_NAME).read_text() == f"{os.getpid()}\n"


def test_a_lock_file_another_user_made_is_locked_read_only(tmp_path, monkeypatch):
    """In a shared folder the lock file may be another user's (mode 0644): the lock is
    then taken on a read-only descriptor, and it still excludes a second holder."""
    import fcntl
    st = store.ResultStore(tmp_path)
    st.check_writable()
    (tmp_path / store.LOCK_NAME).write_text("")
    real = os.open

    def refusing(path, flags, *args):
        if str(path).endswith(store.LOCK_NAME) and flags & os.O_RDWR:
            raise PermissionError(13, "Permission denied", str(path))
        return real(path, flags, *args)
    monkeypatch.setattr(store.os, "open", refusing)
    notes = []
    with st.lock(notes.append):
        other = real(tmp_path / store.LOCK_NAME, os.O_RDONLY)
        try:
            with pytest.raises(BlockingIOError):
                fcntl.flock(other, fcntl.LOCK_EX | fcntl.LOCK_NB)
        finally:
            os.close(other)
    assert notes == []


def test_a_group_with_rows_of_several_runs_is_redone_whole(tmp_path, variant, capsys):
    """Run sobol + independent, then sobol + halton (which redoes sobol's group, sobol
    included), then sobol + independent again: sobol's row is the second run's,
    independent's the first's, so the group is redone whole, with a note, and its times
    come from one run again."""
    from lowdisc import cli
    for samplers in ("sobol,independent", "sobol,halton"):
        assert cli.main(_cli_study(tmp_path, variant, samplers)) == 0
    ran, skipped, err = _resume(_cli_study(tmp_path, variant, "sobol,independent"), capsys)
    assert ran == 2 and skipped == 2, (ran, skipped, err)      # the render group, whole
    assert "whole: its rows come from 2 runs of the group" in err, err
    assert all(len(r) == 1 for r in _runs_per_group(tmp_path).values())
    ran, skipped, err = _resume(_cli_study(tmp_path, variant, "sobol,independent"), capsys)
    assert (ran, skipped, err) == (0, 4, "")


def test_a_row_file_of_another_job_or_without_identity_is_redone(study, variant, capfd):
    """A row file copied over another job's, or one whose rows lack the keys the runner
    writes, is not that job's result: redone, naming the file (it had been kept, and
    the report showed the other job's numbers under this job's name)."""
    jid, _ = sobol_render(study)
    other = next(p for p in sorted((study / "rows").glob("render-independent-*.json")))
    shutil.copy(other, study / "rows" / f"{jid}.json")
    assert store.ResultStore(study).check(jid) == \
        f"rows/{jid}.json holds rows of job {other.stem!r}, not of {jid}"
    counts, err = rerun(study, variant, capfd)
    assert counts["ran"] >= 1 and any(f"rows/{jid}.json holds rows of job" in e for e in err)
    (study / "rows" / f"{jid}.json").write_text("[{}]")
    assert store.ResultStore(study).check(jid) == f"rows/{jid}.json holds a row without 'job'"
    counts, err = rerun(study, variant, capfd)
    assert counts["ran"] >= 1
    assert [r["sampler"] for r in results(study) if r["job"] == jid] == ["sobol"]


def test_rows_of_another_protocol_are_not_reused(study, template, variant, capfd,
                                                 monkeypatch):
    now = getattr(store, "STORE_PROTOCOL", 1)
    assert {r["protocol"] for r in results(template)} == {now}
    before = store.job_id(kind="render", scene="zoneplate", sampler="sobol", spp=4)
    monkeypatch.setattr(store, "STORE_PROTOCOL", now + 1, raising=False)   # new code
    assert store.job_id(kind="render", scene="zoneplate", sampler="sobol", spp=4) != before
    counts, err = rerun(study, variant, capfd)
    assert (counts["ran"], counts["skipped"]) == (4, 0) and err == []
    rows = results(study)
    assert len(rows) == len(results(template)) and {r["protocol"] for r in rows} == {now + 1}


def test_renders_in_another_variant_keep_their_own_images(tmp_path, variant):
    """A study rerun on another backend (llvm, then cuda) into the same folder must not
    overwrite the images the first run's rows point at."""
    from conftest import use_variant
    from lowdisc.study import part_patterns as patterns
    from lowdisc.study.specs import spec
    use_variant(variant)
    files = [patterns.render_job("zoneplate", spec("sobol"), 4, seeds=(0,), repeats=1,
                                 size=8, variant=name, out_dir=tmp_path)[0]["image"]
             for name in (variant, "cuda_ad_mono")]
    assert len(set(files)) == 2 and all((tmp_path / f).is_file() for f in files)


def test_probing_one_folder_from_many_writers_at_once_never_fails(tmp_path):
    # two studies started into one folder probe it together; with one shared probe name
    # one removed the other's probe and that study stopped "not writable" (seen in CI)
    import threading
    from lowdisc import atomic
    errors = []

    def probe():
        try:
            for _ in range(200):
                atomic.probe_writable(tmp_path / "rows")
        except OSError as err:
            errors.append(err)
    threads = [threading.Thread(target=probe) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    assert list((tmp_path / "rows").iterdir()) == []          # every probe removed


def test_a_probe_left_by_a_killed_process_is_a_stale_temporary(tmp_path, monkeypatch):
    # killed between creating and removing its probe: the name must be one that the
    # study's clean-up recognises (atomic.TEMP_NAME), or it stays for ever
    from lowdisc import atomic
    left = []
    real_unlink = Path.unlink

    def keep(self, *args, **kwargs):
        left.append(self)
    monkeypatch.setattr(Path, "unlink", keep)
    atomic.probe_writable(tmp_path)
    monkeypatch.setattr(Path, "unlink", real_unlink)
    assert len(left) == 1 and left[0].parent == tmp_path and left[0].is_file()
    assert atomic.TEMP_NAME.match(left[0].name), left[0].name
