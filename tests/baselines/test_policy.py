"""The shared control-mode action packing of baselines/policy.py."""

import numpy as np
import pytest

from auv_marl.baselines.policy import control_action


def test_inputs_are_clipped_padded_and_followed_by_the_transmit_flag():
    action = control_action(6, np.array([0.5, -3.0, 2.0]), transmit=True)
    assert action.dtype == np.float32
    np.testing.assert_array_equal(action, [0.5, -1.0, 1.0, 0.0, 0.0, 1.0])
    silent = control_action(6, np.array([0.25, 0.0, -0.75, 0.1, -0.2]), transmit=False)
    np.testing.assert_array_equal(silent, np.float32([0.25, 0.0, -0.75, 0.1, -0.2, -1.0]))


def test_more_inputs_than_the_action_holds_is_an_error():
    with pytest.raises(ValueError, match="at most 3 inputs.*got shape \\(4,\\)"):
        control_action(4, np.zeros(4), transmit=True)
