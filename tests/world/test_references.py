import math

import numpy as np
import pytest

from auv_marl.world.references import (
    HelixReference,
    LineReference,
    circle_reference,
    drpsc_circle,
    empc_reference,
    lmi_spiral,
    make_reference,
    pt_adrc_spiral_dive,
)

REFERENCES = {
    "line": LineReference((1.0, -2.0, 3.0), (0.5, -0.2, 0.1)),
    "line_fixed_heading": LineReference((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), heading=0.3),
    "ellipse_helix": HelixReference((1.0, 2.0, -3.0), 5.0, 3.0, 0.4, climb_rate=-0.2, phase=0.7),
    "cw_circle": circle_reference((0.0, 0.0, -5.0), 4.0, -0.3),
    "linear_heading": HelixReference((0.0, 0.0, 0.0), 2.0, 2.0, 0.5, heading_mode="linear",
                                     heading0=0.2, heading_rate=0.05),
    "empc": empc_reference(),
    "lmi": lmi_spiral(),
    "pt_adrc": pt_adrc_spiral_dive(),
    "drpsc": drpsc_circle(),
}

TIMES = np.array([0.0, 0.37, 2.0, 11.3, 47.0])


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


@pytest.mark.parametrize("name", sorted(REFERENCES))
def test_derivatives_match_finite_differences(name):
    ref = REFERENCES[name]
    h = 1e-5
    for t in TIMES:
        plus, minus, mid = ref.sample(t + h), ref.sample(t - h), ref.sample(t)
        np.testing.assert_allclose((plus.position - minus.position) / (2 * h), mid.velocity,
                                   atol=1e-6, rtol=1e-6)
        np.testing.assert_allclose((plus.velocity - minus.velocity) / (2 * h), mid.acceleration,
                                   atol=1e-6, rtol=1e-6)
        yaw_fd = _wrap(plus.heading - minus.heading) / (2 * h)
        np.testing.assert_allclose(yaw_fd, mid.yaw_rate, atol=1e-6, rtol=1e-6)


@pytest.mark.parametrize("name", ["ellipse_helix", "cw_circle", "lmi", "pt_adrc"])
def test_tangent_heading_is_the_horizontal_course(name):
    sample = REFERENCES[name].sample(TIMES)
    course = np.arctan2(sample.velocity[:, 1], sample.velocity[:, 0])
    np.testing.assert_allclose(_wrap(sample.heading - course), 0.0, atol=1e-12)


def test_batched_time_matches_scalar_calls():
    ref = REFERENCES["ellipse_helix"]
    batch = ref.sample(TIMES.reshape(5, 1))
    assert batch.position.shape == (5, 1, 3)
    assert batch.heading.shape == (5, 1)
    for i, t in enumerate(TIMES):
        single = ref.sample(float(t))
        assert single.position.shape == (3,) and np.shape(single.yaw_rate) == ()
        np.testing.assert_allclose(batch.position[i, 0], single.position)
        np.testing.assert_allclose(batch.yaw_rate[i, 0], single.yaw_rate)


def test_empc_preset_values():
    s = empc_reference().sample(3.0)
    np.testing.assert_allclose(s.position, (3.0, 3.0, 3.0))
    np.testing.assert_allclose(s.heading, math.pi / 4)
    # u_d = sqrt(2) along the heading, w_d = 1 ([EMPC]).
    np.testing.assert_allclose(np.hypot(*s.velocity[:2]), math.sqrt(2))
    np.testing.assert_allclose(s.velocity[2], 1.0)
    np.testing.assert_allclose(empc_reference().sample(20.0).position, (20.0, 20.0, 20.0))


def test_lmi_preset_values():
    ref = lmi_spiral()
    for t in (0.0, 125.0, 250.0, 731.0):
        w = 0.002 * math.pi * t
        expected = (50 * math.cos(w), 60 * math.sin(w), 0.06 * t)
        np.testing.assert_allclose(ref.sample(t).position, expected, atol=1e-12)
    np.testing.assert_allclose(ref.sample(0.0).heading, math.pi / 2)


def test_pt_adrc_preset_is_a_dive():
    ref = pt_adrc_spiral_dive()
    for t in (0.0, 7.0, 31.4159, 100.0):
        expected = (7 * math.cos(0.1 * t) - 27, 7 * math.sin(0.1 * t), -(0.1 * t + 2))
        np.testing.assert_allclose(ref.sample(t).position, expected, atol=1e-12)
    assert ref.sample(10.0).velocity[2] < 0  # z up: diving
    np.testing.assert_allclose(ref.sample(0.0).heading, math.pi / 2)  # initial ψ = 0.5π


def test_drpsc_preset_values():
    ref = drpsc_circle()
    for t in (0.0, 28.0, 180.0, 350.0):
        s = ref.sample(t)
        np.testing.assert_allclose(
            s.position, (8 * math.cos(0.02 * t), 8 * math.sin(0.02 * t), -10 - 0.1 * t),
            atol=1e-12)
        np.testing.assert_allclose(s.heading, 0.001 * t)
        np.testing.assert_allclose(s.yaw_rate, 0.001)
    literal = drpsc_circle(z0=10.0, climb_rate=-0.1)
    np.testing.assert_allclose(literal.sample(100.0).position[2], 0.0, atol=1e-12)


def test_numpy_jax_parity(jnp64):
    import jax

    samples = jax.jit(lambda t: {n: r.sample(t, jnp64) for n, r in REFERENCES.items()})(TIMES)
    for name, ref in REFERENCES.items():
        a, b = ref.sample(TIMES), samples[name]
        for field in a._fields:
            np.testing.assert_allclose(np.asarray(getattr(b, field)), getattr(a, field),
                                       rtol=1e-12, atol=1e-12, err_msg=f"{name}.{field}")


def test_jit_with_traced_time_and_traced_parameters(jnp64):
    import jax

    ref = REFERENCES["ellipse_helix"]
    position = jax.jit(lambda t: ref.sample(t, jnp64).position)(2.0)
    np.testing.assert_allclose(np.asarray(position), ref.sample(2.0).position, rtol=1e-12)

    def radius_sweep(r):  # builds the frozen dataclass from a tracer: validation is skipped
        return HelixReference((0.0, 0.0, 0.0), r, r, 0.5).sample(1.0, jnp64).position

    np.testing.assert_allclose(np.asarray(jax.jit(radius_sweep)(3.0)),
                               HelixReference((0.0, 0.0, 0.0), 3.0, 3.0, 0.5).sample(1.0).position)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"radius_x": -1.0}, "radius_x"),
        ({"center": (0.0, 0.0)}, "center"),
        ({"heading_mode": "spin"}, "heading_mode"),
        ({"heading_rate": 0.1}, "heading_rate"),
        ({"angular_rate": 0.0}, "angular_rate"),
        ({"phase": float("nan")}, "phase"),
        ({"climb_rate": "fast"}, "climb_rate"),
    ],
)
def test_helix_validation_names_the_field(kwargs, match):
    base = {"center": (0.0, 0.0, 0.0), "radius_x": 1.0, "radius_y": 1.0, "angular_rate": 0.1}
    with pytest.raises(ValueError, match=match):
        HelixReference(**{**base, **kwargs})


def test_make_reference_types_and_presets():
    line = make_reference({"type": "line", "start": [0, 0, 0], "velocity": [1, 1, 0],
                           "heading_deg": 90})
    assert isinstance(line, LineReference)
    np.testing.assert_allclose(line.sample(1.0).heading, math.pi / 2)
    helix = make_reference({"type": "helix", "center": [0, 0, 0], "radius": 3,
                            "angular_rate": 0.2, "climb_rate": -0.1, "phase_deg": 90})
    np.testing.assert_allclose(helix.sample(0.0).position, (0.0, 3.0, 0.0), atol=1e-12)
    circle = make_reference({"type": "circle", "center": [0, 0, -4], "radius_x": 2,
                             "radius_y": 1, "angular_rate": 0.5})
    assert circle.climb_rate == 0.0
    for kind, expected in [("empc", (3, 3, 3)), ("lmi_spiral", lmi_spiral().sample(3.0).position),
                           ("pt_adrc_spiral_dive", pt_adrc_spiral_dive().sample(3.0).position),
                           ("drpsc_circle", drpsc_circle().sample(3.0).position)]:
        np.testing.assert_allclose(make_reference({"type": kind}).sample(3.0).position, expected)
    deep = make_reference({"type": "drpsc_circle", "z0": -20.0})
    np.testing.assert_allclose(deep.sample(0.0).position[2], -20.0)


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        ({"type": "helix", "center": [0, 0, 0], "radius": 1, "angular_rate": 1,
          "climb_rate": 0, "radius_z": 2}, "radius_z"),
        ({"type": "circle", "center": [0, 0, 0], "radius": 1, "angular_rate": 1,
          "climb_rate": 0.1}, "climb_rate"),
        ({"type": "empc", "speed": 2}, "speed"),
        ({"type": "line", "start": [0, 0, 0]}, "velocity"),
        ({"type": "line", "start": [0, 0, 0], "velocity": [1, 0, 0], "heading": 0,
          "heading_deg": 0}, "heading_deg"),
        ({"type": "zigzag"}, "zigzag"),
        ({"start": [0, 0, 0]}, "type"),
        ({"type": "helix", "center": [0, 0, 0], "radius": 1, "angular_rate": 1}, "climb_rate"),
    ],
)
def test_make_reference_errors_name_the_key(spec, match):
    with pytest.raises(ValueError, match=match):
        make_reference(spec)
