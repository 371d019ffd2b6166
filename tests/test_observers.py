"""Observer gains (Vandermonde, S_θ), convergence on MuJoCo data, validation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import solve_continuous_lyapunov
from test_observers_sim import run_observer, simulate

from anat_mj.errors import ScenarioError
from anat_mj.observers import (
    OBSERVERS,
    exp_hgo_gain,
    exp_hgo_s_matrix,
    hgo_scaled_gains,
    vandermonde_gains,
)
from anat_mj.observers.bank import BankObserver
from anat_mj.observers.gains import companion, eigenvalues_from_w


@pytest.mark.parametrize("w,m", [(2.0, 2), (3.0, 3), (1.5, 5)])
def test_vandermonde_gains_are_polynomial_coefficients(w, m):
    lam = eigenvalues_from_w(w, m)
    K = vandermonde_gains(lam)
    assert np.allclose(K, np.poly(lam)[1:], rtol=1e-10)
    eig = np.sort(np.linalg.eigvals(companion(K)).real)
    assert np.allclose(eig, np.sort(-(w ** np.arange(1, m + 1))), rtol=1e-8)


def test_hgo_scaling_divides_poles_by_t():
    k = hgo_scaled_gains(2.0, 0.05)
    poles = np.sort(np.roots([1, k[0], k[1]]).real)
    assert np.allclose(poles, [-80.0, -40.0])


@pytest.mark.parametrize("theta,m", [(10.0, 2), (3.0, 3), (2.0, 5)])
def test_s_theta_solves_the_lyapunov_equation(theta, m):
    A = np.eye(m, k=1)
    C = np.zeros((1, m))
    C[0, 0] = 1
    S = exp_hgo_s_matrix(theta, m)
    ref = solve_continuous_lyapunov((A + theta / 2 * np.eye(m)).T, C.T @ C)
    assert np.allclose(S, ref, rtol=1e-9, atol=0)
    assert np.allclose(theta * S + A.T @ S + S @ A, C.T @ C, atol=1e-12)
    # all poles at −θ: the characteristic polynomial is (s + θ)^m (a repeated root is
    # ill-conditioned for eigvals, so compare coefficients)
    charpoly = np.poly(A - np.outer(exp_hgo_gain(theta, m), C[0]))
    assert np.allclose(charpoly, np.poly(np.full(m, -theta)), rtol=1e-9)


WRONG = np.array([0.02, 0.1, -0.1, 0.1, -0.1])


BANKS = sorted(k for k, c in OBSERVERS.items() if issubclass(c, BankObserver))  # DOS/GOS


@pytest.mark.parametrize("name", BANKS)
@pytest.mark.parametrize("scheme", ["dos", "gos"])
def test_converges_from_wrong_initial_conditions(name, scheme):
    """x̂(0) off by 0.1 rad / 0.02 m and 0.5 /s: after 1 s the estimates a controller uses
    track the truth (DOS: q and q̇; GOS: q̇, whose readers are driven by the sensors)."""
    run = simulate(2.0)
    obs = OBSERVERS[name](scheme=scheme, qhat0=run.y[0] + WRONG, qdhat0=np.full(5, 0.5))
    rec = run_observer(obs, run)
    late = run.t >= 1.0
    assert np.abs(rec["qhat"][0] - run.q[0]).max() > 0.05
    vrms = np.sqrt(((rec["qdhat"][late] - run.qd[late]) ** 2).mean(axis=0))
    # the floor of a discrete super-twisting x̂2 is its chattering, α·h per step
    floor = 1.5 * obs.alpha * obs.h if name == "stw_uio" else 0.0
    assert np.all(vrms < np.maximum(0.05, floor)), vrms
    if scheme == "dos":
        assert np.abs(rec["qhat"][late] - run.q[late]).max() < 2e-3


@pytest.mark.parametrize(
    "name,kw,key",
    [
        ("hgo", {"T": 1.0}, "hgo.T"),
        ("hgo", {"T": 0.0}, "hgo.T"),
        ("hgo", {"w": 1.0}, "hgo.w"),
        ("hgo", {"w": -2}, "hgo.w"),
        ("hgo", {"scheme": "abc"}, "hgo.scheme"),
        ("hgo", {"residual": "fault"}, "hgo.residual"),
        ("hgo_exp", {"theta": 0}, "hgo_exp.theta"),
        ("stw_uio", {"filter_tau": -1}, "stw_uio.filter_tau"),
        ("stw_uio", {"f_plus": [1, 2]}, "stw_uio.f_plus"),
        ("stw_tosmo", {"f_plus": "x"}, "stw_tosmo.f_plus"),
        ("stw_tosmo", {"coefficients": (1, 2)}, "stw_tosmo.coefficients"),
        ("stw_tosmo", {"substeps": 0}, "stw_tosmo.substeps"),
    ],
)
def test_bad_parameters_raise_scenario_error(name, kw, key):
    with pytest.raises(ScenarioError, match=key.replace(".", r"\.")):
        obs = OBSERVERS[name](**kw)
        from test_observers_sim import nominal

        obs.reset(nominal(), np.zeros(5) + 0.9, np.zeros(5))


def test_euler_instability_is_refused():
    from test_observers_sim import nominal

    obs = OBSERVERS["hgo"](T=0.002)  # poles −1000, −2000 /s at h = 1 ms
    with pytest.raises(ScenarioError, match="substeps"):
        obs.reset(nominal(), np.full(5, 0.9), np.zeros(5))
    OBSERVERS["hgo"](T=0.002, substeps=4).reset(nominal(), np.full(5, 0.9), np.zeros(5))


def test_names_and_signatures():
    from test_observers_sim import nominal

    nom = nominal()
    dos = OBSERVERS["hgo"]()
    dos = dos.reset(nom, np.full(5, 0.9), np.zeros(5))
    assert dos.names[2] == "hgo.dos.q3" and dos.isolates == "sensor"
    assert np.array_equal(dos.signature, np.eye(5, dtype=bool))
    gos = OBSERVERS["stw_tosmo"]().reset(nom, np.full(5, 0.9), np.zeros(5))
    assert gos.names[0] == "stw_tosmo.gos.q1"
    assert np.array_equal(gos.signature, ~np.eye(5, dtype=bool))
    assert not gos.signature.flags.writeable  # frozen: a detector cannot edit the table
    uio = OBSERVERS["stw_uio"]().reset(nom, np.full(5, 0.9), np.zeros(5))
    assert uio.names[4] == "stw_uio.dos.tau5" and uio.isolates == "actuator"
