"""``lowdisc_direct``: direct illumination with solid-angle sampling of polygonal lights.

Mitsuba 3 samples triangle and rectangle emitters by area. This integrator samples them by
solid angle instead (Arvo 1995 for triangles, Urena et al. 2013 for rectangles, both in
``lowdisc.sampling``), driven by the scene's sampler, and combines light and BSDF
sampling by multiple importance sampling (the power heuristic by default, like Mitsuba's
``direct``; the maximum heuristic by default with projected-solid-angle sampling).

Parameters:

- ``light_sampling``: ``"solid_angle"`` (default), ``"projected_solid_angle"`` or
  ``"area"``. ``"projected_solid_angle"`` takes the same lights as ``"solid_angle"`` and
  samples a direction in the primitive with density cos(theta) / PSA about the receiver's
  shading normal (``sampling.projected_solid_angle``; its own trusted range, solid angle
  outside it), which makes a diffuse receiver's light estimate exact. ``"area"`` is Mitsuba's
  own emitter sampling (``Scene.sample_emitter_direction``) and works with any emitter,
  in every variant. ``"solid_angle"`` needs a JIT variant and, where it draws light
  samples (``emitter_samples`` > 0), every emitter to be an ``area`` emitter on a triangle
  mesh or a ``rectangle`` of uniform radiance; a light primitive (one triangle or
  rectangle) is picked with probability (1 / emitters) x (its area / its emitter's area), then a direction inside it uniformly
  in solid angle. Where float32 cannot be trusted (a solid angle outside the measured
  range of ``sampling.spherical_*.solid_angle_trusted``) that primitive is sampled by area
  instead, with the matching density, so the estimator stays unbiased. What the
  integrator knows of each shape is its record in ``sampling.light_shapes`` (the shapes
  it takes, sampler, solid angle, trusted range, densities); it traces the records of
  the shapes a scene has and selects per lane by kind, so a new shape is a new record.
- ``mis``: the MIS heuristic, ``"power"``, ``"balance"`` or ``"max"`` (Veach's maximum
  heuristic: the whole weight to the technique of larger n_i p_i). Default ``"max"`` with
  ``"projected_solid_angle"``, ``"power"`` otherwise: PSA's density cos / PSA exceeds a
  diffuse BSDF's cos / pi everywhere on the light (times the light's selection
  probability q: where PSA < pi q), so ``max`` keeps the light estimate's
  zero variance, which the power heuristic spoils with the BSDF samples' hit-or-miss
  noise (measured in docs/design.md). All three are unbiased.
- ``emitter_samples``, ``bsdf_samples`` (default 1 each), ``hide_emitters`` (default
  false): as in Mitsuba's ``direct``; both 0 renders only the emission seen directly,
  drawing nothing from the sampler but the camera sample (what the pattern scenes need:
  Mitsuba's ``path`` at ``max_depth=1`` still draws its light, BSDF and Russian-roulette
  samples inside its loop, masked off but computed).

With ``"solid_angle"`` (and ``"projected_solid_angle"``) each light sample consumes
``next_2d`` (direction) and then ``next_1d`` (primitive choice), in that order so that the
direction takes the pair after the camera's (in sobol's 4d layout, with a pinhole camera
outside spectral variants, the same block as the pixel position); with ``"area"`` one
``next_2d`` (Mitsuba reuses it for the choice); each BSDF sample ``next_1d`` and
``next_2d``. A light sample is tested by a shadow ray to
the sampled point and the emitter is evaluated there, with the light's shading normal at
that point (its vertex normals interpolated as Mitsuba interpolates them at a hit: a
light shines on the side Mitsuba's does, whatever its winding), so solid-angle sampling
accepts emitters of uniform radiance only (a clear error otherwise; ``"area"`` handles
textures). A scene without emitters renders black, as with ``direct``.
"""

from __future__ import annotations

import numpy as np

from ..sampling import light_shapes
from ..validation import check_int
from ..tracing import render_guard

LIGHT_SAMPLING = ("solid_angle", "projected_solid_angle", "area")
SHAPE_SAMPLING = ("solid_angle", "projected_solid_angle")   # read the light-shape records
_SHAPE_SAMPLING_NAMES = " and ".join(map(repr, SHAPE_SAMPLING))   # for error messages

# sample() unrolls its light and BSDF loops into the traced kernel: each sample adds its
# code (measured on 2 cores, llvm: about 0.15 s of tracing and compilation per light + BSDF
# sample pair; 64 + 64 took 21 s on scenes/plane_large_triangle.xml, and 2^40 filled 17 GB
# before it was stopped). The sampler's sample_count is the way to more samples.
MAX_TECHNIQUE_SAMPLES = 64
TECHNIQUE_SAMPLES_NOTE = (" (per camera sample: the loops are unrolled into the kernel, so "
                          "raise the sampler's sample_count for more; both 0: only the "
                          "emission seen directly)")


MIS_HEURISTICS = ("power", "balance", "max")
# The default heuristic per light_sampling (measured: experiments/psa_mis_heuristics.py
# and experiments/psa_lights.py, see
# docs/design.md). PSA's light density q cos / PSA (q the primitive's selection
# probability) is proportional to a diffuse BSDF's cos / pi, and larger wherever
# PSA < pi q (always for a single one-primitive light): the maximum heuristic gives the
# light sample the whole weight there, so the estimate keeps PSA's zero variance, where
# the power heuristic mixes in the BSDF samples' hit-or-miss noise.
DEFAULT_MIS = {"solid_angle": "power", "projected_solid_angle": "max", "area": "power"}


def _mis(heuristic, own, other, own_is_light):
    """MIS weight of a sample of the technique with (count-scaled) density ``own``
    against the other technique's ``other`` (Veach 1997). Each heuristic's two weights
    sum to 1 wherever either density is positive: ``max`` gives 1 to the larger density,
    ties to the light technique (``own_is_light``), so exactly one of the two gets it.
    (With PSA on a diffuse receiver the two densities are proportional over the whole
    light, ratio pi x selection / PSA; where that ratio is within rounding of 1 the two
    branches, which compute the densities separately, may disagree about the whole
    light: a bias confined to receivers on that level set of PSA.)"""
    import drjit as dr
    if heuristic == "max":
        wins = (own >= other) if own_is_light else (own > other)
        return dr.select((own > 0) & wins, 1.0, 0.0)
    if heuristic == "balance":
        a, b = own, other
    else:
        a, b = own * own, other * other
    # (the inner select keeps a scalar variant's float division away from 0 / 0)
    return dr.select(a > 0, a / dr.select(a > 0, a + b, 1.0), 0.0)


def extract_light_primitives(scene) -> dict:
    """Host-side arrays describing every light primitive of ``scene``.

    Each emitter shape goes to the first record of ``sampling.light_shapes.LIGHT_SHAPES``
    that claims it. Returns numpy arrays: kind (the record's kind_id: 0 triangle, 1
    rectangle), p0/e1/e2 (float64 (P, 3); a triangle is p0, p0+e1, p0+e2, a rectangle
    p0 + s e1 + t e2), prob (selection probability), emitter_id, normal (the face
    normal), sn0 / dsn1 / dsn2 (the shading normal at p0 and its changes towards p0 + e1
    and p0 + e2: Mitsuba's vertex normals, or the face normal where a mesh has none), and
    per emitter registry id the index of its first primitive (``first_of_id``, -1 if
    none) and whether all its Mitsuba faces are one primitive (``single_of_id``: a
    rectangle). The caller makes sure the scene has emitters.
    """
    import drjit as dr
    import mitsuba as mi
    emitters = list(scene.emitters())
    lit = [shape for shape in scene.shapes() if shape.is_emitter()]
    if len(lit) != len(emitters):
        others = sorted({e.class_name() for e in emitters}
                        - {s.emitter().class_name() for s in lit})
        raise ValueError(
            f"lowdisc_direct: light_sampling={_SHAPE_SAMPLING_NAMES} support area emitters "
            f"on {light_shapes.supported()}; this scene also has emitters without a shape "
            f"({', '.join(others) or 'e.g. environment or point lights'}); use "
            "light_sampling='area'")
    kinds, p0s, e1s, e2s, probs, ids, normals, shading = [], [], [], [], [], [], [], []
    first_of, single_of = {}, {}
    for shape in lit:
        emitter = shape.emitter()
        eid = int(dr.reinterpret_array(mi.UInt32, mi.EmitterPtr(emitter))[0])
        record = light_shapes.claiming(shape)
        if record is None:
            raise ValueError(
                f"lowdisc_direct: light_sampling={_SHAPE_SAMPLING_NAMES} support area "
                f"emitters on "
                f"{light_shapes.supported()}, not on {shape.id() or 'a shape'} of type "
                f"{mi.ShapeType(int(shape.shape_type())).name} (use light_sampling='area')")
        _require_uniform_radiance(shape)
        prims = record.primitives(shape)
        first_of[eid], single_of[eid] = len(kinds), record.single_primitive
        kinds += [record.kind_id] * len(prims.share)
        p0s += list(prims.p0)
        e1s += list(prims.e1)
        e2s += list(prims.e2)
        probs += list(prims.share / len(emitters))
        ids += [eid] * len(prims.share)
        normals += list(prims.normal)
        vn = prims.vertex_normals
        shading += list(np.repeat(prims.normal[:, None, :], 3, axis=1) if vn is None else vn)
    shading = np.array(shading)
    max_id = max(first_of)
    first_of_id = np.full(max_id + 1, -1, dtype=np.int64)
    single_of_id = np.zeros(max_id + 1, dtype=np.int64)
    for eid, first in first_of.items():
        first_of_id[eid] = first
        single_of_id[eid] = single_of[eid]
    return {"kind": np.array(kinds), "p0": np.array(p0s), "e1": np.array(e1s),
            "e2": np.array(e2s), "prob": np.array(probs),
            "emitter_id": np.array(ids), "normal": np.array(normals),
            "sn0": shading[:, 0], "dsn1": shading[:, 1] - shading[:, 0],
            "dsn2": shading[:, 2] - shading[:, 0], "first_of_id": first_of_id,
            "single_of_id": single_of_id}


# The parameters of the radiance spectra that are the same all over a light, as Mitsuba
# 3.9.1 lists them (mi.traverse) in the rgb, mono and spectral variants: uniform, rgb or a
# float (in spectral: scaled D65), d65, regular, irregular, blackbody. Anything else
# (checkerboard, bitmap, mesh_attribute: the last is not flagged SpatiallyVarying) is
# taken for a texture.
UNIFORM_RADIANCE_PARAMS = ({"value"}, {"value", "d65.range", "d65.values"},
                           {"range", "values"}, {"values", "wavelengths"}, {"temperature"})


def _require_uniform_radiance(shape) -> None:
    """Light samples evaluate the emitter at a synthesised point without texture
    coordinates, so solid-angle sampling accepts only uniform radiance (and says so)."""
    import mitsuba as mi
    emitter = shape.emitter()
    keys = {k[len("radiance."):] for k in mi.traverse(emitter).keys()
            if k.startswith("radiance.")}
    varying = mi.has_flag(emitter.flags(), mi.EmitterFlags.SpatiallyVarying)
    if varying or (keys and keys not in UNIFORM_RADIANCE_PARAMS):
        raise ValueError(
            f"lowdisc_direct: light_sampling={_SHAPE_SAMPLING_NAMES} need a uniform (not "
            f"textured) radiance on emitter shape {shape.id()!r}; use light_sampling='area' "
            "for textured emitters")


def make_integrator_class():
    import drjit as dr
    import mitsuba as mi

    class DirectIntegrator(mi.SamplingIntegrator):
        """Direct illumination with solid-angle or area light sampling and MIS."""

        def __init__(self, props=None):
            props = mi.Properties() if props is None else props
            # Read untyped and checked before the base class reads its own (typed) ones,
            # so every error names the plugin, the parameter and what it accepts; nothing
            # is truncated or converted.
            def get(key, default):
                return props[key] if key in props else default

            light_sampling = get("light_sampling", "solid_angle")
            if not isinstance(light_sampling, str) or light_sampling not in LIGHT_SAMPLING:
                raise ValueError(f"lowdisc_direct: light_sampling must be one of "
                                 f"{', '.join(map(repr, LIGHT_SAMPLING))}; got "
                                 f"{light_sampling!r}")
            counts = [check_int(get(key, 1), f"lowdisc_direct: {key}", 0,
                                MAX_TECHNIQUE_SAMPLES, what=TECHNIQUE_SAMPLES_NOTE)
                      for key in ("emitter_samples", "bsdf_samples")]
            mis = get("mis", DEFAULT_MIS[light_sampling])
            if not isinstance(mis, str) or mis not in MIS_HEURISTICS:
                raise ValueError(f"lowdisc_direct: mis must be one of "
                                 f"{', '.join(map(repr, MIS_HEURISTICS))}; got {mis!r}")
            hide_emitters = get("hide_emitters", False)
            if not isinstance(hide_emitters, bool):
                raise ValueError(f"lowdisc_direct: hide_emitters must be a boolean, got "
                                 f"{hide_emitters!r}")
            super().__init__(props)
            self.light_sampling = light_sampling
            self.emitter_samples, self.bsdf_samples = counts
            self.hide_emitters = hide_emitters
            self.mis = mis
            self._jit = dr.is_jit_v(mi.Float)
            if (self.light_sampling in SHAPE_SAMPLING and self.emitter_samples
                    and not self._jit):
                # a scalar variant calls sample() once per sample: the light table would be
                # read back from the scene for every sample (light samples only need it)
                raise ValueError(f"lowdisc_direct: light_sampling={self.light_sampling!r} needs a JIT "
                                 f"variant (llvm_ad_*, cuda_ad_*), not {mi.variant()}; use "
                                 "light_sampling='area' in scalar variants")

        def _device_lights(self, scene):
            """Device arrays of the scene's light primitives, and the records of the shapes
            it has (``shapes``, in registry order: a kernel traces only theirs). The
            geometry is read again at every render (a render traces ``sample`` once), so
            lights moved through mi.traverse are followed, but the device arrays are
            rebuilt only when it changed: fresh tiny arrays land at other alignments,
            which Dr.Jit writes into the kernel, so rebuilding them every render
            recompiled the kernel every render."""
            host = extract_light_primitives(scene)
            present = {int(k) for k in host["kind"]}
            shapes = tuple(s for s in light_shapes.LIGHT_SHAPES if s.kind_id in present)
            cached = getattr(self, "_lights_cache", None)
            if cached is not None and cached[0].keys() == host.keys() and all(
                    np.array_equal(cached[0][k], host[k]) for k in host) \
                    and cached[1]["shapes"] == shapes:
                return cached[1]
            dev = {"kind": mi.UInt32(host["kind"].astype(np.uint32)),
                   "first": mi.Int32(host["first_of_id"].astype(np.int32)),
                   "single": mi.UInt32(host["single_of_id"].astype(np.uint32)),
                   "dist": mi.DiscreteDistribution(mi.Float(host["prob"])),
                   "emitter": mi.UInt32(host["emitter_id"].astype(np.uint32)),
                   "shapes": shapes}
            for name in ("p0", "e1", "e2", "normal", "sn0", "dsn1", "dsn2"):
                a = host[name].astype(np.float32)
                dev[name] = [mi.Float(a[:, k]) for k in range(3)]
            # flat lights (every rectangle, most meshes) trace no interpolation
            dev["smooth"] = bool(np.any(host["dsn1"]) or np.any(host["dsn2"]))
            self._lights_cache = (host, dev)
            return dev

        @staticmethod
        def _hit_primitive(lights, eid, first, hit, active):
            """Light primitive index of a surface hit on an emitter (a rectangle is one
            primitive although Mitsuba meshes it as two triangles)."""
            single = dr.gather(mi.UInt32, lights["single"], eid, active) != 0
            return mi.UInt32(first) + dr.select(single, 0, hit.prim_index)

        @staticmethod
        def _gather_vec(cols, index):
            return mi.Vector3f(*(dr.gather(mi.Float, c, index) for c in cols))

        def _primitive(self, lights, index, active):
            """(kind, p0, e1, e2, selection probability) of light primitive ``index``."""
            return (dr.gather(mi.UInt32, lights["kind"], index, active),
                    *(self._gather_vec(lights[k], index) for k in ("p0", "e1", "e2")),
                    dr.gather(mi.Float, lights["dist"].pmf, index, active))

        @staticmethod
        def _per_kind(lights, kind, compute):
            """``compute(shape)`` (a value or a tuple of them) for each shape of the scene,
            each lane taking its own primitive's kind's: every shape's code is traced,
            and only those the scene has."""
            result = None
            for shape in lights["shapes"]:
                value = compute(shape)
                if result is None:
                    result = value
                    continue
                is_kind = kind == shape.kind_id
                result = (tuple(dr.select(is_kind, v, r) for v, r in zip(value, result))
                          if isinstance(value, tuple) else dr.select(is_kind, value, result))
            return result

        def _shading_normal(self, lights, index, p0, e1, e2, point):
            """The light's shading normal at ``point`` on primitive ``index``, as
            Mitsuba's mesh interpolates it at a hit (its vertex normals at the point's
            barycentric coordinates, normalised): the side an area emitter lights."""
            n0 = self._gather_vec(lights["sn0"], index)
            if not lights["smooth"]:
                return n0
            b1, b2 = light_shapes.plane_coordinates(point - p0, e1, e2)
            n = dr.fma(self._gather_vec(lights["dsn1"], index), b1,
                       dr.fma(self._gather_vec(lights["dsn2"], index), b2, n0))
            return dr.normalize(n)

        def _receiver_normal(self, si):
            """The normal of the hemisphere projected-solid-angle sampling covers: the
            shading normal on the side the ray came from (two-sided BSDFs)."""
            n = si.sh_frame.n
            return dr.select(si.wi.z >= 0, n, -n)

        def _primitive_pdf(self, lights, index, si, hit_point, active):
            """Density (solid angle, selection included) of the light technique for the
            direction from si.p to hit_point on primitive ``index``."""
            kind, p0, e1, e2, prob = self._primitive(lights, index, active)
            x = si.p
            if self.light_sampling == "projected_solid_angle":
                n = self._receiver_normal(si)
                pdf = self._per_kind(lights, kind, lambda shape: shape.pdf_projected(
                    p0, e1, e2, x, n, hit_point))
            else:
                pdf = self._per_kind(lights, kind,
                                     lambda shape: shape.pdf(p0, e1, e2, x, hit_point))
            return dr.select(active, prob * pdf, 0.0)

        def _sample_light(self, scene, lights, si, sampler, active):
            """One light sample: (radiance / pdf, pdf, direction, valid).

            Visibility is a shadow ray to the sampled point, and the radiance is the
            emitter's, evaluated at that point with the primitive's normal: tracing the
            sampled direction instead would miss tiny, distant lights at their edges,
            where float32 directions are coarser than the light (seen: 10% energy lost
            on scenes/plane_tiny_triangle.xml).
            """
            # the direction's pair first: it directly follows the camera's pixel pair, so
            # in sobol's 4d layout the two share block 0 (pixel and light sample
            # stratified jointly, as Mitsuba's path draws its emitter sample); the
            # primitive choice follows
            u = sampler.next_2d(active)
            index, _ = lights["dist"].sample_reuse(sampler.next_1d(active), active)
            kind, p0, e1, e2, prob = self._primitive(lights, index, active)
            x = si.p
            if self.light_sampling == "projected_solid_angle":
                n = self._receiver_normal(si)
                direction, pdf, dist = self._per_kind(lights, kind, lambda shape: tuple(
                    shape.sample_projected(p0, e1, e2, x, n, u)[:3]))
            else:
                direction, pdf, dist = self._per_kind(
                    lights, kind, lambda shape: tuple(shape.sample(p0, e1, e2, x, u)[:3]))
            ok = active & (pdf > 0) & (dist > 0) & dr.all(dr.isfinite(direction))
            point = x + direction * dist
            ok &= ~scene.ray_test(si.spawn_ray_to(point), ok)
            light = mi.SurfaceInteraction3f(si)
            light.p = point
            # Mitsuba's area emitter lights the side its shading normal faces (vertex
            # normals where the mesh has them, whatever the winding), as at a hit
            light.n = self._gather_vec(lights["normal"], index)
            light.sh_frame = mi.Frame3f(self._shading_normal(lights, index, p0, e1, e2,
                                                             point))
            light.wi = light.sh_frame.to_local(-direction)
            light.t = dist
            emitter = dr.reinterpret_array(mi.EmitterPtr,
                                           dr.gather(mi.UInt32, lights["emitter"], index, ok))
            radiance = emitter.eval(light, ok)
            pdf_full = prob * pdf
            weight = dr.select(ok & (pdf_full > 0), radiance / pdf_full, 0.0)
            return weight, pdf_full, direction, ok

        # Mitsuba's calls on emitters and BSDFs below target every registered instance:
        # no scene may be freed between two of them (see lowdisc.tracing).
        @render_guard()
        def sample(self, scene, sampler, ray, medium=None, active=True):
            active = mi.Bool(active)
            ctx = mi.BSDFContext()
            si = scene.ray_intersect(ray, active)
            valid = active & si.is_valid()
            result = mi.Spectrum(0.0)
            if not self.hide_emitters:
                result += self._emission(scene, si, active)
            n_em, n_bs = self.emitter_samples, self.bsdf_samples
            if n_em == n_bs == 0 or not scene.emitters() or \
                    (not self._jit and not valid):
                # (no emitter: black but what is seen directly, which is nothing, as
                # Mitsuba's direct renders it; a scalar variant's miss has no BSDF, and
                # Mitsuba dereferences it)
                return result, valid, []
            bsdf = si.bsdf(ray)
            # only light samples read the light records (a BSDF-only render takes any
            # emitter, as Mitsuba's direct does)
            lights = (self._device_lights(scene)
                      if self.light_sampling in SHAPE_SAMPLING and n_em else None)
            smooth = valid & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)

            # Multi-sample MIS (Veach 1997): a sample of technique i weighs w_i(n_i p_i,
            # n_k p_k) (power: (n_i p_i)^2 / sum_k (n_k p_k)^2; balance: n_i p_i / sum;
            # max: 1 for the larger n_i p_i) and counts 1/n_i.
            for _ in range(n_em):
                if lights is not None:
                    weight, pdf, direction, ok = self._sample_light(scene, lights, si, sampler,
                                                                    smooth)
                else:
                    ds, weight = scene.sample_emitter_direction(si, sampler.next_2d(smooth),
                                                                True, smooth)
                    pdf, direction, ok = ds.pdf, ds.d, smooth & (ds.pdf != 0)
                f, f_pdf = bsdf.eval_pdf(ctx, si, si.to_local(direction), ok)
                w = (_mis(self.mis, pdf * n_em, f_pdf * n_bs, True) if n_bs
                     else mi.Float(1.0))
                if lights is None:
                    # BSDF sampling never hits a point, spot or directional light: the
                    # light sample carries it alone (weight 1), as in Mitsuba's direct.
                    w = dr.select(ds.delta, 1.0, w)
                result += dr.select(ok, weight * f * (w / n_em), 0.0)

            for _ in range(n_bs):
                bs, bsdf_weight = bsdf.sample(ctx, si, sampler.next_1d(valid),
                                              sampler.next_2d(valid), valid)
                ok = valid & (bs.pdf > 0)
                hit = scene.ray_intersect(si.spawn_ray(si.to_world(bs.wo)), ok)
                emitter = hit.emitter(scene, ok)
                if self._jit:
                    eid = dr.reinterpret_array(mi.UInt32, emitter)
                    has_em = ok & (eid != 0)
                    radiance = emitter.eval(hit, has_em)
                else:
                    # a scalar variant's hit without an emitter gives None, and nothing
                    # below may then be called on it (Mitsuba dereferences the emitter)
                    if not (bool(ok) and emitter is not None):
                        continue
                    has_em = True
                    radiance = emitter.eval(hit, has_em)
                delta = mi.has_flag(bs.sampled_type, mi.BSDFFlags.Delta)
                if n_em == 0:
                    w = mi.Float(1.0)
                else:
                    if lights is not None:
                        first = dr.gather(mi.Int32, lights["first"], eid, has_em)
                        idx = self._hit_primitive(lights, eid, first, hit, has_em)
                        lpdf = self._primitive_pdf(lights, idx, si, hit.p, has_em)
                    else:
                        ds = mi.DirectionSample3f(scene, hit, si)
                        lpdf = scene.pdf_emitter_direction(si, ds,
                                                           dr.select(delta, False, has_em))
                    w = dr.select(delta, 1.0, _mis(self.mis, bs.pdf * n_bs, lpdf * n_em,
                                                   False))
                result += dr.select(has_em, bsdf_weight * radiance * (w / n_bs), 0.0)
            return result, valid, []

        def _emission(self, scene, si, active):
            """Radiance emitted towards the camera at the first hit (None in a scalar
            variant where the hit has no emitter)."""
            emitter = si.emitter(scene, active)
            if emitter is None:
                return mi.Spectrum(0.0)
            return emitter.eval(si, active)

        def aov_names(self):
            return []

        def to_string(self):
            return (f"lowdisc_direct[light_sampling={self.light_sampling!r}, "
                    f"mis={self.mis!r}, emitter_samples={self.emitter_samples}, "
                    f"bsdf_samples={self.bsdf_samples}]")

    return DirectIntegrator


_REGISTERED: set = set()


def register() -> None:
    import mitsuba as mi
    if mi.variant() in _REGISTERED:
        return
    cls = make_integrator_class()
    mi.register_integrator("lowdisc_direct", lambda props: cls(props))
    _REGISTERED.add(mi.variant())
