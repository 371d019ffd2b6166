"""References: analytic shapes, derivatives and limit checks."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import TypeAdapter

from anat_mj.config.reference import Reference
from anat_mj.loop.reference import SineStack, bind_reference, check_limits
from anat_mj.stages import ReferenceSample

JOINTS = ("q1", "q2", "q3")
Q0 = np.array([0.9, 0.1, -0.2])
RANGE = np.array([[0.57, 1.27], [-np.pi / 2, np.pi / 2], [-np.pi / 2, np.pi / 2]])


def make(spec: dict):
    ref = TypeAdapter(Reference).validate_python(spec)
    return bind_reference(ref, JOINTS, Q0)


def sample(ref, t):
    out = ReferenceSample(np.zeros(3), np.zeros(3), np.zeros(3))
    ref.sample(t, out)
    return out.q.copy(), out.qd.copy(), out.qdd.copy()


SPECS = [
    {"type": "sine", "amplitude": {"q2": 0.3}, "frequency": 0.7, "phase": {"q2": 0.4}},
    {
        "type": "multisine",
        "components": [
            {"amplitude": {"q2": 0.2, "q3": 0.1}, "frequency": 0.3},
            {"amplitude": {"q2": 0.05}, "frequency": 2.0, "phase": {"q2": 1.0}},
        ],
    },
    {"type": "quintic", "q": {"q1": 1.1, "q3": 0.5}, "start": 0.5, "duration": 1.5},
]


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: s["type"])
def test_derivatives_match_finite_differences(spec):
    ref = make(spec)
    h = 1e-6
    for t in np.linspace(0.0, 3.0, 31):
        q_plus, qd_plus, _ = sample(ref, t + h)
        q_minus, qd_minus, _ = sample(ref, t - h)
        _, qd, qdd = sample(ref, t)
        np.testing.assert_allclose(qd, (q_plus - q_minus) / (2 * h), atol=1e-6)
        np.testing.assert_allclose(qdd, (qd_plus - qd_minus) / (2 * h), atol=1e-5)


def test_quintic_endpoints_are_at_rest():
    ref = make(SPECS[2])
    q, qd, qdd = sample(ref, 0.5)
    np.testing.assert_allclose(q, Q0)
    np.testing.assert_allclose([qd, qdd], 0.0, atol=1e-12)
    q, qd, qdd = sample(ref, 2.0)
    np.testing.assert_allclose(q, [1.1, 0.1, 0.5])
    np.testing.assert_allclose([qd, qdd], 0.0, atol=1e-12)
    q, _, _ = sample(ref, 1.25)  # the midpoint of a quintic is half way
    np.testing.assert_allclose(q, Q0 + 0.5 * (np.array([1.1, 0.1, 0.5]) - Q0))


def test_step_and_hold():
    step = make({"type": "step", "q": {"q2": 0.5}, "time": 1.0})
    assert sample(step, 0.999)[0][1] == 0.1
    assert sample(step, 1.0)[0][1] == 0.5
    hold = make({"type": "hold"})
    np.testing.assert_array_equal(sample(hold, 7.0)[0], Q0)


def test_sine_bounds_and_limit_check():
    ok = make({"type": "sine", "amplitude": {"q2": 1.0}, "frequency": 1})
    check_limits(ok, RANGE, JOINTS)
    bad = make({"type": "sine", "amplitude": {"q2": 1.5}, "frequency": 1})
    with pytest.raises(ValueError, match="q2"):
        check_limits(bad, RANGE, JOINTS)
    many = make(SPECS[1])
    low, high = many.bounds()
    assert high[1] == pytest.approx(0.1 + 0.25)
    assert low[2] == pytest.approx(-0.3)


def test_a_sine_stack_samples_each_world_bit_for_bit_as_the_world_alone():
    """One law, two evaluators: the world axis (arrays) gives a world's floats exactly,
    and both are the analytic sine A sin(ωt + φ) + offset and its derivatives."""
    rng = np.random.default_rng(7)
    worlds = []
    for _ in range(5):
        amp = {"q2": float(rng.uniform(0.05, 0.4)), "q3": float(rng.uniform(0.0, 0.3))}
        spec = {"type": "sine", "amplitude": amp, "frequency": float(rng.uniform(0.1, 2.0)),
                "phase": {"q2": float(rng.uniform(0, 6)), "q3": float(rng.uniform(0, 6))},
                "offset": {"q1": 0.9}}  # fmt: skip
        worlds.append((spec, make(spec)))
    stack = SineStack([trajectory for _, trajectory in worlds])
    q, qd, qdd = (np.zeros((len(worlds), 3)) for _ in range(3))
    for t in np.linspace(0.0, 7.3, 57):
        stack.sample(t, q, qd, qdd)
        for w, (spec, trajectory) in enumerate(worlds):
            alone = sample(trajectory, t)
            for stacked, single in zip((q[w], qd[w], qdd[w]), alone, strict=True):
                assert stacked.tobytes() == single.tobytes()
            omega = 2 * np.pi * spec["frequency"]
            for j, name in ((1, "q2"), (2, "q3")):
                a, phi = spec["amplitude"][name], spec["phase"][name]
                x = omega * t + phi
                assert alone[0][j] == pytest.approx(Q0[j] + a * np.sin(x), abs=1e-12)
                assert alone[1][j] == pytest.approx(a * omega * np.cos(x), abs=1e-12)
                assert alone[2][j] == pytest.approx(-a * omega**2 * np.sin(x), abs=1e-12)
            assert alone[0][0] == 0.9 and alone[1][0] == 0.0 and alone[2][0] == 0.0
