"""No scene is freed inside a trace (lowdisc.tracing), and the Dr.Jit bug that makes this
matter, documented where it lives.

The failures abort the whole process, so those cases run in subprocesses
(tests/scripts/). The upstream cases skip, saying so, once Dr.Jit stops aborting.
"""

import gc
import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import use_variant

import lowdisc
from lowdisc.study.runner import Job, run_jobs
from lowdisc.study.store import ResultStore

SCRIPTS = Path(__file__).parent / "scripts"
UPSTREAM_FIXED = ("Dr.Jit no longer aborts on a callable called with one and with several "
                  "targets in one kernel: the upstream bug is fixed, and lowdisc.tracing's "
                  "guard could go")


def run_script(name, *args):
    env = dict(os.environ, PYTHONHASHSEED="0")
    return subprocess.run([sys.executable, str(SCRIPTS / name), *args], capture_output=True,
                          text=True, timeout=600, env=env)


@pytest.fixture(scope="module")
def llvm():
    use_variant("llvm_ad_rgb")   # skips, saying why, without a working llvm variant


def test_drjit_aborts_on_one_body_called_with_one_and_several_targets(llvm):
    """Known upstream bug (Dr.Jit 1.3-1.5, LLVM backend): recorded here, skipped once fixed."""
    done = run_script("drjit_callable_redefinition.py")
    if done.returncode == 0:
        pytest.skip(UPSTREAM_FIXED)
    assert done.returncode < 0 or done.returncode == 134, done.returncode
    assert "invalid redefinition of function" in done.stderr + done.stdout


def test_collection_inside_a_lowdisc_trace_frees_no_registered_scene(llvm):
    """A stale scene in a reference cycle and a collection forced inside the trace of a
    lowdisc_direct render: the guard holds the collector off, the render completes."""
    done = run_script("stale_scene_render.py", "guarded")
    assert done.returncode == 0, done.stderr[-3000:]
    assert "rendered, mean" in done.stdout
    assert "inside the trace" not in done.stderr     # the collector did not run there


def test_the_same_render_without_the_guard_aborts(llvm):
    """The control: with the guard neutralised, the same collection frees the stale scene
    between two emitter calls of one kernel, and Dr.Jit aborts. (So the test above tests
    the guard, not luck.)"""
    done = run_script("stale_scene_render.py", "unguarded")
    assert "inside the trace" in done.stderr
    if done.returncode == 0:
        pytest.skip(UPSTREAM_FIXED)
    assert "invalid redefinition of function" in done.stderr + done.stdout


def test_render_guard_nests_and_restores_the_collector():
    assert gc.isenabled()
    with lowdisc.render_guard():
        assert not gc.isenabled() and lowdisc.tracing.guarded()
        with lowdisc.render_guard():
            assert not gc.isenabled()
        assert not gc.isenabled()
        with pytest.raises(RuntimeError, match="inside render_guard"):
            lowdisc.free_garbage()
    assert gc.isenabled() and not lowdisc.tracing.guarded()
    with pytest.raises(ValueError):
        with lowdisc.render_guard():
            raise ValueError("inside")
    assert gc.isenabled()
    gc.disable()
    try:
        with lowdisc.render_guard():
            pass
        assert not gc.isenabled()             # a collector the user turned off stays off
    finally:
        gc.enable()


class Tracked:
    """An object whose end is recorded, kept only by a reference cycle."""
    def __init__(self, log, name):
        self.log, self.name, self.me = log, name, self

    def __del__(self):
        self.log.append(f"freed {self.name}")


def test_runner_frees_each_jobs_garbage_before_the_next_job(tmp_path):
    log = []

    def job(name):
        def run(variant):
            log.append(f"start {name}")
            Tracked(log, name)                 # garbage in a cycle, like a finished scene
            return [{"name": name}]
        return Job(name, "test", "mono", name, run)

    run_jobs([job("a"), job("b")], ResultStore(tmp_path), lambda colour: "none",
             progress=False)
    assert log[:3] == ["start a", "freed a", "start b"], log
    assert "freed b" in log
