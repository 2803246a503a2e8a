"""The study's parts registry (lowdisc.study.parts): build_jobs, write_report and the
command line derive everything part-specific from the Part records, so a part added to the
registry runs, reports and is offered by --parts without touching those modules."""

import pytest

pytest.importorskip("mitsuba")

from lowdisc import cli  # noqa: E402
from lowdisc.study import build_jobs, parts  # noqa: E402
from lowdisc.study.report import write_report  # noqa: E402
from lowdisc.study.runner import Job  # noqa: E402
from lowdisc.study.specs import StudyConfig  # noqa: E402


def test_registry_is_the_default_parts_in_order():
    assert parts.names() == StudyConfig.quick().parts
    assert cli._option_parts() == {"--seeds": ("patterns", "curves", "lights", "adaptive",
                                               "scenes"),
                                   "--repeats": ("patterns", "curves", "lights", "tables")}


def test_patterns_and_curves_share_their_renders(tmp_path):
    config = StudyConfig.quick()
    config.parts = ("patterns", "curves")
    both = build_jobs(config, tmp_path)
    assert len({j.id for j in both}) == len(both)
    config.parts = ("curves",)
    curves = {j.id for j in build_jobs(config, tmp_path)}
    assert curves <= {j.id for j in both}


@pytest.fixture
def toy_part():
    def jobs(config, job_id, out_dir):
        return [Job(job_id(colour="mono", kind="toy", size=config.size), "toy", "mono",
                    "toy job", lambda variant: [{"part": "toy", "value": 1}])]

    def report(doc, config, rows, out_dir):
        doc.heading("Toy part")
        return [f"**Toy:** {sum(r['value'] for r in rows if r['part'] == 'toy')} rows."]

    part = parts.Part("toy", jobs, report, scenes=lambda: ("zoneplate",),
                      selection=lambda config: (config.patterns, config.samplers),
                      renders=lambda config: [], options=("--seeds",))
    parts.registry()["toy"] = part
    yield part
    del parts.registry()["toy"]


def test_a_registered_part_runs_reports_and_is_offered(toy_part, tmp_path):
    config = StudyConfig.quick()
    config.parts = ("toy",)
    jobs = build_jobs(config, tmp_path)
    assert [j.description for j in jobs] == ["toy job"]
    rows = jobs[0].run("llvm_ad_mono")
    write_report(config, rows, tmp_path)
    text = (tmp_path / "report.md").read_text()
    assert "Toy part" in text and "**Toy:** 1 rows." in text
    args = cli.build_parser().parse_args(["study", "--parts", "toy", "--seeds", "2"])
    assert cli._study_config(args).parts == ("toy",)
    assert "toy" in cli._option_parts()["--seeds"]


def test_every_part_reports_nothing_without_rows(tmp_path):
    config = StudyConfig.quick()
    write_report(config, [], tmp_path)
    assert "Findings" not in (tmp_path / "report.md").read_text()


def test_quick_study_renders_psa_on_the_planes_only_full_everywhere(tmp_path):
    """Projected-solid-angle sampling runs in the quick study on the two planes (its exact
    references), not on the Cornell boxes (which keeps the quick study short); the full
    study renders it on every light scene. Area and solid angle run everywhere."""
    from lowdisc.study.part_lights import LIGHT_SCENES

    def strategies_by_scene(config):
        config.parts = ("lights",)
        found = {}
        for job in build_jobs(config, tmp_path):
            words = job.description.split()
            if words[0] in LIGHT_SCENES:
                found.setdefault(words[0], set()).add(words[1])
        return found

    quick = strategies_by_scene(StudyConfig.quick())
    assert set(quick) == set(LIGHT_SCENES)
    for scene, found in quick.items():
        expected = {"area", "solid_angle"} | (
            {"projected_solid_angle"} if scene.startswith("plane") else set())
        assert found == expected, (scene, found)
    full = strategies_by_scene(StudyConfig.full())
    assert all(found == {"area", "solid_angle", "projected_solid_angle"}
               for found in full.values()), full
