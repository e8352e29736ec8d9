"""Pure controllers: one law for the host Policy and the jitted trainer."""

import numpy as np
import pytest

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


def test_drpsc_pure_controller_is_the_drpsc_policy(policy_and_pure_episodes):
    """The pure DRPSC controller on ``functional.step`` flies the ``drpsc`` Policy's episode.

    Bit for bit, once its commands pass through the float32 action cast a Policy's actions
    get. The scenario's channels draw no random loss or delay, so the two noise sources (the
    policy's generator, the key here) do not matter.
    """
    env, _, state, _, transmit = policy_and_pure_episodes(
        "drpsc_auv_usv", make_policy("drpsc", backend="numpy"), "drpsc", STEPS, 1)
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
