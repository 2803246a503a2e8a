"""The study on a Dask LocalCluster: the same rows as a serial run, times only per timing
group, a killed worker losing nothing, and the command line's checks."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("mitsuba")
pytest.importorskip("distributed")

from lowdisc import cli  # noqa: E402
from lowdisc.study import runner, store  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def study_args(out, variant, *extra):
    return ["study", "--out", str(out), "--variant", variant, "--parts", "patterns",
            "--samplers", "sobol,independent,halton", "--size", "32", "--spp", "4,16",
            "--repeats", "2", "--quiet", *extra]


def _run(args):
    assert cli.main(args) == 0


@pytest.fixture(scope="module")
def serial(tmp_path_factory, variant):
    out = tmp_path_factory.mktemp("serial")
    _run(study_args(out, variant, "--jit-threads", "1"))
    return out


@pytest.fixture(scope="module")
def cluster(tmp_path_factory, variant):
    out = tmp_path_factory.mktemp("cluster")
    _run(study_args(out, variant, "--workers", "2", "--jit-threads", "1"))
    return out


def rows(out):
    return json.loads((out / "results.json").read_text())


def scored(out) -> dict:
    """{(job, k): the row without its times and where they were measured}"""
    return runner.scores(rows(out))


def differences(a: dict, b: dict) -> list:
    """(row, field, value in a, value in b) wherever two scored studies differ"""
    return [(key, f, a[key].get(f), b[key].get(f)) for key in a.keys() & b.keys()
            for f in a[key].keys() | b[key].keys() if a[key].get(f) != b[key].get(f)]


def test_a_cluster_run_scores_exactly_as_the_serial_run(serial, cluster):
    a, b = scored(serial), scored(cluster)
    assert a.keys() == b.keys() and len(a) == 18        # 12 renders x 1 seed + 6 point sets
    assert differences(a, b) == []
    images = [r["image"] for r in rows(serial) if r.get("image")]
    assert len(images) == 12
    for rel in images:                                  # bit-identical, not only close
        assert (serial / rel).read_bytes() == (cluster / rel).read_bytes(), rel


def test_times_come_in_groups_each_from_one_run_on_one_machine(cluster, variant):
    by_group = {}
    for row in rows(cluster):
        assert {"timing_group", "timing_run", "host", "device", "jit_threads"} <= set(row)
        by_group.setdefault(row["timing_group"], []).append(row)
    renders = {k: rs for k, rs in by_group.items() if k.startswith("render ")}
    # one group per (pattern, spp) of this variant, all samplers in it
    assert sorted(renders) == sorted(f"render {p} 32px {n}spp {variant}"
                                     for p in ("diagonal_grid", "zoneplate") for n in (4, 16))
    for key, rs in renders.items():
        assert {r["sampler"] for r in rs} == {"sobol", "independent", "halton"}, key
        assert len({r["timing_run"] for r in rs}) == 1, key
        assert len({(r["host"], r["device"], r["jit_threads"]) for r in rs}) == 1, key
        assert {r["jit_threads"] for r in rs} == {1}
    # a job without a group (a point set: nothing timed) is its own
    alone = [k for k, rs in by_group.items() if k.startswith("pointset")]
    assert alone and all(len(by_group[k]) == 1 for k in alone)
    assert len({r["timing_run"] for r in rows(cluster)}) == len(by_group)


def test_the_report_says_times_are_compared_within_groups(cluster):
    text = (cluster / "report.md").read_text()
    assert "timing group" in text


def test_groups_keep_their_jobs_together_in_a_seeded_order():
    def job(name, group):
        return runner.Job(name, "p", "mono", name, lambda v: [{}], timing_group=group)
    jobs = [job("a", "g1"), job("b", "g2"), job("c", "g1"), job("d", None), job("e", "g2")]
    groups = runner.timing_groups(jobs)
    assert [(g.key, [j.id for j in g.jobs]) for g in groups] == [
        ("g1", ["a", "c"]), ("g2", ["b", "e"]), ("d", ["d"])]
    many = runner.Group("g", [job(str(i), "g") for i in range(12)])
    order = [j.id for j in runner.group_order(many)]
    assert sorted(order) == sorted(j.id for j in many.jobs)      # a permutation ...
    assert order == [j.id for j in runner.group_order(many)]      # ... fixed by its seed
    assert order != [j.id for j in many.jobs]                     # ... that shuffles
    assert order != [j.id for j in runner.group_order(many, seed=2)]
    # the first job differs between groups: no sampler always runs first
    firsts = {runner.group_order(runner.Group(f"g{k}", many.jobs))[0].id for k in range(8)}
    assert len(firsts) > 1


def test_a_partly_finished_group_is_redone_whole(serial, tmp_path, variant, capfd):
    import shutil
    out = shutil.copytree(serial, tmp_path / "study")
    group = [r for r in rows(out) if r["timing_group"].startswith("render zoneplate 32px 16")]
    assert len(group) == 3
    victim = group[0]["job"]
    (out / "rows" / f"{victim}.json").unlink()
    capfd.readouterr()
    _run(study_args(out, variant))
    captured = capfd.readouterr()
    ran = int(re.search(r"(\d+) jobs run", captured.out).group(1))
    assert ran == 3                          # the group's three jobs, not only the lost one
    assert "redoing timing group 'render zoneplate 32px 16spp" in captured.err
    again = [r for r in rows(out) if r["timing_group"] == group[0]["timing_group"]]
    assert len({r["timing_run"] for r in again}) == 1
    assert differences(scored(out), scored(serial)) == []


def _workers(pid):
    import psutil
    return [p for p in psutil.Process(pid).children(recursive=True)
            if "spawn_main" in " ".join(p.cmdline())]


def test_killing_a_worker_mid_study_loses_and_duplicates_nothing(serial, tmp_path, variant):
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "lowdisc",
                             *study_args(out, variant, "--workers", "2", "--jit-threads", "1")],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    deadline = time.time() + 240
    while not list((out / "rows").glob("*.json")) and proc.poll() is None:
        assert time.time() < deadline, "the cluster study wrote no row in 240 s"
        time.sleep(0.05)
    workers = _workers(proc.pid)
    assert len(workers) == 2 and proc.poll() is None
    kept_before = len(list((out / "rows").glob("*.json")))
    workers[0].send_signal(signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 0, stderr
    assert kept_before < 18, "the kill came after the study had finished"
    assert len(list((out / "rows").glob("*.json"))) == 18
    keys = [(r["job"], r.get("seed")) for r in rows(out)]
    assert len(keys) == len(set(keys)) == 18                  # every row exactly once
    assert differences(scored(out), scored(serial)) == []
    st = store.ResultStore(out)
    assert all(st.check(p.stem) is None for p in (out / "rows").glob("*.json"))


@pytest.mark.parametrize("extra, needle", [
    (["--workers", "0"], "--workers must be at least 1"),
    (["--jit-threads", "0"], "--jit-threads must be at least 1"),
    (["--scheduler", "localhost:8786"], "Dask scheduler address such as tcp://"),
    (["--scheduler", "tcp://127.0.0.1:8786", "--workers", "2"], "give one of them"),
    (["--scheduler", ""], "--scheduler needs a value"),
    # addresses Dask cannot parse (they had given its traceback, exit 1, and the folder)
    (["--scheduler", "http://example"], "unknown scheme 'http'"),
    (["--scheduler", "tcp://:::"], "invalid address ':::'"),
])
def test_bad_cluster_options_exit_2_in_one_line(tmp_path, capsys, variant, extra, needle):
    assert cli.main(study_args(tmp_path / "s", variant, *extra)) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1, err
    assert not (tmp_path / "s").exists()                   # nothing written


def test_a_bad_scheduler_in_the_environment_is_one_line(tmp_path, capsys, variant,
                                                        monkeypatch):
    monkeypatch.setenv("LOWDISC_SCHEDULER", "http://x")
    assert cli.main(study_args(tmp_path / "s", variant)) == 2
    err = capsys.readouterr().err.strip()
    assert "$LOWDISC_SCHEDULER takes a Dask scheduler address" in err, err
    assert len(err.splitlines()) == 1 and not (tmp_path / "s").exists()
    assert not (tmp_path / "s" / "rows").exists() or not list((tmp_path / "s" / "rows").iterdir())


def test_an_unreachable_scheduler_is_one_line(tmp_path, capsys, variant, monkeypatch):
    monkeypatch.setenv("LOWDISC_SCHEDULER", "tcp://127.0.0.1:9")     # nothing listens there
    assert cli.main(study_args(tmp_path / "new" / "s", variant)) == 1
    err = capsys.readouterr().err.strip()
    assert "cannot reach the Dask scheduler at tcp://127.0.0.1:9" in err, err
    assert len(err.splitlines()) == 1
    # refused before the output folder (and its missing parent) is made: it had left an
    # empty rows/ behind
    assert list(tmp_path.iterdir()) == []


def test_a_worker_that_cannot_see_the_study_folder_says_so(tmp_path):
    from lowdisc.study import distributed
    group = runner.Group("g", [])
    with pytest.raises(distributed.ClusterError, match="cannot see the study folder"):
        distributed.run_group_task(group, {"mono": "x", "rgb": "y"}, None,
                                   str(tmp_path / "elsewhere"))


# -- the executor itself: shared references, order, the workers' allocator ---------------

@pytest.fixture(scope="module")
def two_workers(variant):
    from lowdisc.study import distributed
    with distributed.Cluster(workers=2, jit_threads=1) as c:
        yield c


def _append(path, text, variant=None):
    with open(path, "a") as f:
        f.write(text + "\n")


def _job_reading(need_file, log, name, variant):
    assert Path(need_file).is_file(), "the job ran before the reference it needs"
    _append(log, f"job {name}")
    return [{"part": "p", "value": 1}]


def _failing_make(variant):
    raise ValueError("this reference cannot be made")


class _Store:
    def __init__(self, root):
        self.root, self.put_rows = Path(root), {}
        (self.root / "rows").mkdir(parents=True, exist_ok=True)

    def put(self, job_id, rows):
        assert job_id not in self.put_rows
        self.put_rows[job_id] = rows


def _execute(cluster, variant, groups, root):
    import cloudpickle
    cloudpickle.register_pickle_by_value(sys.modules[__name__])   # the workers cannot
    st = _Store(root)                                             # import this module
    cluster.executor({"mono": variant, "rgb": variant})(
        groups, st, None, lambda job: None, lambda job: None)
    return st


def test_a_shared_reference_is_made_once_before_the_groups_that_read_it(two_workers, variant,
                                                                        tmp_path):
    import functools
    log, made = tmp_path / "log.txt", tmp_path / "reference.txt"
    need = runner.Need("the reference", "mono",
                       functools.partial(_append, made, "made"), cost=1)
    groups = []
    for g in range(4):             # four groups that may start together on two workers
        jobs = [runner.Job(f"j{g}{k}", "p", "mono", "d",
                           functools.partial(_job_reading, made, log, f"{g}{k}"),
                           timing_group=f"g{g}", needs=(need,), cost=g + 1)
                for k in range(2)]
        groups.append(runner.Group(f"g{g}", jobs))
    st = _execute(two_workers, variant, groups, tmp_path / "study")
    assert made.read_text() == "made\n"                          # once, on one worker
    assert sorted(st.put_rows) == sorted(j.id for g in groups for j in g.jobs)
    assert len(log.read_text().splitlines()) == 8


def test_a_reference_that_fails_fails_the_study_with_its_own_error(two_workers, variant,
                                                                   tmp_path):
    import functools
    need = runner.Need("broken", "mono", _failing_make)
    job = runner.Job("j", "p", "mono", "d",
                     functools.partial(_job_reading, tmp_path / "x", tmp_path / "log", "j"),
                     timing_group="g", needs=(need,))
    with pytest.raises(ValueError, match="this reference cannot be made"):
        _execute(two_workers, variant, [runner.Group("g", [job])], tmp_path / "study")
    assert not (tmp_path / "log").exists()                       # the job never ran


def test_groups_are_handed_out_costliest_first():
    from lowdisc.study import distributed

    def group(key, *costs):
        return runner.Group(key, [runner.Job(f"{key}{i}", "p", "mono", "d", None, cost=c)
                                  for i, c in enumerate(costs)])
    groups = [group("a", 1, 1), group("b", 5), group("c", 1, 1), group("d", 0.5, 9)]
    assert [g.key for g in distributed.costliest_first(groups)] == ["d", "b", "a", "c"]


@pytest.mark.parametrize("which", ["quick", "full"])
def test_every_study_job_has_a_cost_and_long_groups_go_first(which, tmp_path):
    """Every job of the study states its cost (the default, 1.0, would send it last
    whatever it costs), and in the order the quick and full studies are handed out, the
    patterns' groups of the highest count come before those of the lowest."""
    from lowdisc.study import StudyConfig, build_jobs, distributed
    jobs = build_jobs(getattr(StudyConfig, which)(), tmp_path)
    assert [j.description for j in jobs if j.cost < runner.RENDER_OVERHEAD] == []
    order = distributed.costliest_first(runner.timing_groups(jobs))
    pattern_spp = [(k, int(re.search(r"(\d+)spp", g.key).group(1)))
                   for k, g in enumerate(order)
                   if g.jobs[0].part == "patterns" and re.search(r"(\d+)spp", g.key)]
    top, low = max(n for _, n in pattern_spp), min(n for _, n in pattern_spp)
    assert max(k for k, n in pattern_spp if n == top) < \
        min(k for k, n in pattern_spp if n == low), [(order[k].key, n) for k, n in pattern_spp]


def test_workers_allocate_memory_as_a_serial_run_does(two_workers):
    # a nanny's MALLOC_TRIM_THRESHOLD_ fixes glibc's mmap threshold at 128 KiB, which made
    # the numpy-heavy jobs 1.3-1.7x slower on a worker than in-process
    values = two_workers.client.run(os.environ.get, "MALLOC_TRIM_THRESHOLD_")
    assert len(values) == 2 and set(values.values()) == {None}


ALLOCATOR_PROBE = """
import ctypes, sys
libc = ctypes.CDLL(None)
try:
    libc.mallopt, libc.mallinfo2
except AttributeError:
    print("no-glibc"); sys.exit(0)
class Info(ctypes.Structure):          # glibc's struct mallinfo2: ten size_t counters
    _fields_ = [(n, ctypes.c_size_t) for n in ("arena", "ordblks", "smblks", "hblks",
                "hblkhd", "usmblks", "fsmblks", "uordblks", "fordblks", "keepcost")]
libc.mallinfo2.restype = Info
libc.malloc.restype = ctypes.c_void_p
libc.free.argtypes = [ctypes.c_void_p]
def mmapped(nbytes):                   # blocks glibc serves by mmap while one is held
    before = libc.mallinfo2().hblks
    p = libc.malloc(nbytes)
    held = libc.mallinfo2().hblks - before
    libc.free(p)
    return held
mmapped(1 << 20)                       # (unset variable: glibc raises its threshold here)
changed = None
if sys.argv[1] == "undo":
    from lowdisc.study import distributed
    changed = distributed._allocator_as_in_process()
print(changed, mmapped(1 << 20))
"""


def test_a_worker_started_with_a_trim_threshold_sets_the_allocator_back(monkeypatch):
    """With MALLOC_TRIM_THRESHOLD_ set (as Dask's nanny sets it) glibc serves every 1 MiB
    block by mmap; after _allocator_as_in_process it serves it from the heap, as in a
    process without the variable. In subprocesses: mallopt changes the whole process."""
    from lowdisc.study import distributed
    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    assert distributed._allocator_as_in_process() is False       # nothing to undo
    env = dict(os.environ, MALLOC_TRIM_THRESHOLD_="65536",
               PYTHONPATH=str(Path(__file__).resolve().parents[1] / "plugins"))

    def probe(mode):
        return subprocess.run([sys.executable, "-c", ALLOCATOR_PROBE, mode], env=env,
                              capture_output=True, text=True, check=True).stdout.split()
    left = probe("leave")
    if left == ["no-glibc"]:
        pytest.skip("no glibc mallopt/mallinfo2 here")
    assert left == ["None", "1"], left              # the variable pins mmap for 1 MiB
    assert probe("undo") == ["True", "0"]           # undone: from the heap again


