"""Rendering beyond one ``mi.render`` call: passes, progressive and adaptive sampling.

``render_passes`` splits a render into passes that *continue* each pixel's sequence (the
sampler's ``sample_offset`` moves on), which is what Mitsuba's own multi-pass rendering
cannot do with a Python sampler (it cannot tell the sampler its per-pass count).

Mitsuba splits a render into passes by itself when its wavefront (pixels x spp) would
exceed 2^32 - 1 samples (about 2048 spp at 1920x1080), or when the integrator's
``samples_per_pass`` is set; before each pass it calls the sampler's ``seed(seed,
pixels * spp_per_pass)``, and ``advance()`` after it. ``set_samples_per_wavefront``, which
tells C++ samplers the per-pass count, is not virtual, so a Python sampler never sees it;
and ``pixels * spp_per_pass`` alone does not tell it either (at 4096 spp, a 2^31-sample
wavefront is one pass of 2^19 pixels or half of a 2^32-sample render of 2^20 pixels).
With the film it is exact: ``bind_film(scene)`` gives each lowdisc sampler its sensor's
film, whose pixel count it reads at every ``seed``, and the sampler then lays each pass
out as Mitsuba does and moves every pixel on to its next block of samples at ``advance``.
An unbound sampler refuses a multi-pass render, rather than render a wrong image.
``render_passes`` splits by itself, too: into more passes than asked where one pass would
exceed Mitsuba's limit (``plan_passes``).

``render_progressive`` adds samples to pixels in rounds (the paper's section 5.1 proposal).
Each pixel carries ``replicates`` independently randomised copies of the sampler's
sequence; in every round each replicate of each still-active pixel doubles its count, so
every replicate's samples stay a prefix of 2^m points (a net for Sobol). The replicate
means give an honest estimate of the error of a randomised-QMC mean (a per-sample variance
would overstate it, QMC being better than i.i.d.). The estimate has a price: R replicates
of N/R samples average R independent randomised-QMC estimates, which for smooth pixels is
markedly less accurate than one N-sample net (about R times in RMSE when the net error
falls like N^-1.5; measured in the study). A pixel stops when its standard error (relative
or absolute) falls below ``target``, or at ``max_spp``. The loop builds camera rays and
calls the scene integrator's ``sample`` itself, so each sample counts only in its own
pixel: box-filter semantics, exact for the pattern scenes. Stopping on an estimated error
makes the estimator slightly biased; the study measures that bias against exact
references.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import timing
from .tracing import render_guard


def _lowdisc_sampler(scene, sensor_index=0):
    """The sensor's lowdisc sampler; one that cannot render without its film (sobol's
    ``blue_noise``) is bound to the sensor's film here, as ``bind_film`` would."""
    sensor = scene.sensors()[sensor_index]
    sampler = sensor.sampler()
    if not hasattr(sampler, "set_sample_offset"):
        raise TypeError(f"this needs a lowdisc sampler (sobol, gfsr, lattice, hammersley, "
                        f"halton); the scene's sampler is {type(sampler).__name__}")
    if sampler.needs_film():
        sampler.bind_film(sensor.film(), scene.integrator())
    return sampler


# Mitsuba's largest wavefront (samples in one pass) in JIT variants
WAVEFRONT_LIMIT = 0xFFFFFFFF


def _film_pixels(sensor, integrator=None) -> int:
    """The pixels one of Mitsuba's passes covers: the whole film for an adjoint
    integrator (ptracer), else the crop plus the border where the film samples it."""
    import mitsuba as mi
    from .mitsuba_plugins.samplers import film_pass_size
    w, h = film_pass_size(sensor.film(), isinstance(integrator, mi.AdjointIntegrator))
    return w * h


def bind_film(scene, integrator=None) -> int:
    """Bind each sensor's lowdisc sampler to the sensor's film and to ``integrator``
    (default: the scene's; ``bind_film`` of the sampler: the integrator says which pixels
    a pass covers), so that Mitsuba's multi-pass renders come out right; returns how
    many samplers were bound (samplers of other plugins are left alone). Bind again
    with the other integrator before ``mi.render(scene, integrator=...)``."""
    bound = 0
    integrator = scene.integrator() if integrator is None else integrator
    for sensor in scene.sensors():
        sampler = sensor.sampler()
        if hasattr(sampler, "bind_film"):
            sampler.bind_film(sensor.film(), integrator)
            bound += 1
    return bound


def plan_passes(pixels: int, spp: int, passes: int, limit: int = WAVEFRONT_LIMIT) -> int:
    """The number of passes for ``spp`` samples in each of ``pixels`` pixels: the fewest
    that ``spp`` divides, at least ``passes``, with at most ``limit`` samples in a pass."""
    from .validation import check_int
    pixels, spp = check_int(pixels, "pixels", 1), check_int(spp, "spp", 1)
    passes = check_int(passes, "passes", 1)
    for k in range(passes, spp + 1):
        if spp % k == 0 and pixels * (spp // k) <= limit:
            return k
    raise ValueError(f"{pixels} pixels are more than one pass of Mitsuba can render "
                     f"(at most {limit} samples), even at one sample per pixel per pass")


@render_guard()
def render_passes(scene, spp: int, passes: int, seed: int = 0, sensor: int = 0) -> np.ndarray:
    """Render ``spp`` samples per pixel in ``passes`` passes of spp/passes samples each.

    Where one pass of spp/passes samples would exceed Mitsuba's wavefront limit (2^32 - 1
    samples), more passes are rendered (``plan_passes``: the fewest that spp divides).
    Pass k renders samples [k * spp/passes, (k+1) * spp/passes) of every pixel's sequence,
    so with a box filter (each sample in its own pixel) the result equals a one-pass render
    of ``spp`` samples up to float rounding; with a wider filter it is the mean of the
    passes' normalised images, which differs slightly at pixels of uneven weight.
    """
    import mitsuba as mi
    from .validation import check_int
    spp = check_int(spp, "spp", 1)
    if check_int(passes, "passes", 1) and spp % passes:
        raise ValueError(f"passes must be a positive divisor of spp={spp}, got {passes}")
    sampler = _lowdisc_sampler(scene, sensor)
    passes = plan_passes(_film_pixels(scene.sensors()[sensor], scene.integrator()), spp,
                         passes, WAVEFRONT_LIMIT)
    per = spp // passes
    with sampler.restored_counts():
        sampler.set_max_sample_count(spp)
        total = None
        for k in range(passes):
            sampler.set_sample_offset(k * per)
            image = np.array(mi.render(scene, spp=per, seed=seed, sensor=sensor),
                             dtype=np.float64)
            total = image if total is None else total + image
    return total / passes


@dataclass
class ProgressiveResult:
    image: np.ndarray            # (H, W) or (H, W, 3): per-pixel estimates
    counts: np.ndarray           # (H, W): samples used per pixel (all replicates)
    std_error: np.ndarray        # (H, W): estimated standard error of each estimate
    rounds: list = field(default_factory=list)   # per round: active pixels, samples, time
    time_s: float = 0.0

    @property
    def total_samples(self) -> int:
        return int(self.counts.sum())


@render_guard()
def render_progressive(scene, *, start_spp: int = 8, max_spp: int = 256,
                       target: float | None = None, error: str = "relative",
                       replicates: int = 4, seed: int = 0, floor: float = 1e-2,
                       sensor: int = 0) -> ProgressiveResult:
    """Render in rounds; adaptively when ``target`` (a standard error) is given.

    Counts are per pixel over all replicates: ``start_spp`` in the first round, doubling
    per round while a pixel is active, never above ``max_spp``. Both must be multiples of
    ``replicates`` with power-of-two quotients. Without ``target`` every pixel reaches
    ``max_spp`` (uniform progressive rendering). With ``error="relative"`` a pixel of
    value v stops when se / max(|v|, floor) <= target; with ``error="absolute"`` when
    se <= target (the better choice when the goal is a low RMSE over the image).
    """
    if error not in ("relative", "absolute"):
        raise ValueError(f"error must be 'relative' or 'absolute', got {error!r}")
    import drjit as dr
    import mitsuba as mi
    if replicates < 2:
        raise ValueError(f"replicates must be >= 2 (the error estimate needs two), got {replicates}")
    for name, value in (("start_spp", start_spp), ("max_spp", max_spp)):
        per = value // replicates
        if value % replicates or per < 1 or per & (per - 1):
            raise ValueError(f"{name} must be replicates x a power of two "
                             f"(replicates={replicates}), got {value}")
    if max_spp < start_spp:
        raise ValueError(f"max_spp ({max_spp}) must be >= start_spp ({start_spp})")
    if target is not None and not target > 0:
        raise ValueError(f"target must be a positive {error} error, got {target}")
    if not dr.is_jit_v(mi.Float):
        raise RuntimeError("render_progressive needs a JIT variant (llvm_ad_* or cuda_ad_*)")
    if mi.is_spectral:
        raise RuntimeError("render_progressive supports mono and rgb variants")

    sensor_obj = scene.sensors()[sensor]
    integrator = scene.integrator()
    film = sensor_obj.film()
    width, height = (int(v) for v in film.crop_size())
    if tuple(film.crop_offset()) != (0, 0) or tuple(film.size()) != (width, height):
        raise ValueError("render_progressive does not support film crop windows")
    channels = 1 if mi.is_monochromatic else 3
    pixels = width * height
    sampler = _lowdisc_sampler(scene, sensor)
    if sampler.scramble == "none":
        raise ValueError("render_progressive needs a randomised sampler: with scramble "
                         "'none' every replicate is the same, so the error estimate would "
                         "be 0 and every pixel would stop after one round")
    with sampler.restored_counts():
        # The loop lays out its own lanes (seed_lanes); fix the sequence length up front so
        # that every round continues the same randomised sequences.
        sampler.sample_offset = 0
        sampler.set_max_sample_count(max_spp // replicates)
        sampler.set_sample_count(max_spp // replicates)

        sums = np.zeros((replicates, pixels, channels))
        counts = np.zeros(pixels, dtype=np.int64)          # per replicate
        per_rep = start_spp // replicates
        rounds = []

        def render_round(active, already, add):
            """Per-slot sample sums (active pixels, replicates, channels) of one round."""
            lanes = active.size * replicates * add
            lane = dr.arange(mi.UInt32, lanes)
            # Opaque round constants: every round reuses one compiled kernel.
            add_v = dr.opaque(mi.UInt32, add)
            slot = lane // add_v                             # (pixel, replicate) slot
            pix = mi.UInt32(np.repeat(active, replicates).astype(np.uint32))
            rep = mi.UInt32(np.tile(np.arange(replicates, dtype=np.uint32), active.size))
            slot_pixel = dr.gather(mi.UInt32, pix, slot)
            slot_rep = dr.gather(mi.UInt32, rep, slot)
            index = lane - slot * add_v + dr.opaque(mi.UInt32, int(already))
            key_seed = dr.opaque(mi.UInt32, seed) + slot_rep * 0x9E3779B1
            sampler.seed_lanes(key_seed, slot_pixel, index, pixels)
            values = _trace(scene, sensor_obj, integrator, sampler, slot_pixel, width, height)
            # Lanes are laid out slot by slot, ``add`` consecutive lanes each: a block sum
            # gives the per-slot sums (a scatter would bake this round's size into the
            # kernel and recompile every round).
            dr.eval(*values)  # one kernel for all channels, not one per block sum
            part = np.stack([np.array(dr.block_sum(values[c], add), dtype=np.float64)
                             for c in range(channels)], axis=-1)
            dr.sync_thread()
            return part.reshape(active.size, replicates, channels), lanes

        def all_rounds():
            active = np.arange(pixels, dtype=np.int64)
            while active.size:
                already = counts[active[0]]
                add = per_rep if already == 0 else already      # double the prefix
                add = min(add, max_spp // replicates - already)
                (part, lanes), seconds = timing.time_host(
                    lambda: render_round(active, already, add))
                sums[:, active, :] += part.transpose(1, 0, 2)
                counts[active] += add
                rounds.append({"round": len(rounds), "active_pixels": int(active.size),
                               "samples": int(lanes), "time_s": seconds})
                done = counts[active] >= max_spp // replicates
                if target is not None:
                    se, mean = _replicate_error(sums[:, active, :], counts[active])
                    if error == "relative":
                        se = se / np.maximum(np.abs(mean.mean(axis=1)), floor)
                    done |= se <= target
                active = active[~done]

        _, total_time = timing.time_host(all_rounds)
    se, mean = _replicate_error(sums, counts)
    shape = (height, width) if channels == 1 else (height, width, channels)
    image = (mean[:, 0] if channels == 1 else mean).reshape(shape)
    return ProgressiveResult(image=image, counts=(counts * replicates).reshape(height, width),
                             std_error=se.reshape(height, width), rounds=rounds,
                             time_s=total_time)


def _replicate_error(sums, counts):
    """Per-pixel mean and standard error from per-replicate sums (R, P, C), counts (P,)."""
    reps = sums.shape[0]
    means = sums / np.maximum(counts, 1)[None, :, None]       # (R, P, C)
    mean = means.mean(axis=0)                                  # (P, C)
    lum = means.mean(axis=2)                                   # (R, P): grey value
    se = lum.std(axis=0, ddof=1) / np.sqrt(reps)
    return se, mean


def _trace(scene, sensor, integrator, sampler, pixel, width, height):
    """Radiance of one camera sample per lane, as Mitsuba's render loop computes it."""
    import drjit as dr
    import mitsuba as mi
    pos = mi.Vector2f(mi.Float(pixel % width), mi.Float(pixel // width)) + sampler.next_2d()
    aperture = sampler.next_2d() if sensor.needs_aperture_sample() else mi.Point2f(0.5)
    time_ = mi.Float(sensor.shutter_open())
    if sensor.shutter_open_time() > 0:
        time_ += sampler.next_1d() * sensor.shutter_open_time()
    ray, weight = sensor.sample_ray_differential(time_, 0.5, pos / mi.Vector2f(width, height),
                                                 aperture)
    ray.scale_differential(dr.rsqrt(float(max(1, sampler.sample_count()))))
    spec, _, _ = integrator.sample(scene, sampler, ray, None, True)
    value = spec * weight
    return [value[c] for c in range(len(value))]
