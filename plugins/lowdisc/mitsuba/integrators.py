"""``lowdisc_direct``: direct illumination with solid-angle sampling of polygonal lights.

Mitsuba 3 samples triangle and rectangle emitters by area. This integrator samples them by
solid angle instead (Arvo 1995 for triangles, Urena et al. 2013 for rectangles, both in
``lowdisc.sampling``), driven by the scene's sampler, and combines light and BSDF
sampling by multiple importance sampling (power heuristic), like Mitsuba's ``direct``.

Parameters:

- ``light_sampling``: ``"solid_angle"`` (default) or ``"area"``. ``"area"`` is Mitsuba's
  own emitter sampling (``Scene.sample_emitter_direction``) and works with any emitter.
  ``"solid_angle"`` needs every emitter to be an ``area`` emitter on a triangle mesh or a
  ``rectangle``; a light primitive (one triangle or rectangle) is picked with probability
  (1 / emitters) x (its area / its emitter's area), then a direction inside it uniformly
  in solid angle. Where float32 cannot be trusted (a solid angle outside the measured
  range of ``sampling.spherical_*.solid_angle_trusted``) that primitive is sampled by area
  instead, with the matching density, so the estimator stays unbiased.
- ``emitter_samples``, ``bsdf_samples`` (default 1 each), ``hide_emitters`` (default
  false): as in Mitsuba's ``direct``; both 0 renders only the emission seen directly,
  drawing nothing from the sampler but the camera sample (what the pattern scenes need:
  Mitsuba's ``path`` at ``max_depth=1`` still draws its light, BSDF and Russian-roulette
  samples inside its loop, masked off but computed).

With ``"solid_angle"`` each light sample consumes ``next_1d`` (primitive choice) and
``next_2d`` (direction), with ``"area"`` one ``next_2d`` (Mitsuba reuses it for the choice);
each BSDF sample ``next_1d`` and ``next_2d``. A light sample is tested by a shadow ray to
the sampled point and the emitter is evaluated there, so solid-angle sampling accepts
emitters of uniform radiance only (a clear error otherwise; ``"area"`` handles textures).
"""

from __future__ import annotations

import numpy as np

from ..sampling import spherical_rectangle as srect
from ..sampling import spherical_triangle as stri
from ..sampling import vector_math as vm
from ..sequences.hashing import check_int
from ..tracing import render_guard

LIGHT_SAMPLING = ("solid_angle", "area")

# sample() unrolls its light and BSDF loops into the traced kernel: each sample adds its
# code (measured on 2 cores, llvm: about 0.15 s of tracing and compilation per light + BSDF
# sample pair; 64 + 64 took 21 s on scenes/plane_large_triangle.xml, and 2^40 filled 17 GB
# before it was stopped). The sampler's sample_count is the way to more samples.
MAX_TECHNIQUE_SAMPLES = 64
TECHNIQUE_SAMPLES_NOTE = (" (per camera sample: the loops are unrolled into the kernel, so "
                          "raise the sampler's sample_count for more; both 0: only the "
                          "emission seen directly)")


def _mis(a, b):
    import drjit as dr
    a2, b2 = a * a, b * b
    return dr.select(a2 > 0, a2 / (a2 + b2), 0.0)


def extract_light_primitives(scene) -> dict:
    """Host-side arrays describing every light primitive of ``scene``.

    Returns numpy arrays: kind (0 triangle, 1 rectangle), p0/e1/e2 (float64 (P, 3); a
    triangle is p0, p0+e1, p0+e2, a rectangle p0 + s e1 + t e2), prob (selection
    probability), and per emitter registry id the
    index of its first primitive (``first_of_id``, -1 if none) and whether it is a
    rectangle (``rect_of_id``).
    """
    import drjit as dr
    import mitsuba as mi
    emitters = list(scene.emitters())
    if not emitters:
        raise ValueError("lowdisc_direct: the scene has no emitters")
    lit = [shape for shape in scene.shapes() if shape.is_emitter()]
    if len(lit) != len(emitters):
        others = sorted({e.class_name() for e in emitters}
                        - {s.emitter().class_name() for s in lit})
        raise ValueError(
            "lowdisc_direct: light_sampling='solid_angle' supports area emitters on "
            "triangle meshes and rectangles; this scene also has emitters without a shape "
            f"({', '.join(others) or 'e.g. environment or point lights'}); use "
            "light_sampling='area'")
    kinds, p0s, e1s, e2s, probs, ids, normals = [], [], [], [], [], [], []
    first_of = {}
    for shape in lit:
        emitter = shape.emitter()
        eid = int(dr.reinterpret_array(mi.UInt32, mi.EmitterPtr(emitter))[0])
        first_of[eid] = len(kinds)
        kind = int(shape.shape_type())
        if not shape.is_mesh() or kind not in (int(mi.ShapeType.Mesh),
                                                int(mi.ShapeType.Rectangle)):
            raise ValueError(
                "lowdisc_direct: light_sampling='solid_angle' supports area emitters on "
                f"triangle meshes and rectangles, not on {shape.id() or 'a shape'} of type "
                f"{mi.ShapeType(kind).name} (use light_sampling='area')")
        _require_uniform_radiance(shape)
        v = np.array(shape.vertex_positions_buffer(), dtype=np.float64).reshape(-1, 3)
        f = np.array(shape.faces_buffer(), dtype=np.int64).reshape(-1, 3)
        flip = -1.0 if shape.has_flipped_normals() else 1.0
        face_n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]) * flip
        face_n /= np.maximum(np.linalg.norm(face_n, axis=1, keepdims=True), 1e-300)
        if kind == int(mi.ShapeType.Rectangle):
            # Mitsuba 3.9 meshes a rectangle as 4 vertices, 2 triangles: v0 + s ex + t ey.
            corner, ex, ey = v[0], v[1] - v[0], v[2] - v[0]
            if not np.allclose(v[3], corner + ex + ey, atol=1e-6 * np.abs(v).max()) or \
                    abs(np.dot(ex, ey)) > 1e-5 * np.linalg.norm(ex) * np.linalg.norm(ey):
                raise ValueError("lowdisc_direct: a sheared rectangle emitter is not a "
                                 "rectangle; solid-angle sampling needs perpendicular edges")
            kinds.append(1), p0s.append(corner), e1s.append(ex), e2s.append(ey)
            probs.append(1.0 / len(emitters)), ids.append(eid)
            normals.append(face_n[0])
            continue
        a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
        area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
        share = area / area.sum()
        kinds += [0] * len(f)
        p0s += list(a)
        e1s += list(b - a)
        e2s += list(c - a)
        probs += list(share / len(emitters))
        ids += [eid] * len(f)
        normals += list(face_n)
    max_id = max(first_of)
    first_of_id = np.full(max_id + 1, -1, dtype=np.int64)
    rect_of_id = np.zeros(max_id + 1, dtype=np.int64)
    for eid, first in first_of.items():
        first_of_id[eid] = first
        rect_of_id[eid] = kinds[first] == 1
    return {"kind": np.array(kinds), "p0": np.array(p0s), "e1": np.array(e1s),
            "e2": np.array(e2s), "prob": np.array(probs),
            "emitter_id": np.array(ids), "normal": np.array(normals), "first_of_id": first_of_id,
            "rect_of_id": rect_of_id}


def _require_uniform_radiance(shape) -> None:
    """Light samples evaluate the emitter at a synthesised point without texture
    coordinates, so solid-angle sampling accepts only uniform radiance (and says so)."""
    import mitsuba as mi
    keys = [k for k in mi.traverse(shape.emitter()).keys() if k.startswith("radiance.")]
    uniform = {"radiance.value"}, {"radiance.values", "radiance.wavelengths"}
    if keys and set(keys) not in uniform:
        raise ValueError(
            f"lowdisc_direct: light_sampling='solid_angle' needs a uniform (not textured) "
            f"radiance on emitter shape {shape.id()!r}; use light_sampling='area' for "
            "textured emitters")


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
            hide_emitters = get("hide_emitters", False)
            if not isinstance(hide_emitters, bool):
                raise ValueError(f"lowdisc_direct: hide_emitters must be a boolean, got "
                                 f"{hide_emitters!r}")
            super().__init__(props)
            self.light_sampling = light_sampling
            self.emitter_samples, self.bsdf_samples = counts
            self.hide_emitters = hide_emitters
            if (self.light_sampling == "solid_angle" and self.emitter_samples + self.bsdf_samples
                    and not dr.is_jit_v(mi.Float)):
                # a scalar variant calls sample() once per sample: the light table would be
                # read back from the scene for every sample
                raise ValueError(f"lowdisc_direct: light_sampling='solid_angle' needs a JIT "
                                 f"variant (llvm_ad_*, cuda_ad_*), not {mi.variant()}; use "
                                 "light_sampling='area' in scalar variants")

        def _device_lights(self, scene):
            """Device arrays of the scene's light primitives. The geometry is read again at
            every render (a render traces ``sample`` once), so lights moved through
            mi.traverse are followed, but the device arrays are rebuilt only when it
            changed: fresh tiny arrays land at other alignments, which Dr.Jit writes into
            the kernel, so rebuilding them every render recompiled the kernel every render."""
            host = extract_light_primitives(scene)
            cached = getattr(self, "_lights_cache", None)
            if cached is not None and cached[0].keys() == host.keys() and all(
                    np.array_equal(cached[0][k], host[k]) for k in host):
                return cached[1]
            dev = {"kind": mi.UInt32(host["kind"].astype(np.uint32)),
                   "first": mi.Int32(host["first_of_id"].astype(np.int32)),
                   "rect": mi.UInt32(host["rect_of_id"].astype(np.uint32)),
                   "dist": mi.DiscreteDistribution(mi.Float(host["prob"]))}
            dev["emitter"] = mi.UInt32(host["emitter_id"].astype(np.uint32))
            # which kinds occur (0 triangle, 1 rectangle): a kernel traces only their maps
            dev["kinds"] = tuple(sorted({int(k) for k in host["kind"]}))
            for name in ("p0", "e1", "e2", "normal"):
                a = host[name].astype(np.float32)
                dev[name] = [mi.Float(a[:, k]) for k in range(3)]
            self._lights_cache = (host, dev)
            return dev

        @staticmethod
        def _hit_primitive(lights, eid, first, hit, active):
            """Light primitive index of a surface hit on an emitter (a rectangle is one
            primitive although Mitsuba meshes it as two triangles)."""
            rect = dr.gather(mi.UInt32, lights["rect"], eid, active) != 0
            return mi.UInt32(first) + dr.select(rect, 0, hit.prim_index)

        @staticmethod
        def _gather_vec(cols, index):
            return mi.Vector3f(*(dr.gather(mi.Float, c, index) for c in cols))

        def _primitive_pdf(self, lights, index, x, hit_point, kind, active):
            """Density (solid angle, selection included) of the light technique for the
            direction from x to hit_point on primitive ``index``."""
            p0 = self._gather_vec(lights["p0"], index)
            e1 = self._gather_vec(lights["e1"], index)
            e2 = self._gather_vec(lights["e2"], index)
            prob = dr.gather(mi.Float, lights["dist"].pmf, index, active)
            double = vm.is_double(x.x)
            is_rect = kind == 1
            # each kind's solid angle and the precision rule its sampler applies
            omega = trusted = None
            if 0 in lights["kinds"]:
                omega = stri.spherical_triangle_solid_angle(p0 - x, p0 + e1 - x, p0 + e2 - x)
                trusted = stri.solid_angle_trusted(omega, double)
            if 1 in lights["kinds"]:
                om_rect = srect.spherical_rectangle_solid_angle(p0, e1, e2, x)
                tr_rect = srect.solid_angle_trusted(om_rect, double)
                omega = om_rect if omega is None else dr.select(is_rect, om_rect, omega)
                trusted = tr_rect if trusted is None else dr.select(is_rect, tr_rect, trusted)
            n2 = dr.cross(e1, e2)
            area = dr.norm(n2) * dr.select(is_rect, 1.0, 0.5)
            d = hit_point - x
            dist2 = dr.squared_norm(d)
            cos_l = dr.abs(dr.dot(dr.normalize(n2), dr.normalize(d)))
            area_pdf = dr.select(cos_l > 0, dist2 / (area * cos_l), 0.0)
            sa_pdf = dr.select(omega > 0, 1.0 / omega, 0.0)
            pdf = dr.select(trusted & (omega > 0), sa_pdf, area_pdf)
            return dr.select(active, prob * pdf, 0.0)

        def _sample_light(self, scene, lights, si, sampler, active):
            """One light sample: (radiance / pdf, pdf, direction, valid).

            Visibility is a shadow ray to the sampled point, and the radiance is the
            emitter's, evaluated at that point with the primitive's normal: tracing the
            sampled direction instead would miss tiny, distant lights at their edges,
            where float32 directions are coarser than the light (seen: 10% energy lost
            on scenes/plane_tiny_triangle.xml).
            """
            index, _ = lights["dist"].sample_reuse(sampler.next_1d(active), active)
            u = sampler.next_2d(active)
            kind = dr.gather(mi.UInt32, lights["kind"], index, active)
            p0 = self._gather_vec(lights["p0"], index)
            e1 = self._gather_vec(lights["e1"], index)
            e2 = self._gather_vec(lights["e2"], index)
            x = si.p
            # Trace the map of each kind the scene has; a lane of a mixed scene takes its
            # primitive's result.
            found = []
            if 0 in lights["kinds"]:
                found.append(stri.sample_triangle(p0, p0 + e1, p0 + e2, x, u)[:3])
            if 1 in lights["kinds"]:
                found.append(srect.sample_rectangle(p0, e1, e2, x, u)[:3])
            direction, pdf, dist = found[0]
            if len(found) == 2:
                is_rect = kind == 1
                direction, pdf, dist = (dr.select(is_rect, r, t)
                                        for t, r in zip(found[0], found[1]))
            prob = dr.gather(mi.Float, lights["dist"].pmf, index, active)
            ok = active & (pdf > 0) & (dist > 0) & dr.all(dr.isfinite(direction))
            point = x + direction * dist
            ok &= ~scene.ray_test(si.spawn_ray_to(point), ok)
            light = mi.SurfaceInteraction3f(si)
            light.p = point
            # The primitive's face normal (its one-sidedness): with vertex normals on an
            # emitter mesh, Mitsuba's own test near silhouettes may differ slightly.
            light.n = self._gather_vec(lights["normal"], index)
            light.sh_frame = mi.Frame3f(light.n)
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
                result += si.emitter(scene, active).eval(si, active)
            n_em, n_bs = self.emitter_samples, self.bsdf_samples
            if n_em == n_bs == 0:
                return result, valid, []
            bsdf = si.bsdf(ray)
            lights = self._device_lights(scene) if self.light_sampling == "solid_angle" else None
            smooth = valid & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)

            # Multi-sample MIS (Veach 1997) with the power heuristic: a sample of technique
            # i weighs (n_i p_i)^2 / sum_k (n_k p_k)^2 and counts 1/n_i.
            for _ in range(n_em):
                if lights is not None:
                    weight, pdf, direction, ok = self._sample_light(scene, lights, si, sampler,
                                                                    smooth)
                else:
                    ds, weight = scene.sample_emitter_direction(si, sampler.next_2d(smooth),
                                                                True, smooth)
                    pdf, direction, ok = ds.pdf, ds.d, smooth & (ds.pdf != 0)
                f, f_pdf = bsdf.eval_pdf(ctx, si, si.to_local(direction), ok)
                w = _mis(pdf * n_em, f_pdf * n_bs) if n_bs else mi.Float(1.0)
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
                eid = dr.reinterpret_array(mi.UInt32, emitter)
                has_em = ok & (eid != 0)
                radiance = emitter.eval(hit, has_em)
                delta = mi.has_flag(bs.sampled_type, mi.BSDFFlags.Delta)
                if n_em == 0:
                    w = mi.Float(1.0)
                else:
                    if lights is not None:
                        first = dr.gather(mi.Int32, lights["first"], eid, has_em)
                        idx = self._hit_primitive(lights, eid, first, hit, has_em)
                        kind = dr.gather(mi.UInt32, lights["kind"], idx, has_em)
                        lpdf = self._primitive_pdf(lights, idx, si.p, hit.p, kind, has_em)
                    else:
                        ds = mi.DirectionSample3f(scene, hit, si)
                        lpdf = scene.pdf_emitter_direction(si, ds, has_em & ~delta)
                    w = dr.select(delta, 1.0, _mis(bs.pdf * n_bs, lpdf * n_em))
                result += dr.select(has_em, bsdf_weight * radiance * (w / n_bs), 0.0)
            return result, valid, []

        def aov_names(self):
            return []

        def to_string(self):
            return (f"lowdisc_direct[light_sampling={self.light_sampling!r}, "
                    f"emitter_samples={self.emitter_samples}, bsdf_samples={self.bsdf_samples}]")

    return DirectIntegrator


_REGISTERED: set = set()


def register() -> None:
    import mitsuba as mi
    if mi.variant() in _REGISTERED:
        return
    cls = make_integrator_class()
    mi.register_integrator("lowdisc_direct", lambda props: cls(props))
    _REGISTERED.add(mi.variant())
