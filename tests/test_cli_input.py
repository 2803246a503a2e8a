"""Bad command-line input: one line ``lowdisc: error: ...``, exit status 2, nothing
rendered or written; and options reaching every part they claim to (checked on the
configuration the command would run, without rendering)."""

import pytest

pytest.importorskip("mitsuba")

from lowdisc import cli  # noqa: E402


@pytest.fixture
def study(monkeypatch):
    """Calls ``lowdisc study``; records the config instead of rendering it."""
    monkeypatch.delenv("LOWDISC_VARIANT", raising=False)
    ran = []

    def fake_run_study(config, out_dir, variant=None, progress=True, **where):
        ran.append(config)
        return {"ran": 0, "skipped": 0, "rows": 0, "out_dir": str(out_dir)}
    monkeypatch.setattr("lowdisc.study.run_study", fake_run_study)
    return ran


def refused(args, out, capsys, *needles):
    """Run ``lowdisc`` with ``args``; assert exit 2, one stderr line holding every needle,
    and that the output directory was not even created."""
    code = cli.main(args + ["--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1 and err.startswith("lowdisc: error: "), err
    for needle in needles:
        assert needle in err, err
    assert not out.exists()
    return err


def accepted(args, out, capsys, study):
    """Run ``lowdisc study`` with ``args``; return (config it would run, stderr)."""
    assert cli.main(["study"] + args + ["--out", str(out)]) == 0
    assert len(study) == 1
    return study[0], capsys.readouterr().err


# -- duplicates and empty values ---------------------------------------------------

@pytest.mark.parametrize("args,needle", [
    (["study", "--spp", "4,4"], "--spp names 4 twice"),
    (["study", "--samplers", "sobol,sobol"], "--samplers names sobol twice"),
    (["study", "--scenes", "zoneplate,zoneplate"], "--scenes names zoneplate twice"),
    (["study", "--parts", "lights,lights"], "--parts names lights twice"),
    (["sequences", "--n", "16,16"], "--n names 16 twice"),
])
def test_duplicates_are_refused(tmp_path, capsys, study, args, needle):
    refused(args, tmp_path / "out", capsys, needle)
    assert not study


@pytest.mark.parametrize("args,needle", [
    (["study", "--samplers", ",,"], "--samplers has an empty entry"),
    (["study", "--samplers", "sobol,"], "--samplers has an empty entry"),
    (["study", "--samplers", ""], "--samplers needs"),
    (["study", "--parts", ""], "--parts needs"),
    (["study", "--scenes", " "], "--scenes needs"),
    (["study", "--spp", ""], "--spp needs"),
    (["study", "--variant", ""], "--variant needs a value"),
    (["sequences", "--n", ""], "--n needs"),
])
def test_empty_values_are_refused(tmp_path, capsys, study, args, needle):
    refused(args, tmp_path / "out", capsys, needle)
    assert not study


@pytest.mark.parametrize("command", ["study", "sequences"])
def test_empty_out_is_refused(tmp_path, capsys, study, monkeypatch, command):
    monkeypatch.chdir(tmp_path)
    code = cli.main([command, "--out", ""])
    err = capsys.readouterr().err.strip()
    assert code == 2 and err == "lowdisc: error: --out needs a value"
    assert not list(tmp_path.iterdir()) and not study


@pytest.mark.parametrize("command", ["study", "sequences"])
def test_out_that_is_a_file_is_refused(tmp_path, capsys, study, command):
    path = tmp_path / "results"
    path.write_text("keep")
    code = cli.main([command, "--out", str(path)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "is a file" in err, err
    assert path.read_text() == "keep" and not study


# -- options and the parts they apply to -------------------------------------------

def test_size_and_spp_reach_the_lights_part(tmp_path, capsys, study):
    from lowdisc.study import build_jobs
    config, _ = accepted(["--parts", "lights", "--size", "8", "--spp", "4"], tmp_path,
                         capsys, study)
    assert config.light_size == 8 and config.light_spp == (4,)
    renders = [j for j in build_jobs(config, tmp_path) if j.part == "lights"
               and j.description.endswith(" spp")]
    assert renders and all(j.description.endswith(" 4 spp") for j in renders)


def test_size_and_spp_reach_every_part(tmp_path, capsys, study):
    config, _ = accepted(["--size", "8", "--spp", "8,32"], tmp_path, capsys, study)
    assert config.size == config.light_size == config.adaptive_size == 8
    assert (config.spp == config.curve_spp == config.light_spp == config.table_spp
            == config.adaptive_uniform_spp == (8, 32))
    assert config.adaptive_max_spp == 32


def test_samplers_are_rendered_by_the_lights_part(tmp_path, capsys, study):
    # lattice is not among the quick lights part's own samplers: rendered all the same
    config, _ = accepted(["--parts", "lights", "--samplers", "lattice,stratified"], tmp_path,
                         capsys, study)
    assert config.light_samplers == ("lattice", "stratified")


@pytest.mark.parametrize("part", ["adaptive", "tables"])
def test_part_without_a_sampler_it_can_run_is_an_error(tmp_path, capsys, study, part):
    refused(["study", "--parts", part, "--samplers", "stratified"], tmp_path / "out",
            capsys, "--samplers stratified", f"the {part} part", "sobol")
    assert not study


def test_part_without_a_scene_is_an_error(tmp_path, capsys, study):
    refused(["study", "--parts", "lights", "--scenes", "zoneplate"], tmp_path / "out",
            capsys, "--scenes zoneplate", "the lights part", "cornell_box")
    assert not study


def test_without_parts_a_part_left_with_nothing_is_left_out_with_a_note(tmp_path, capsys,
                                                                         study):
    config, err = accepted(["--samplers", "stratified"], tmp_path, capsys, study)
    assert config.parts == ("patterns", "curves", "lights", "scenes")
    notes = err.strip().splitlines()
    assert len(notes) == 2 and all(n.startswith("lowdisc: note: leaving out the ")
                                   for n in notes), err
    assert "adaptive part" in notes[0] and "tables part" in notes[1]


def test_seeds_reach_the_scenes_part(tmp_path, capsys, study):
    config, err = accepted(["--parts", "scenes", "--seeds", "3"], tmp_path, capsys, study)
    assert config.scene_seeds == 3 and "note" not in err


def test_one_seed_leaves_the_scenes_part_out_unless_named(tmp_path, capsys, study):
    """Its bias test needs two seeds: without --parts the part is left out with a note,
    named it is an error."""
    config, err = accepted(["--seeds", "1"], tmp_path, capsys, study)
    assert "scenes" not in config.parts and "patterns" in config.parts
    assert "leaving out the scenes part" in err and "at least 2 seeds" in err
    refused(["study", "--parts", "scenes,patterns", "--seeds", "1"], tmp_path / "out2",
            capsys, "the scenes part needs at least 2 seeds")


def test_curves_with_one_sample_count_is_refused_or_left_out(tmp_path, capsys, study):
    # (it had run and written an empty plot and an empty slope table): named, an error;
    # in the default run, left out with a note, as a part without scenes is
    refused(["study", "--parts", "curves", "--spp", "4", "--size", "8"], tmp_path / "out",
            capsys, "the curves part needs at least two sample counts", "--spp 4")
    assert not study
    config, err = accepted(["--spp", "8", "--size", "8"], tmp_path / "out2", capsys, study)
    assert "curves" not in config.parts and "patterns" in config.parts
    assert "lowdisc: note: leaving out the curves part: the curves part needs at least " \
        "two sample counts" in err, err


def test_a_write_error_during_a_run_is_one_line(tmp_path, capsys, monkeypatch):
    """A disk that fills up (or a folder made read-only) under a running study: one line
    naming the file and the reason, exit 1, not a traceback."""
    import errno
    from lowdisc import atomic

    def full(path):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))
    real = atomic.replacing

    def replacing(path):
        if "images" in str(path):
            full(path)
        return real(path)
    monkeypatch.setattr(atomic, "replacing", replacing)
    code = cli.main(["study", "--parts", "patterns", "--size", "8", "--spp", "4",
                     "--seeds", "1", "--repeats", "1", "--samplers", "sobol",
                     "--scenes", "zoneplate", "--quiet", "--out", str(tmp_path / "s")])
    err = capsys.readouterr().err.strip()
    assert code == 1, err
    assert len(err.splitlines()) == 1 and err.startswith("lowdisc: error: cannot write or "
                                                         "read "), err
    assert "images" in err and "No space left on device" in err, err


@pytest.mark.parametrize("args,needle", [
    (["--workers", "0"], "--workers must be at least 1"),
    (["--jit-threads", "0"], "--jit-threads must be at least 1"),
    (["--scheduler", "foo"], "--scheduler takes a Dask scheduler address"),
])
def test_cluster_options_are_checked_before_anything_is_written(tmp_path, capsys, study,
                                                                args, needle):
    # refused() also checks that the output folder was not created (it was: rows/)
    refused(["study", "--parts", "patterns", "--size", "8"] + args, tmp_path / "out",
            capsys, needle)
    assert not study


def test_an_output_folder_that_cannot_be_searched_is_one_line(tmp_path, capsys, study,
                                                            monkeypatch):
    # (a folder without search permission; tests may run as root, who has every
    # permission, so the file system's refusal is simulated)
    import pathlib
    locked = tmp_path / "locked"
    real = pathlib.Path.exists

    def exists(self, *args, **kwargs):
        if locked in self.parents:
            raise PermissionError(13, "Permission denied", str(self))
        return real(self, *args, **kwargs)
    monkeypatch.setattr(pathlib.Path, "exists", exists)
    code = cli.main(["study", "--parts", "patterns", "--size", "8", "--out",
                     str(locked / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1, err
    assert "--out" in err and "cannot be used: Permission denied" in err, err
    assert not study


def test_an_output_folder_whose_rows_cannot_be_written_is_one_line(tmp_path, capsys, study):
    out = tmp_path / "out"
    out.mkdir()
    (out / "rows").write_text("a file where the study's rows/ folder goes")
    code = cli.main(["study", "--parts", "patterns", "--size", "8", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1, err
    assert f"output directory {out} is not writable: {out / 'rows'} is not a directory" \
        in err, err
    assert not study


def test_a_missing_output_folder_is_checked_without_being_made(tmp_path, capsys, study):
    out = tmp_path / "a" / "b"
    assert cli.main(["study", "--parts", "patterns", "--size", "8", "--out", str(out)]) == 0
    assert len(study) == 1 and not (tmp_path / "a").exists()   # the study makes it
    blocked = tmp_path / "file"
    blocked.write_text("")
    refused(["study", "--parts", "patterns", "--size", "8"], blocked / "sub", capsys,
            f"{blocked} is not a directory")


def test_sequences_refuses_a_bad_points_backend_in_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("LOWDISC_POINTS_BACKEND", "gpu")
    refused(["sequences", "--n", "4", "--plot-n", "4"], tmp_path / "out", capsys,
            "$LOWDISC_POINTS_BACKEND must be one of")


@pytest.mark.parametrize("args,needle", [
    (["--parts", "tables", "--seeds", "3"], "--seeds applies to"),
    (["--parts", "adaptive", "--repeats", "3"], "--repeats applies to"),
    (["--parts", "adaptive", "--spp", "12"], "the adaptive part renders 4 replicates"),
    (["--spp", "4"], "the adaptive part renders 4 replicates"),
    (["--parts", "tables", "--samplers", "sobol,stratified"], "--samplers names stratified"),
    (["--parts", "lights", "--scenes", "cornell_box,zoneplate"], "--scenes names zoneplate"),
])
def test_option_a_part_cannot_honour_is_refused(tmp_path, capsys, study, args, needle):
    refused(["study"] + args, tmp_path / "out", capsys, needle)
    assert not study


# -- bounds ----------------------------------------------------------------------

@pytest.mark.parametrize("args,needles", [
    (["--spp", "4294967296"], ["--spp values", "at most 1073741824", "got 4294967296"]),
    (["--size", "100000"], ["--size must be", "at most 2048", "got 100000"]),
    (["--size", "0"], ["--size must be at least 1"]),
    (["--seeds", "1099511627776"], ["--seeds must be", "at most 977"]),
    (["--repeats", "1000000000000"], ["--repeats must be", "at most 1000"]),
    (["--repeats", "-1"], ["--repeats must be at least 1"]),
    # one pass of 128 x 128 pixels at 100000 spp: beyond 2^30 samples
    (["--spp", "100000"], ["the patterns part", "more than 2^30", "--size may be at most 103"]),
    # the Cornell references (4096 spp; 16384 at full size) at the size asked for
    (["--parts", "lights", "--size", "1024"], ["Cornell-box references", "at most 512"]),
    (["--full", "--size", "512"], ["Cornell-box references", "at most 256"]),
    # exact discrepancy of 100000 points per pixel: O(N^2)
    (["--parts", "patterns", "--size", "1", "--spp", "100000"], ["at most 65536"]),
    # a family's own limit (gfsr: 2^18 samples per pixel) and unrandomised gfsr's stream
    (["--parts", "lights", "--samplers", "gfsr", "--size", "1", "--spp", "300000"],
     ["cannot render gfsr", "262144"]),
    (["--parts", "patterns", "--samplers", "gfsr-none", "--size", "2048", "--spp", "64"],
     ["cannot render gfsr-none", "268435456"]),
])
def test_out_of_range_values_are_refused_up_front(tmp_path, capsys, study, args, needles):
    refused(["study"] + args, tmp_path / "out", capsys, *needles)
    assert not study


@pytest.mark.parametrize("args", [[], ["--full"]])
def test_the_built_in_sizes_pass_the_bounds(tmp_path, capsys, study, args):
    config, err = accepted(args, tmp_path, capsys, study)
    assert config.parts == ("patterns", "curves", "lights", "adaptive", "tables", "scenes")
    assert "note" not in err


@pytest.mark.parametrize("args,needle", [
    (["--variant", "nonsense"], "--variant: unknown Mitsuba variant 'nonsense'"),
    (["--variant", "scalar_rgb"], "needs a JIT variant"),
    (["--variant", "llvm_ad_spectral"], "mono and rgb variants"),
    (["--variant", "llvm_ad_mono_polarized"], "mono and rgb variants"),
])
def test_variants_the_study_cannot_use_are_refused(tmp_path, capsys, study, monkeypatch,
                                                   args, needle):
    import mitsuba as mi
    from lowdisc import variants

    def exists(name):   # whether the variant runs here is not what this test is about
        if name not in mi.variants():
            raise variants.VariantError(f"unknown Mitsuba variant {name!r}")
        return name
    monkeypatch.setattr(variants, "check_variant", exists)
    refused(["study"] + args, tmp_path / "out", capsys, needle)
    assert not study


@pytest.mark.parametrize("args,needle", [
    (["study", "--size", "abc"], "argument --size: invalid int value: 'abc'"),
    (["study", "--bogus"], "unrecognized arguments: --bogus"),
    (["sequences", "--seed", "x"], "argument --seed"),
])
def test_argparse_errors_are_one_line_too(tmp_path, capsys, study, args, needle):
    refused(args, tmp_path / "out", capsys, needle)


def test_no_command_is_one_line(capsys):
    assert cli.main([]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "study,sequences,info" in err, err


# -- lowdisc sequences and info ------------------------------------------------------

@pytest.mark.parametrize("args,needle", [
    (["--plot-n", "0"], "--plot-n must be at least 1"),
    (["--plot-n", "1000000"], "--plot-n must be at least 1 and at most 65536"),
    (["--seed", "-1"], "--seed must be at least 0 and at most 4294967295"),
    (["--seed", "4294967296"], "--seed must be at least 0 and at most 4294967295"),
    (["--n", "0"], "--n values must be positive"),
    (["--n", "16,100000"], "--n values must be positive and at most 65536"),
    (["--n", "a"], "--n takes integers"),
])
def test_sequences_checks_every_option_before_writing(tmp_path, capsys, args, needle):
    refused(["sequences"] + args, tmp_path / "out", capsys, needle)


@pytest.mark.parametrize("args,needle", [
    (["--variant", "nonsense"], "--variant: unknown Mitsuba variant 'nonsense'"),
    (["--variant", ""], "--variant needs a value"),
])
def test_info_refuses_unknown_variants(capsys, args, needle):
    assert cli.main(["info"] + args) == 2
    captured = capsys.readouterr()
    assert not captured.out
    err = captured.err.strip()
    assert len(err.splitlines()) == 1 and needle in err, err


def test_info_exits_1_when_no_colour_mode_can_run(capsys, monkeypatch):
    from lowdisc import variants

    def nowhere(name, colour):
        raise variants.VariantError(f"{colour}: no device here")
    monkeypatch.setattr(variants, "in_colour", nowhere)
    assert cli.main(["info"]) == 1
    out = capsys.readouterr().out
    assert "mono: unavailable: mono: no device here" in out and "rgb: unavailable" in out
    monkeypatch.undo()
    assert cli.main(["info"]) == 0          # here llvm runs (the suite needs it)
