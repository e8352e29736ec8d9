import numpy as np
import pytest


@pytest.fixture
def lmi_laplacians():
    """[LMI] (LMI paper, Fig. 5) Laplacians and pinning matrices, rows = followers 1..5."""
    l_p = np.array(
        [
            [0, 0, 0, 0, 0],
            [0, 0, 0, 0, 0],
            [-1, 0, 1, 0, 0],
            [-1, 0, 0, 1, 0],
            [0, -1, 0, 0, 1],
        ],
        dtype=float,
    )
    l_v = np.array(
        [
            [1, 0, -1, 0, 0],
            [0, 1, 0, -1, 0],
            [0, 0, 0, 0, 0],
            [0, 0, 0, 0, 0],
            [0, 0, 0, -1, 1],
        ],
        dtype=float,
    )
    return {
        "L_p": l_p,
        "L_p0": np.diag([1.0, 1.0, 0.0, 0.0, 0.0]),
        "L_v": l_v,
        "L_v0": np.diag([0.0, 0.0, 1.0, 1.0, 1.0]),
    }
