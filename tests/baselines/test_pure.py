"""Pure controllers: one law for the host Policy and the jitted trainer."""

import numpy as np
import pytest

import auv_marl
from auv_marl import functional
from auv_marl.baselines import make_policy
from auv_marl.baselines.pure import (
    FormationPDController,
    PureController,
    list_pure_controllers,
    make_pure_controller,
)
from auv_marl.envs.vector import BatchedFormationEnv

STEPS = 200


def test_drpsc_pure_controller_is_the_drpsc_policy():
    """The pure DRPSC controller on ``functional.step`` flies the ``drpsc`` Policy's episode.

    Bit for bit, once its commands pass through the float32 action cast a Policy's actions
    get (the action space is float32; the pure controller hands over float64 controls).
    The scenario's channels draw no random loss or delay, so the two noise sources (the
    policy's generator, the key here) do not matter.
    """
    env = auv_marl.make_env("drpsc_auv_usv")
    policy = make_policy("drpsc", backend="numpy")
    env.reset(seed=1)
    policy.reset(env, 1)
    spec, pure = env.spec_core, make_pure_controller("drpsc")
    rng = np.random.default_rng(1)
    state, _ = functional.reset(spec, rng)
    policy_state = pure.init(spec, state, np)
    for _ in range(STEPS):
        env.step(policy.act(env.local_views()))
        controls, transmit, policy_state = pure.act(spec, state, policy_state, rng, np)
        as_actions = tuple((u / g.input_limit).astype(np.float32).astype(float) * g.input_limit
                           for u, g in zip(controls, spec.groups))
        state, *_ = functional.step_controls(spec, state, as_actions, transmit, rng)
    for mine, reference in zip(state.core.groups, env.core_state.groups):
        np.testing.assert_array_equal(mine, reference)
    assert not np.any(transmit), "DRPSC does not broadcast follower states by default"


def test_pure_controllers_are_registered_and_refuse_what_they_cannot_drive():
    assert {"formation_pd", "drpsc", "ftsmc", "smc"} <= set(list_pure_controllers())
    for name in list_pure_controllers():
        assert isinstance(make_pure_controller(name), PureController)
    with pytest.raises(ValueError, match="pure controller 'bogus': unknown"):
        make_pure_controller("bogus")
    spec = functional.build("training_small")
    state, _ = functional.reset(spec, np.random.default_rng(0))
    with pytest.raises(ValueError, match="DRPSC needs"):
        make_pure_controller("drpsc").init(spec, state, np)
    spec = functional.build("drpsc_auv_usv")
    state, _ = functional.reset(spec, np.random.default_rng(0))
    with pytest.raises(ValueError, match="kinematic_auv groups only"):
        FormationPDController().init(spec, state, np)
    with pytest.raises(ValueError, match="needs base_controller, a pure controller"):
        BatchedFormationEnv("training_small", n_envs=1, action_mode="trigger",
                            base_controller=make_policy("formation_pd"))
