"""The study runner and the `lowdisc` command: resume, atomic results, bad input."""

import json

import pytest

pytest.importorskip("mitsuba")

from lowdisc import cli  # noqa: E402
from lowdisc.study import run_study, store  # noqa: E402
from lowdisc.study.specs import StudyConfig  # noqa: E402


def tiny_config():
    c = StudyConfig.quick()
    c.size, c.spp, c.seeds, c.repeats = 16, (4,), (0,), 1
    c.samplers = ("sobol", "independent")
    c.parts = ("patterns",)
    c.discrepancy_pixels = 2
    return c


def test_study_writes_data_then_report_and_resumes(tmp_path, variant):
    config = tiny_config()
    first = run_study(config, tmp_path, variant=variant, progress=False)
    jobs = first["ran"]
    assert jobs == 2 * 2 + 2        # 2 patterns x 2 samplers renders + 2 point-set jobs
    rows = json.loads((tmp_path / "results.json").read_text())
    renders = [r for r in rows if r["part"] == "patterns"]
    need = {"pattern", "sampler", "scramble", "spp", "spp_rendered", "seed", "variant",
            "time_s", "rmse_exact", "rmse_paper_reference"}
    assert renders and all(need <= set(r) for r in renders)
    assert all((tmp_path / r["image"]).is_file() for r in renders)
    assert (tmp_path / "results.csv").is_file()
    assert "Tables 1-2" in (tmp_path / "report.md").read_text()
    assert (tmp_path / "report.html").read_text().startswith("<!DOCTYPE html>")
    again = run_study(config, tmp_path, variant=variant, progress=False)
    assert again["ran"] == 0 and again["skipped"] == jobs


def test_interrupted_study_keeps_finished_jobs_and_resumes(tmp_path, variant, monkeypatch):
    from lowdisc.study import runner
    config = tiny_config()
    real = runner.run_jobs
    calls = {"n": 0}

    def interrupt_after_two(jobs, st, variant_for, progress=True, **kwargs):
        for job in jobs:
            fn = job.run

            def wrapped(v, fn=fn):
                calls["n"] += 1
                if calls["n"] == 3:
                    raise KeyboardInterrupt
                return fn(v)
            job.run = wrapped
        return real(jobs, st, variant_for, progress, **kwargs)

    monkeypatch.setattr("lowdisc.study.run_jobs", interrupt_after_two)
    with pytest.raises(KeyboardInterrupt):
        run_study(config, tmp_path, variant=variant, progress=False)
    monkeypatch.undo()
    finished = list((tmp_path / "rows").glob("*.json"))
    assert len(finished) == 2
    assert not [p for p in (tmp_path / "rows").iterdir() if p.suffix == ".part"]
    resumed = run_study(config, tmp_path, variant=variant, progress=False)
    assert resumed["skipped"] == 2 and resumed["ran"] == 4


def test_half_written_row_is_not_finished(tmp_path):
    st = store.ResultStore(tmp_path)
    st.check_writable()
    jid = store.job_id(kind="render", scene="x", sampler="y")
    (tmp_path / "rows" / f".{jid}.json.abc.part").write_text("{ half")
    assert not st.done(jid)
    row = {"a": 1, "job": jid, "protocol": store.STORE_PROTOCOL, "timing_group": jid,
           "timing_run": "r"}
    st.put(jid, [row])
    assert st.done(jid) and st.get(jid) == [row]


def test_job_ids_are_stable_and_distinct():
    a = store.job_id(kind="render", scene="zoneplate", sampler="sobol", spp=16)
    assert a == store.job_id(spp=16, sampler="sobol", scene="zoneplate", kind="render")
    assert a != store.job_id(kind="render", scene="zoneplate", sampler="sobol", spp=64)


@pytest.mark.parametrize("args,needle", [
    (["study", "--samplers", "sobol,bogus"], "unknown sampler 'bogus'"),
    (["study", "--scenes", "nosuchscene"], "unknown scene"),
    (["study", "--spp", "16,0"], "--spp values must be positive"),
    (["study", "--spp", "a,b"], "--spp takes integers"),
    (["study", "--seeds", "0"], "--seeds must be at least 1"),
    (["study", "--variant", "llvm_ad_bogus"], "unknown Mitsuba variant"),
    (["study", "--parts", "patterns,colours"], "unknown part 'colours'"),
])
def test_bad_input_exits_2_with_one_line_and_loses_nothing(tmp_path, capsys, args, needle):
    keep = tmp_path / "rows" / "earlier.json"
    keep.parent.mkdir(parents=True)
    keep.write_text("[]")
    code = cli.main(args + ["--out", str(tmp_path)])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and needle in err, err
    assert keep.read_text() == "[]"


def test_run_study_takes_a_scheduler_or_workers_not_both(tmp_path):
    with pytest.raises(ValueError, match="not both"):
        run_study(StudyConfig.quick(), tmp_path / "s", scheduler="tcp://127.0.0.1:9",
                  workers=2)
    assert not (tmp_path / "s").exists()


def test_unwritable_output_dir_exits_2(tmp_path, capsys):
    blocked = tmp_path / "file"
    blocked.write_text("not a directory")
    code = cli.main(["study", "--out", str(blocked / "sub")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "not writable" in err and len(err.splitlines()) == 1


def test_sequences_command_writes_table_and_plot(tmp_path, capsys):
    code = cli.main(["sequences", "--n", "16,64", "--plot-n", "64", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert code == 0
    lines = (tmp_path / "sequences.csv").read_text().strip().splitlines()
    assert len(lines) == 1 + 7 * 2
    assert (tmp_path / "sequences.png").stat().st_size > 1000
    assert "sobol" in out and "jittered" in out


def test_progress_logs_one_line_per_finished_job_without_a_terminal():
    import io
    from lowdisc.study.runner import Progress
    log = io.StringIO()
    bar = Progress(3, stream=log)
    bar.show(0, "job a")            # started
    bar.show(1, "job a")            # finished
    bar.show(1, "job b")            # started
    bar.note("a note")
    bar.show(2, "job b")
    bar.close()
    lines = log.getvalue().splitlines()
    assert [line.split("]")[1].split()[0] for line in lines if "]" in line] == \
        ["0/3", "1/3", "2/3"]
    assert lines[2] == "a note" and len(lines) == 4
