"""Economic MPC ([LYAP-OPT]): the energy term k_c atan(1.5‖U‖²/k_c) on the EMPC OCP."""

from auv_marl.evaluation.reproduce_lyap_opt import ECONOMIC_WEIGHTS, economic_run
from auv_marl.evaluation.spread import PerturbedStarts

STARTS = PerturbedStarts(n=3, jitter=1e-6)


def test_energy_term_trades_accuracy_for_effort():
    """In every start (paired), MPC with the energy term spends less control effort and
    ends farther from the formation than MPC without it, and both still converge (< 0.5 m)."""
    plain, economic = ([economic_run(weights, s, STARTS.jitter) for s in STARTS.seeds]
                       for weights in ECONOMIC_WEIGHTS.values())
    for p, e in zip(plain, economic):
        assert e["control_effort"] < 0.97 * p["control_effort"], (p, e)
        assert e["final_formation_error"] > p["final_formation_error"], (p, e)
        assert e["final_formation_error"] < 0.5
