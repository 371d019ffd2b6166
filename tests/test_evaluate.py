"""The nominal-model evaluations over a world axis (anat_mj.model.evaluate): every
world's chain of MuJoCo calls in one C call gives the bits of the same chain through
the Python bindings, world by world, and of NominalModel's own; the stacked matmul of
the sliding-mode and momentum laws is each world's np.dot."""

from __future__ import annotations

import numpy as np
import pytest
from c_build import needs_c_build

from anat_mj.model import build
from anat_mj.model.evaluate import WorldEvaluator, native_evaluations
from anat_mj.model.model_error import apply_model_error
from anat_mj.model.nominal import NominalModel, NominalStack

DT = 1e-3
W = 4


def stack(active: np.ndarray | None = None) -> NominalStack:
    """W worlds of anat5 with their own 10 % mismatch draws."""
    models = []
    for w in range(W):
        m = build(4, True, False)
        apply_model_error(m, mass=0.1, inertia=0.1, damping=0.1, friction=0.1, random=True,
                          rng=np.random.default_rng(w))  # fmt: skip
        models.append(NominalModel(m, DT))
    return NominalStack(models, active)


def states(seed: int = 0) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    q = rng.uniform(-1.0, 1.0, (W, 5))
    q[:, 0] = rng.uniform(0.3, 1.2, W)  # the lift, inside its range
    return q, rng.normal(0, 2.0, (W, 5)), rng.normal(0, 5.0, (W, 5)), rng.normal(0, 1.0, (W, 5))


def evaluate(ev: WorldEvaluator, q, qd, tau, z) -> dict[str, np.ndarray]:
    out = {k: np.zeros((W, 5)) for k in ("acc", "mz", "h", "bias")}
    out["M"] = np.zeros((W, 5, 5))
    ev.accelerations(q, qd, tau, out["acc"])
    ev.mul_m(z, out["mz"])
    ev.dynamics(q, qd, out["M"], out["h"])
    ev.bias_forces(q, qd, out["bias"])
    return out


def test_the_stacked_matmul_is_each_worlds_dot():
    """τ = M a of every world in one np.matmul (the laws' form) equals np.dot per
    world bit for bit: both call BLAS's dgemv per world on this machine."""
    rng = np.random.default_rng(3)
    for n in (3, 5, 7):
        M, a = rng.normal(size=(32, n, n)), rng.normal(size=(32, n))
        one = np.zeros((32, n))
        for w in range(32):
            np.dot(M[w], a[w], out=one[w])
        stacked = np.zeros((32, n))
        np.matmul(M, a[:, :, None], out=stacked[:, :, None])
        assert np.array_equal(one, stacked)


@needs_c_build()
def test_the_c_evaluations_are_the_python_chain_bit_for_bit():
    nominal = stack()
    q, qd, tau, z = states()
    native, python = nominal.evaluator(), nominal.evaluator()
    python.native = False  # the same worlds through the Python bindings
    assert native.native, native_evaluations()
    a, b = evaluate(native, q, qd, tau, z), evaluate(python, q, qd, tau, z)
    for key in a:
        assert np.array_equal(a[key], b[key]), key
    for w in range(W):  # NominalModel's own chain, one world at a time
        M, h = nominal[w].dynamics(q[w], qd[w])
        assert np.array_equal(M, a["M"][w]) and np.array_equal(h, a["h"][w])
        # the factorised solve agrees with a dense one to rounding
        expected = np.linalg.solve(M, tau[w] - h)
        assert np.allclose(a["acc"][w], expected, rtol=1e-9, atol=1e-9)


def test_a_world_that_ended_is_not_evaluated():
    active = np.ones(W, bool)
    nominal = stack(active)
    q, qd, _, _ = states(1)
    python = nominal.evaluator()
    python.native = False
    for ev in (nominal.evaluator(), python):  # in C (where built) and in Python
        active[2] = False
        M, h = np.full((W, 5, 5), 7.0), np.full((W, 5), 7.0)
        ev.dynamics(q, qd, M, h)
        assert (M[2] == 7.0).all() and (h[2] == 7.0).all()
        assert not (M[1] == 7.0).all()
        active[2] = True


@needs_c_build()
def test_the_evaluator_refuses_arrays_it_cannot_hand_to_c():
    nominal = stack()
    ev = nominal.evaluator()
    assert ev.native, native_evaluations()
    q, qd, _, _ = states()
    h = np.zeros((W, 5))
    with pytest.raises(ValueError, match=r"\(4, 5\).*not contiguous"):
        ev.bias_forces(np.asfortranarray(q), qd, h)
    with pytest.raises(ValueError, match=r"expected C-contiguous float64 arrays of shape"):
        ev.bias_forces(q[:3], qd[:3], h[:3])
