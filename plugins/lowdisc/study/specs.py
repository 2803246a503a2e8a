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

from .. import patterns as _patterns
from .. import sequences

# Bounds of one study run, checked before anything renders (``lowdisc study`` refuses
# values beyond them with a one-line reason).
MAX_LANES = 1 << 30     # samples in one render pass: a quarter of the 2^32 lanes Mitsuba
#                         allows, as samplers may round spp up (orthogonal up to 2.5x).
#                         Memory: a 256x256 pattern at 256 spp (llvm_ad_mono) peaked at
#                         1.2 bytes per sample, 9 for unrandomised gfsr (its stream), so
#                         at most about 9 GiB. The full study's largest render (a 256x256
#                         Cornell reference at 16384 spp) is exactly this.
MAX_SIZE = 2048         # image side: 4x the paper's 512; a 2048x2048 pattern's 256-spp
#                         paper reference is MAX_LANES, and images are scored as float64
MAX_REPEATS = 1000      # timed renders per configuration
MAX_DISCREPANCY_POINTS = 1 << 16   # exact D* and L2-star cost O(N^2): minutes per set here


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

    @property
    def lowdisc(self) -> bool:
        """One of lowdisc's own samplers (not a Mitsuba built-in)."""
        return self.type in sequences.SAMPLER_NAMES

    def runs_in(self, part: str) -> bool:
        """Whether study part ``part`` can use this sampler.

        patterns, curves, lights: any sampler renders them. fig12 (in the adaptive part):
        lowdisc samplers, read in rounds by sample offset. adaptive: randomised sequences
        that extend (sobol, gfsr, halton): the error estimate needs randomised replicates
        and every round continues each pixel's sequence. tables: lowdisc samplers with a
        look-up table form (randomised halton has none: its scrambles permute digits).
        scenes: the samplers of the path-traced benchmark (``benchmark_scenes.SAMPLERS``).
        """
        if part == "scenes":
            from .. import benchmark_scenes
            return self.label in benchmark_scenes.SAMPLERS
        if part in ("patterns", "curves", "lights"):
            return True
        if not self.lowdisc:
            return False
        if part == "fig12":
            return True
        if part == "adaptive":
            return self.scramble != "none" and sequences.family(self.type).EXTENSIBLE
        if part == "tables":
            return self.type != "halton" or self.scramble == "none"
        raise ValueError(f"unknown study part {part!r}")

    def check_render(self, spp: int, pixels: int) -> None:
        """ValueError unless this sampler can render ``spp`` samples in each of ``pixels``
        pixels: its family's sample-count limit, and unrandomised GFSR's global stream."""
        if not self.lowdisc:
            return
        family = sequences.family(self.type)
        record = sequences.record(self.type)
        names = {p.name for p in record.properties}
        params = record.params_for(self.scramble,
                                   {k: v for k, v in self.props if k in names})
        family.check_count(int(spp), **params)
        if self.type == "gfsr" and self.scramble == "none":
            words = family.kernel_table_words(int(spp), "none", pixels=int(pixels))
            if words > family.MAX_STREAM_WORDS:
                raise ValueError(
                    f"unrandomised gfsr reads one stream of {words} words for {pixels} "
                    f"pixels at {spp} spp, more than the {family.MAX_STREAM_WORDS} allowed")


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
# other randomisations worth a row of their own: the tent-transformed (baker's) lattice,
# O(N^-2+e) on smooth integrands where the default shift is O(N^-1) (issue 13)
VARIANTS = (SamplerSpec("lattice-baker", "lattice", (("scramble", "baker"),)),)
MITSUBA = tuple(SamplerSpec(k, k, (), None, "mitsuba") for k in ("multijitter", "orthogonal",
                                                                  "ldsampler"))
ALL = PAPER + RECOMMENDED + VARIANTS + MITSUBA
EXTRA = (SamplerSpec("halton-none", "halton", (("scramble", "none"),), None, "lowdisc"),
         SamplerSpec("sobol-2d", "sobol", (("layout", "2d"),), None, "lowdisc"),
         SamplerSpec("sobol-4d", "sobol", (("layout", "4d"),), None, "lowdisc"),
         SamplerSpec("sobol-8d", "sobol", (("layout", "8d"),), None, "lowdisc"))
BY_LABEL = {s.label: s for s in ALL + EXTRA}


def spec(label: str) -> SamplerSpec:
    if label not in BY_LABEL:
        raise ValueError(f"unknown sampler {label!r}; choose from {', '.join(BY_LABEL)}")
    return BY_LABEL[label]


# The study's default patterns: those registered when it is imported (the paper's two);
# the command line's --scenes takes any registered since (lowdisc.patterns.names()).
PATTERNS = _patterns.names()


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
    curve_samplers: tuple = tuple(s.label for s in RECOMMENDED + VARIANTS) + (
        "independent", "stratified", "multijitter", "orthogonal", "ldsampler")
    discrepancy_pixels: int = 16
    light_scenes: tuple = ("plane_large_triangle", "plane_tiny_triangle", "cornell_triangle",
                           "cornell_box")
    light_size: int = 64
    light_spp: tuple = (16, 64)
    light_samplers: tuple = ("sobol", "halton", "independent", "stratified")
    light_reference_spp: int = 4096         # the Cornell boxes' high-count reference
    # the light scenes that projected-solid-angle sampling also renders (None: all): in
    # the quick study only the planes, where its exact reference shows its zero variance
    # (on the Cornell boxes it would add a third of the part's renders, about a minute)
    light_psa_scenes: tuple | None = ("plane_large_triangle", "plane_tiny_triangle")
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
    # path-traced scenes (part "scenes"); the quick study renders two small ones
    scene_scenes: tuple = ("cornell", "rough_dielectric")
    scene_size: int = 32
    scene_spp: tuple = (16,)
    # (sobol is sobol-4d since 4d became the default layout; sobol-2d is the other layout)
    scene_samplers: tuple = ("sobol", "sobol-2d", "independent", "multijitter", "ldsampler")
    scene_seeds: int = 4
    scene_ref_renders: int = 4
    scene_ref_spp: int = 256
    parts: tuple = ("patterns", "curves", "lights", "adaptive", "tables", "scenes")

    @classmethod
    def quick(cls) -> "StudyConfig":
        return cls("quick", size=128, spp=(16, 64, 256), seeds=(0,), repeats=3)

    @classmethod
    def full(cls) -> "StudyConfig":
        return cls("full", size=512, spp=(16, 64, 256), seeds=(0, 1, 2, 3, 4), repeats=5,
                   curve_spp=(4, 8, 16, 32, 64, 128, 256, 512, 1024), discrepancy_pixels=64,
                   light_size=256, light_spp=(4, 16, 64, 256), light_reference_spp=16384,
                   light_psa_scenes=None,
                   light_samplers=("sobol", "gfsr", "lattice", "hammersley", "halton",
                                   "sobol-none", "independent", "stratified", "ldsampler"),
                   generation_lanes=1 << 24, adaptive_size=256,
                   adaptive_samplers=("sobol", "halton", "gfsr"),
                   adaptive_uniform_spp=(8, 16, 32, 64, 128, 256, 512),
                   adaptive_targets=(0.02, 0.01, 0.005, 0.002, 0.001), adaptive_max_spp=1024,
                   scene_scenes=("cornell", "rough_dielectric", "rough_conductor",
                                 "env_textured", "thin_lens", "glossy_small_light"),
                   scene_size=64, scene_spp=(16, 64, 256),
                   # (no sobol-4d: the same sampler as sobol, its default layout)
                   scene_samplers=("sobol", "sobol-2d", "halton", "lattice",
                                   "hammersley", "independent", "stratified", "multijitter",
                                   "ldsampler", "orthogonal"),
                   scene_seeds=6, scene_ref_renders=8, scene_ref_spp=1024)
