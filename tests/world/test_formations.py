import math

import numpy as np
import pytest

from auv_marl.world.formations import (
    FixedOffsets,
    LengthAzimuthFormation,
    RotatingOffsets,
    drpsc_formation,
    empc_triangle,
    formation_targets,
    lmi_formation,
    make_formation,
    pt_adrc_formation,
    ring_formation,
)
from auv_marl.world.references import HelixReference, pt_adrc_spiral_dive

FORMATIONS = {
    "fixed_world": FixedOffsets([[1.0, 2.0, 3.0], [-1.0, 0.5, 0.0]]),
    "fixed_leader": FixedOffsets([[1.0, 2.0, 3.0], [-1.0, 0.5, 0.0], [0.0, -3.0, 1.0]],
                                 frame="leader"),
    "length_azimuth": LengthAzimuthFormation([4.0, 2.0, 3.0], [0.5, -0.5, 2.0],
                                             [0.0, 1.0, -1.0]),
    "rotating": RotatingOffsets([[2.0, 2.0, 1.0], [-2.0, 1.0, -1.0]], 0.1, phase=[0.0, 0.3]),
    "empc": empc_triangle(),
    "pt_adrc": pt_adrc_formation(),
    "drpsc": drpsc_formation(),
    "lmi": lmi_formation(),
    "ring": ring_formation(5, 3.0, depth_offset=-1.0),
}


def heading(t):  # a turning leader: ψ(t) = 0.3 + 0.2 t + 0.05 t², ψ̇ = 0.2 + 0.1 t
    return 0.3 + 0.2 * t + 0.05 * t * t, 0.2 + 0.1 * t


@pytest.mark.parametrize("name", sorted(FORMATIONS))
def test_offset_rates_match_finite_differences(name):
    formation = FORMATIONS[name]
    h = 1e-6
    for t in (0.0, 1.3, 7.0, 40.0):
        (psi_p, _), (psi_m, _), (psi, rate) = heading(t + h), heading(t - h), heading(t)
        fd = (formation.offsets(t + h, psi_p) - formation.offsets(t - h, psi_m)) / (2 * h)
        analytic = formation.offset_rates(t, psi, rate)
        assert analytic.shape == (formation.n_followers, 3)
        np.testing.assert_allclose(analytic, fd, atol=1e-6)


def test_empc_triangle_is_equilateral_with_side_4():
    formation = empc_triangle()
    for psi in np.linspace(-math.pi, math.pi, 9):
        delta = formation.offsets(0.0, psi)
        np.testing.assert_allclose(np.linalg.norm(delta, axis=1), 4.0)
        np.testing.assert_allclose(np.linalg.norm(delta[0] - delta[1]), 4.0)
        forward = np.array([math.cos(psi), math.sin(psi), 0.0])
        assert np.all(delta @ forward < 0)  # both followers trail the leader
    # eq. (3) literally: x_d = x_L - l cos(ψ_L + φ), y_d = y_L - l sin(ψ_L + φ)
    psi = math.pi / 4
    np.testing.assert_allclose(
        formation.offsets(0.0, psi)[1],
        (-4 * math.cos(psi + math.pi / 6), -4 * math.sin(psi + math.pi / 6), 0.0))


def test_leader_frame_offsets_rotate_with_heading():
    formation = FixedOffsets([[2.0, 0.0, 1.0]], frame="leader")
    np.testing.assert_allclose(formation.offsets(0.0, math.pi / 2), [[0.0, 2.0, 1.0]],
                               atol=1e-12)
    world = FixedOffsets([[2.0, 0.0, 1.0]])
    np.testing.assert_allclose(world.offsets(0.0, math.pi / 2), [[2.0, 0.0, 1.0]])


def test_pt_adrc_offsets_match_table_3_and_initial_positions():
    formation = pt_adrc_formation()
    t = 13.0
    delta = formation.offsets(t, 0.0)
    c, s = math.cos(t / 10), math.sin(t / 10)
    np.testing.assert_allclose(np.abs(delta), [[2 * abs(c), 2 * abs(s), 1.0]] * 4)
    # At t = 0 the desired positions are near the printed initial positions (Table 2, depth
    # positive down in the paper → z = -depth here).
    target = pt_adrc_spiral_dive().sample(0.0).position
    printed = np.array([[-22.5, 0.8, -0.5], [-22.3, 0.6, -3.2], [-17.7, 0.6, -0.3],
                        [-17.8, 0.5, -2.8]])
    desired = target + formation.offsets(0.0, 0.0)
    assert np.max(np.abs(desired - printed)) < 1.0


def test_formation_targets_velocity_is_derivative_of_position():
    ref = HelixReference((0.0, 0.0, 0.0), 6.0, 4.0, 0.3, climb_rate=-0.2)
    h = 1e-6
    for name in ("fixed_leader", "length_azimuth", "rotating"):
        formation = FORMATIONS[name]
        for t in (0.5, 9.0):
            p_plus, _ = formation_targets(formation, ref.sample(t + h), t + h)
            p_minus, _ = formation_targets(formation, ref.sample(t - h), t - h)
            _, velocity = formation_targets(formation, ref.sample(t), t)
            np.testing.assert_allclose(velocity, (p_plus - p_minus) / (2 * h), atol=1e-5)


@pytest.mark.parametrize("name", sorted(FORMATIONS))
def test_batched_inputs_match_scalar_calls(name):
    formation = FORMATIONS[name]
    t = np.array([0.0, 3.0, 8.0, 20.0])
    psi, rate = np.array([0.0, 0.5, 1.0, 2.0]), np.array([0.1, -0.2, 0.0, 0.3])
    offsets, rates = formation.offsets(t, psi), formation.offset_rates(t, psi, rate)
    assert offsets.shape == rates.shape == (4, formation.n_followers, 3)
    for i in range(4):
        np.testing.assert_allclose(offsets[i], formation.offsets(t[i], psi[i]))
        np.testing.assert_allclose(rates[i], formation.offset_rates(t[i], psi[i], rate[i]))
    assert formation.offsets(1.0, psi).shape == (4, formation.n_followers, 3)  # broadcast t


def test_numpy_jax_parity(jnp64):
    import jax

    t, psi, rate = np.array([0.0, 12.5]), np.array([0.2, -2.0]), np.array([0.1, -0.4])

    def evaluate(t, psi, rate, xp):  # batched over two instants; one jit for all formations
        return {name: (f.offsets(t, psi, xp), f.offset_rates(t, psi, rate, xp))
                for name, f in FORMATIONS.items()}

    expected = evaluate(t, psi, rate, np)
    got = jax.jit(lambda *a: evaluate(*a, jnp64))(t, psi, rate)
    for name in FORMATIONS:
        for a, b in zip(expected[name], got[name], strict=True):
            np.testing.assert_allclose(np.asarray(b), a, rtol=1e-12, atol=1e-12, err_msg=name)


def test_jit_closure(jnp64):
    import jax

    formation = FORMATIONS["rotating"]
    jitted = jax.jit(lambda t, psi: formation.offsets(t, psi, jnp64))
    np.testing.assert_allclose(np.asarray(jitted(3.0, 0.1)), formation.offsets(3.0, 0.1))


def test_presets_have_paper_sizes():
    assert empc_triangle().n_followers == 2
    assert pt_adrc_formation().n_followers == 4
    assert drpsc_formation().n_followers == 5
    assert lmi_formation().n_followers == 5
    offsets = lmi_formation().offsets(0.0, 0.0)
    assert len({tuple(row) for row in offsets}) == 5
    np.testing.assert_allclose(np.sort(np.abs(offsets[:, 0])), [20, 20, 40, 40, 60])


def test_make_formation_builds_each_type():
    fixed = make_formation({"type": "fixed", "offsets": [[1, 0, 0], [0, 1, 0]],
                            "frame": "leader"}, 2)
    assert fixed.frame == "leader" and fixed.n_followers == 2
    la = make_formation({"type": "length_azimuth", "lengths": 4, "azimuths_deg": [-30, 30]}, 2)
    np.testing.assert_allclose(la.offsets(0.0, 0.7), empc_triangle().offsets(0.0, 0.7))
    rot = make_formation({"type": "rotating", "amplitudes": [2, 2, 1], "angular_rate": 0.1}, 3)
    assert rot.n_followers == 3
    ring = make_formation({"type": "ring", "radius": 5.0}, 6)
    np.testing.assert_allclose(np.linalg.norm(ring.offsets(0.0, 0.0)[:, :2], axis=1), 5.0)
    np.testing.assert_allclose(ring.offsets(0.0, 0.0)[0], (-5.0, 0.0, 0.0), atol=1e-12)
    for kind, n in [("empc", 2), ("pt_adrc", 4), ("drpsc", 5), ("lmi", 5)]:
        assert make_formation({"type": kind}, n).n_followers == n


@pytest.mark.parametrize(
    ("spec", "n", "match"),
    [
        ({"type": "fixed", "offsets": [[1, 0, 0], [0, 1, 0]]}, 3,
         r"2 entries, expected n_followers = 3"),
        ({"type": "length_azimuth", "lengths": [4, 4], "azimuths": [0.1, 0.2, 0.3]}, 2,
         r"azimuths has 3 entries, expected n_followers = 2"),
        ({"type": "empc"}, 3, r"defines 2 followers, expected n_followers = 3"),
        ({"type": "fixed", "offsets": [[1, 0, 0]], "frmae": "world"}, 1, "frmae"),
        ({"type": "length_azimuth", "lengths": 4, "azimuths": 0.1, "azimuths_deg": 3}, 1,
         "azimuths_deg"),
        ({"type": "rotating", "amplitudes": [1, 1, 1]}, 1, "angular_rate"),
        ({"type": "fixed", "offsets": [[1, 0, 0]], "frame": "body"}, 1, "frame"),
        ({"type": "wedge"}, 1, "wedge"),
        ({"type": "fixed", "offsets": [[1, 0]]}, 1, "offsets"),
    ],
)
def test_make_formation_errors(spec, n, match):
    with pytest.raises(ValueError, match=match):
        make_formation(spec, n)


def test_dataclass_validation_names_field():
    with pytest.raises(ValueError, match="LengthAzimuthFormation.lengths"):
        LengthAzimuthFormation([-1.0], [0.0])
    with pytest.raises(ValueError, match="RotatingOffsets.phase"):
        RotatingOffsets([[1.0, 1.0, 1.0]], 0.1, phase=[0.0, 1.0])


@pytest.mark.parametrize("name", sorted(FORMATIONS))
def test_time_invariant_formations_give_the_t0_offsets_at_every_time(name):
    formation = FORMATIONS[name]
    times = [0.0, 0.1, 3.7, 250.0, 1e4]
    headings = [0.0, 0.3, -2.0]
    changes = any(
        not np.array_equal(formation.offsets(t, h, np), formation.offsets(0.0, h, np))
        for t in times
        for h in headings
    )
    assert formation.time_invariant == (not changes)
    if formation.time_invariant:
        for t in times:
            for h in headings:
                got, first = formation.offsets(t, h, np), formation.offsets(0.0, h, np)
                assert got.tobytes() == first.tobytes(), (t, h)
