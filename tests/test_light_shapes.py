"""Light shapes as records (lowdisc.sampling.light_shapes): every record, the registered
ones and two toys, keeps the contract lowdisc_direct relies on, and a record registered
at run time is rendered by lowdisc_direct with nothing changed in the integrator.

The toys reuse the triangle's math: ``TRIANGLE_AGAIN`` exactly, under another name and
kind id (so a scene where it takes one of three lights must render bit for bit as when
the triangle record takes it), ``AREA_TRIANGLE`` with a sampler and density of its own
(area sampling everywhere; so its renders differ, and must still converge).
"""

import dataclasses
import math

import numpy as np
import pytest
from conftest import jit_variant, use_variant

mi = pytest.importorskip("mitsuba")

from lowdisc.sampling import light_shapes  # noqa: E402


def _claims_id(shape_id):
    """Claims the triangle meshes with id ``shape_id``, ahead of the triangle record."""
    return lambda shape: light_shapes.TRIANGLE.claims(shape) and shape.id() == shape_id


TRIANGLE_AGAIN = dataclasses.replace(
    light_shapes.TRIANGLE, name="triangle_again", kind_id=5, description="toy triangles",
    claims=_claims_id("toy-light"))


def _area_only(p0, e1, e2, x, u, strategy="solid_angle"):
    return light_shapes.TRIANGLE.sample(p0, e1, e2, x, u, "area")


AREA_TRIANGLE = dataclasses.replace(
    light_shapes.TRIANGLE, name="area_triangle", kind_id=6,
    description="area-sampled triangles", claims=_claims_id("light"), sample=_area_only,
    trusted=lambda omega, double: omega < 0)     # never: area sampling everywhere

SHAPES = light_shapes.LIGHT_SHAPES + (TRIANGLE_AGAIN, AREA_TRIANGLE)
SHAPE_IDS = [s.name for s in SHAPES]


@pytest.fixture
def register(monkeypatch):
    """register(record): the record is registered for this test only."""
    monkeypatch.setattr(light_shapes, "LIGHT_SHAPES", light_shapes.LIGHT_SHAPES)
    return light_shapes.register_light_shape


# ---------------------------------------------------------------------------------------
# conformance of every record, in the integrator's float32 kernel types

def configuration(seed, edge=1.0):
    """(p0, e1, e2, x) as float64 (3,) arrays: a random primitive, edges perpendicular (the
    domain every record shares) of about ``edge``, seen from a shading point about 1 away
    and off its plane."""
    rng = np.random.default_rng(seed)
    frame = np.linalg.qr(rng.normal(size=(3, 3)))[0].T
    e1, e2 = (frame[k] * rng.uniform(0.3, 1.5) * edge for k in (0, 1))
    x = rng.normal(size=3)
    p0 = (x + frame[2] * rng.choice([-1, 1]) * rng.uniform(0.5, 1.5)
          + (frame[0] * rng.uniform(-1, 1) + frame[1] * rng.uniform(-1, 1)))
    return p0, e1, e2, x


def kernel_vectors(*vectors):
    use_variant(jit_variant("rgb"))
    return [mi.Vector3f(*(float(c) for c in v)) for v in vectors]


def sample_pairs(seed, n):
    u = np.random.default_rng(seed).random((2, n), dtype=np.float32)
    return mi.Point2f(u[0], u[1])


CONFIGS = [(seed, 1.0) for seed in range(3)] + [(7, 1e-4)]   # the last: float32 untrusted


@pytest.mark.parametrize("seed,edge", CONFIGS)
@pytest.mark.parametrize("shape", SHAPES, ids=SHAPE_IDS)
def test_samples_land_on_the_shape_with_the_density_of_their_direction(shape, seed, edge):
    """Every sample is valid, hits the primitive (within float32 rounding of the sampled
    direction: 2e-7 of the distance over the edge) at the distance ``sample`` gives, has
    the density ``pdf`` gives its point (MIS evaluates the light technique by ``pdf``),
    and took solid-angle sampling exactly where the trusted range says so."""
    import drjit as dr
    p0, e1, e2, x = configuration(seed, edge)
    P0, E1, E2, X = kernel_vectors(p0, e1, e2, x)
    direction, pdf, dist, used = shape.sample(P0, E1, E2, X, sample_pairs(seed, 4096))
    hit, t = shape.hit(P0, E1, E2, X, direction,
                       1e-4 + 2e-7 * np.linalg.norm(p0 - x) / edge)
    density = shape.pdf(P0, E1, E2, X, X + direction * dist)
    omega = shape.solid_angle(P0, E1, E2, X)
    expect_used = shape.trusted(omega, False) & (omega > 0)
    dr.eval(direction, pdf, dist, used, hit, t, density, expect_used)
    pdf, dist, t, density = (np.array(a, dtype=np.float64) for a in (pdf, dist, t, density))
    assert np.all(np.isfinite(pdf) & (pdf > 0))
    assert np.all(np.array(hit)), np.mean(np.array(hit))
    assert np.allclose(t, dist, rtol=1e-4)
    # The triangle's sampler is given vertices, p0 + e1 rounded to float32 (6e-8 |p0|),
    # and takes its area density from their differences, while pdf takes the stored
    # edges: for a tiny light far from the origin the two differ by that rounding over
    # the edge (1e-3 here). Left as the integrator has always computed it, so that its
    # renders stay bit-identical.
    shortest = min(np.linalg.norm(e1), np.linalg.norm(e2))
    assert np.allclose(density, pdf, rtol=1e-4 + 2.5e-7 * np.linalg.norm(p0) / shortest)
    # the choice depends on the geometry alone: one lane for all samples here
    used, expect_used = (np.broadcast_to(np.array(m), pdf.shape) for m in (used, expect_used))
    assert np.array_equal(used, expect_used)
    if edge < 1e-3:
        assert not np.any(used), "a tiny light must fall back to area sampling"


def cone_directions(p0, e1, e2, x, u):
    """Directions uniform in the narrowest cone about the primitive's centre direction
    that holds its parallelogram p0 + [0,1] e1 + [0,1] e2 (so the whole primitive, as the
    cone is convex), and the cone's solid angle; float64 (n, 3)."""
    corners = [p0 + a * e1 + b * e2 - x for a in (0, 1) for b in (0, 1)]
    units = [c / np.linalg.norm(c) for c in corners]
    axis = sum(units) / np.linalg.norm(sum(units))
    cos_max = min(float(axis @ w) for w in units)
    assert cos_max > 0
    a = np.cross(axis, [1.0, 0, 0] if abs(axis[0]) < 0.9 else [0, 1.0, 0])
    a /= np.linalg.norm(a)
    b = np.cross(axis, a)
    cos_t = 1.0 - u[0] * (1.0 - cos_max)
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t ** 2))
    phi = 2.0 * math.pi * u[1]
    w = (np.outer(cos_t, axis) + np.outer(sin_t * np.cos(phi), a)
         + np.outer(sin_t * np.sin(phi), b))
    return w, 2.0 * math.pi * (1.0 - cos_max)


@pytest.mark.parametrize("seed", [seed for seed, edge in CONFIGS if edge == 1.0])
@pytest.mark.parametrize("shape", SHAPES, ids=SHAPE_IDS)
def test_density_integrates_to_one_over_the_shape(shape, seed):
    """The cone's solid angle times the mean of pdf(w) 1{w hits the primitive}, over 2^20
    directions w uniform in a cone holding it (the hit test, not the sampler, says where
    the shape is), is 1 within 5 standard errors (about 1e-3)."""
    p0, e1, e2, x = configuration(seed)
    P0, E1, E2, X = kernel_vectors(p0, e1, e2, x)
    u = np.random.default_rng(1000 + seed).random((2, 1 << 20))
    w, cone = cone_directions(p0, e1, e2, x, u)
    W = mi.Vector3f(*(w[:, k].astype(np.float32) for k in range(3)))
    hit, t = shape.hit(P0, E1, E2, X, W)
    density = shape.pdf(P0, E1, E2, X, X + W * t)
    f = cone * np.where(np.array(hit), np.array(density, dtype=np.float64), 0.0)
    mean, se = f.mean(), f.std(ddof=1) / np.sqrt(f.size)
    assert se < 0.003, se           # the test can tell a 1.5% error
    assert abs(mean - 1.0) < 5 * se, (mean, se)


def test_registering_refuses_a_name_or_kind_id_taken(register):
    for clash in (dataclasses.replace(TRIANGLE_AGAIN, name="triangle"),
                  dataclasses.replace(TRIANGLE_AGAIN, kind_id=1),
                  dataclasses.replace(TRIANGLE_AGAIN, kind_id=-1)):
        with pytest.raises(ValueError, match="light shape"):
            register(clash)
    register(TRIANGLE_AGAIN)
    assert light_shapes.LIGHT_SHAPES[0] is TRIANGLE_AGAIN
    assert light_shapes.supported() == "toy triangles, triangle meshes and rectangles"


# ---------------------------------------------------------------------------------------
# lowdisc_direct renders a shape registered at run time

def three_light_scene():
    """A diffuse floor under a rectangle light and two triangle lights (the second with id
    "toy-light"), seen from straight above; one sample per technique, 16 spp."""
    use_variant(jit_variant("mono"))
    import lowdisc
    from lowdisc.mitsuba_plugins.scenes import scene_path
    lowdisc.register()
    obj = str(scene_path("plane_large_triangle").parent / "meshes" / "large_triangle_light.obj")
    T = mi.ScalarTransform4f()
    scene = {"type": "scene", "integrator": {"type": "lowdisc_direct"},
             "sensor": {"type": "orthographic",
                        "to_world": T.look_at(origin=[0, 0, 0.1], target=[0, 0, 0],
                                              up=[0, 1, 0]),
                        "sampler": {"type": "independent", "sample_count": 16},
                        "film": {"type": "hdrfilm", "width": 24, "height": 24,
                                 "rfilter": {"type": "box"}}},
             "floor": {"type": "rectangle", "to_world": T.scale([4, 4, 1]),
                       "bsdf": {"type": "diffuse", "reflectance": 0.5}}}
    for name, kind, to_world, radiance in (
            ("rect-light", "rectangle", T.translate([0.3, 0.5, 0.3]).scale(0.3), 3.0),
            ("mesh-light", "obj", T.translate([-0.4, 0.3, 0.1]).scale([0.5, 0.5, 1]), 1.0),
            ("toy-light", "obj", T.translate([0.4, -0.3, 0.2]).scale([0.5, 0.5, 1]), 2.0)):
        scene[name] = {"type": kind, "to_world": to_world, "flip_normals": kind == "rectangle",
                       "emitter": {"type": "area", "radiance": radiance}}
        if kind == "obj":
            scene[name].update(filename=obj, face_normals=True)
    return mi.load_dict(scene)


def kinds_of(scene):
    from lowdisc.mitsuba_plugins.integrators import extract_light_primitives
    return set(extract_light_primitives(scene)["kind"].tolist())


def render(scene, seed=3):
    import lowdisc
    with lowdisc.render_guard():
        return np.array(mi.render(scene, seed=seed))


def test_a_third_kind_renders_bit_for_bit_as_the_record_it_copies(register):
    """Three kinds in one scene, each lane taking its own kind's map and density: the
    render is the same, to the bit, as with two kinds (a kernel that gave the third kind
    another kind's result, or none, would differ on the rectangle's or the toy's light)."""
    scene = three_light_scene()
    assert kinds_of(scene) == {0, 1}
    before = render(scene)
    register(TRIANGLE_AGAIN)
    assert kinds_of(scene) == {0, 1, 5}
    after = render(scene)
    assert before.mean() > 0.01
    assert np.array_equal(before, after), np.abs(before - after).max()


def test_a_shape_with_its_own_sampler_converges_to_the_exact_image(register):
    """AREA_TRIANGLE takes the light of scenes/plane_large_triangle.xml: lowdisc_direct
    renders with its sampler and density (the image differs from the triangle record's at
    the same seed) and the integrator's convergence test against Lambert's formula
    passes unchanged."""
    import test_integrator
    scene = test_integrator.load("plane_large_triangle", "mono", sampler="independent",
                                 spp=16, width=16, height=16)
    triangle = render(scene)
    register(AREA_TRIANGLE)
    assert kinds_of(scene) == {6}
    assert not np.array_equal(render(scene), triangle)
    test_integrator.test_plane_renders_converge_to_lamberts_formula("plane_large_triangle",
                                                                  "solid_angle")
