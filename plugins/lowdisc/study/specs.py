"""What the study compares: sampler configurations, and the quick and full study sizes.

Rows of the paper's tables map onto Mitsuba samplers as follows: Sobol, GFSR, good lattice
points and Hammersley in their unrandomised form (``scramble="none"``, the same point set
in every pixel, as the paper used them); rand() is Mitsuba's ``independent`` (a PCG32
stream per pixel); jittered sampling is Mitsuba's ``stratified``. Beside them: our
recommended randomised forms (each family's default scramble, plus Halton), and Mitsuba's
other built-ins ``multijitter``, ``orthogonal`` and ``ldsampler``.
"""

from __future__ import annotations

from dataclasses import dataclass

from .. import sequences


@dataclass(frozen=True)
class SamplerSpec:
    label: str                  # unique name in tables and file names
    type: str                   # Mitsuba plugin type
    props: tuple = ()           # extra sampler properties, as (key, value) pairs
    paper_name: str | None = None
    group: str = "lowdisc"      # "paper", "lowdisc" or "mitsuba"

    @property
    def props_dict(self) -> dict:
        return dict(self.props)

    @property
    def scramble(self) -> str:
        if "scramble" in self.props_dict:
            return self.props_dict["scramble"]
        if self.type in sequences.SAMPLER_NAMES:
            return sequences.record(self.type).default_scramble
        return "builtin"

    def sampler_dict(self, spp: int) -> dict:
        return {"type": self.type, "sample_count": int(spp), **self.props_dict}


def _none(kind, paper_name):
    return SamplerSpec(f"{kind}-none", kind, (("scramble", "none"),), paper_name, "paper")


PAPER = (
    _none("sobol", "Sobol"),
    _none("gfsr", "GFSR"),
    _none("lattice", "Good Lattice Points"),
    _none("hammersley", "Hammersley"),
    SamplerSpec("independent", "independent", (), "rand()", "paper"),
    SamplerSpec("stratified", "stratified", (), "Jittered", "paper"),
)
# every registered sampler family in its default (randomised) form
RECOMMENDED = tuple(SamplerSpec(k, k) for k in sequences.SAMPLER_NAMES)
MITSUBA = tuple(SamplerSpec(k, k, (), None, "mitsuba") for k in ("multijitter", "orthogonal",
                                                                  "ldsampler"))
ALL = PAPER + RECOMMENDED + MITSUBA
EXTRA = (SamplerSpec("halton-none", "halton", (("scramble", "none"),), None, "lowdisc"),)
BY_LABEL = {s.label: s for s in ALL + EXTRA}


def spec(label: str) -> SamplerSpec:
    if label not in BY_LABEL:
        raise ValueError(f"unknown sampler {label!r}; choose from {', '.join(BY_LABEL)}")
    return BY_LABEL[label]


PATTERNS = ("zoneplate", "diagonal_grid")


@dataclass
class StudyConfig:
    """Sizes of one study run. ``quick()`` is the default; ``full()`` the paper's size."""
    name: str
    size: int
    spp: tuple
    seeds: tuple
    repeats: int                          # timed renders per (scene, sampler, spp)
    patterns: tuple = PATTERNS
    samplers: tuple = tuple(s.label for s in ALL)
    curve_spp: tuple = (4, 16, 64, 256)    # error against time
    curve_samplers: tuple = tuple(s.label for s in RECOMMENDED) + (
        "independent", "stratified", "multijitter", "orthogonal", "ldsampler")
    discrepancy_pixels: int = 16
    light_scenes: tuple = ("plane_large_triangle", "plane_tiny_triangle", "cornell_triangle",
                           "cornell_box")
    light_size: int = 64
    light_spp: tuple = (16, 64)
    light_samplers: tuple = ("sobol", "halton", "independent", "stratified")
    light_reference_spp: int = 4096         # the Cornell boxes' high-count reference
    generation_lanes: int = 1 << 20
    fig12_samplers: tuple = ("sobol", "sobol-none", "gfsr", "halton", "lattice", "hammersley")
    adaptive_scenes: tuple = ("zoneplate", "plane_large_triangle")
    adaptive_samplers: tuple = ("sobol", "halton")
    adaptive_size: int = 64
    adaptive_uniform_spp: tuple = (8, 32, 128)
    adaptive_targets: tuple = (0.01, 0.004)          # absolute standard error per pixel
    adaptive_max_spp: int = 256
    adaptive_replicates: int = 4
    table_samplers: tuple = ("sobol", "sobol-none", "lattice", "hammersley", "halton-none",
                             "gfsr")
    table_spp: tuple = (16, 64, 256)
    parts: tuple = ("patterns", "curves", "lights", "adaptive", "tables")

    @classmethod
    def quick(cls) -> "StudyConfig":
        return cls("quick", size=128, spp=(16, 64, 256), seeds=(0,), repeats=3)

    @classmethod
    def full(cls) -> "StudyConfig":
        return cls("full", size=512, spp=(16, 64, 256), seeds=(0, 1, 2, 3, 4), repeats=5,
                   curve_spp=(4, 8, 16, 32, 64, 128, 256, 512, 1024), discrepancy_pixels=64,
                   light_size=256, light_spp=(4, 16, 64, 256), light_reference_spp=16384,
                   light_samplers=("sobol", "gfsr", "lattice", "hammersley", "halton",
                                   "sobol-none", "independent", "stratified", "ldsampler"),
                   generation_lanes=1 << 24, adaptive_size=256,
                   adaptive_samplers=("sobol", "halton", "gfsr"),
                   adaptive_uniform_spp=(8, 16, 32, 64, 128, 256, 512),
                   adaptive_targets=(0.02, 0.01, 0.005, 0.002, 0.001), adaptive_max_spp=1024)
