"""experiments/bench_scenes.py rebuilding its tables from rows (--from-json): --rename
relabels them (a swap in one go), and a label whose meaning the rows contradict, or rows
that do not record it, are said on stderr rather than scored under today's meaning
silently."""

import json

import pytest
from conftest import load_script


@pytest.fixture(scope="module")
def bench():
    return load_script("bench_scenes")


def row(sampler, rmse, **meaning):
    return {"scene": "cornell", "size": 8, "spp": 16, "sampler": sampler, "spp_rendered": 16,
            "seeds": 2, "max_depth": 8, "time_median_s": 1.0, "time_ratio": 1.0,
            "rel_rmse": rmse, "rel_rmse_raw": rmse, "bias_rel": 0.0, "bias_t": 0.0,
            "eq_time_rel_rmse": rmse, "ref_renders": 2, "ref_spp": 16, **meaning}


def run(bench, tmp_path, rows, *extra):
    path = tmp_path / "rows.json"
    path.write_text(json.dumps({"rows": rows}))
    bench.main(["--from-json", str(path), "--out", str(tmp_path / "out"), *extra])
    return (tmp_path / "out" / "bench_scenes.md").read_text()


def test_rename_swaps_labels_and_a_changed_meaning_is_said(bench, tmp_path, capsys):
    two_d = {"sampler_type": "sobol", "sampler_props": {"layout": "2d"}, "store_protocol": 2}
    four_d = {"sampler_type": "sobol", "sampler_props": {"layout": "4d"}, "store_protocol": 2}
    indep = {"sampler_type": "independent", "sampler_props": {}, "store_protocol": 2}
    rows = [row("sobol", 0.125, **two_d), row("sobol-4d", 0.0625, **four_d),
            row("independent", 0.25, **indep)]
    text = run(bench, tmp_path, rows)
    err = capsys.readouterr().err
    assert "rendered with sobol {'layout': '2d'}" in err and "'layout': '4d'" in err, err
    text = run(bench, tmp_path, rows, "--rename", "sobol=sobol-2d,sobol-4d=sobol")
    assert "does not name now" not in capsys.readouterr().err
    table = {line.split("|")[1].strip(): line for line in text.splitlines()
             if line.startswith("| sobol")}
    assert "0.1250" in table["sobol-2d"] and "0.0625" in table["sobol"], table


def test_rows_without_their_meaning_are_said(bench, tmp_path, capsys):
    run(bench, tmp_path, [row("sobol", 0.125), row("independent", 0.25)])
    err = capsys.readouterr().err
    assert "do not record their sampler's properties" in err and "--rename" in err, err


@pytest.mark.parametrize("rename, message", [("sobol", "expected OLD=NEW"),
                                             ("sobol=nope", "unknown sampler 'nope'"),
                                             ("a=sobol,a=sobol-2d", "renamed twice")])
def test_bad_rename_is_refused_by_name(bench, tmp_path, capsys, rename, message):
    with pytest.raises(SystemExit):
        run(bench, tmp_path, [row("independent", 0.25)], "--rename", rename)
    err = capsys.readouterr().err
    assert "--rename" in err and message in err, err


def test_rename_without_rows_is_refused(bench, capsys):
    with pytest.raises(SystemExit):
        bench.main(["--rename", "sobol=sobol-2d"])
    assert "--from-json" in capsys.readouterr().err


def test_every_changed_label_is_said_and_older_protocols_too(bench, tmp_path, capsys):
    old = {"store_protocol": 2}
    rows = [row("sobol", 0.125, sampler_type="sobol", sampler_props={"layout": "2d"}, **old),
            row("halton", 0.1, sampler_type="halton", sampler_props={"scramble": "owen"}, **old),
            row("zsobol", 0.1, sampler_type="sobol", sampler_props={}, **old),
            row("independent", 0.25, sampler_type="independent", sampler_props={}, **old)]
    run(bench, tmp_path, rows)
    err = capsys.readouterr().err
    assert "labelled 'sobol'" in err and "labelled 'halton'" in err, err
    assert "no sampler is labelled zsobol now" in err, err
    assert "store protocol 2" in err, err


def test_a_rename_of_a_label_no_row_has_is_refused(bench, tmp_path, capsys):
    with pytest.raises(SystemExit):
        run(bench, tmp_path, [row("independent", 0.25)], "--rename", "sobl=sobol")
    assert "no row is labelled 'sobl'" in capsys.readouterr().err


def test_an_error_below_the_references_noise_is_said_not_scored_as_zero():
    """The reference's noise is subtracted from the measured MSE; where it is the larger
    the score was 0.0000, its equal-time ratio 0 and blue_noise.py divided by it."""
    import numpy as np
    from lowdisc import benchmark_scenes as bs
    rng = np.random.default_rng(1)
    mean = np.full((4, 4, 3), 1.0)
    noisy = bs.Reference(mean=mean, var_of_mean=np.full_like(mean, 1e-2), renders=2, spp=16)
    quiet = bs.Reference(mean=mean, var_of_mean=np.full_like(mean, 1e-8), renders=2, spp=16)
    imgs = [mean + 1e-3 * rng.standard_normal(mean.shape) for _ in range(3)]
    low = bs.scores(imgs, noisy)
    assert low["ref_noise_limited"] and low["rel_rmse"] == 0.0
    assert not bs.scores(imgs, quiet)["ref_noise_limited"]
    rows = [dict(row(label, 0.01), **bs.scores(imgs, ref), eq_time_rel_rmse=0.01)
            for label, ref in (("sobol", noisy), ("independent", quiet),
                               ("multijitter", quiet))]
    _, body = bs.table(rows, "cornell")
    assert "below the reference's noise" in body[0][1] and "0.0000" not in body[0][1]
    _, verdict = bs.verdict(rows)
    assert verdict[0][3] == "-" and "below the reference's noise" in verdict[0][2]
