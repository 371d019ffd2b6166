"""FTC through the runner: observer + controller stability from random initial
conditions, and reconfiguration on an isolated sensor fault (real plant, noise and
model mismatch on)."""

from __future__ import annotations

import numpy as np
import pytest

from anat_mj.loop.runner import run_scenario
from anat_mj.loop.validate import parse_scenario
from anat_mj.stages import ControlInput

FDI_ACT = {
    "observer": {"type": "stw_tosmo", "scheme": "dos", "residual": "fault"},
    "detector": {"type": "threshold", "threshold": [30.0, 1.5, 1.5, 1.5, 1.5], "startup": 1.0},
}
HOME = {"q1": 0.9, "q2": 0.0, "q3": 0.0, "q4": 0.0, "q5": 0.0}


@pytest.mark.slow
def test_observer_and_controller_do_not_diverge_from_random_initial_conditions():
    # 50 seeds; q(0) uniform in the middle 60 % of each joint's range, reference: hold
    # the home pose. Ch. 4's assumptions: bounded Δ (the default mismatch), no fault.
    rng = np.random.default_rng(4932)
    lo = np.array([0.57, -1.5708, -1.5708, -1.5708, -1.5708])
    hi = np.array([1.27, 1.5708, 1.5708, 1.5708, 1.5708])
    mid, half = (lo + hi) / 2, 0.3 * (hi - lo)
    finals = []
    for seed in range(50):
        q0 = rng.uniform(mid - half, mid + half)
        doc = {
            "name": f"stability_{seed}",
            "duration": 3.0,
            "seed": seed,
            "initial": {"q": {f"q{i + 1}": float(v) for i, v in enumerate(q0)}},
            "reference": {"type": "hold", "q": HOME},
            "fdi": FDI_ACT,
            "controller": {"type": "stw_sosm_ftc"},
            "output": {"rerun": False},
        }
        res = run_scenario(parse_scenario(doc))
        assert res.status == "ok", (seed, q0, res.summary.get("error"))
        c = res.columns
        err = [abs(c[f"qref.q{i}"][-1] - c[f"q.q{i}"][-1]) for i in range(1, 6)]
        finals.append(max(err))
    # not only bounded: every run has converged to the hold pose within 3 s
    assert max(finals) < 0.01, finals


SEEN: list[tuple[float, np.ndarray, np.ndarray, float]] = []


def _record(u: ControlInput, e3: float) -> None:
    SEEN.append((u.t, u.q[0].copy(), u.sensor_ok[0].copy(), e3))  # the run's one world


from anat_mj.control.stw_sosm import STWSOSMFTC  # noqa: E402


class RecordingSTW(STWSOSMFTC):
    """STW-SOSM-FTC that records its position feedback and its own e of q3 (world 0:
    a run alone is a world axis of one)."""

    def compute(self, u: ControlInput) -> np.ndarray:
        tau = super().compute(u)
        _record(u, float(self.e[0, 2]))
        return tau


def test_isolated_sensor_bias_is_corrected_in_the_control_law():
    """The supervisor corrects the q3 reading by the identified fault (docs/
    fault-tolerance.md): the controller's feedback is (y − ĉ)/ĝ, the true q3 to within
    the noise and what the weighing of bias and scale leaves, and that is what the
    control law's error is made of."""
    SEEN.clear()
    doc = {
        "name": "reconfigure_q3",
        "duration": 3.0,
        "seed": 3,
        "reference": {"type": "sine", "amplitude": {"q2": 0.3, "q3": 0.2}, "frequency": 0.1},
        "faults": [
            {
                "id": "bias_q3",
                "target": "sensor",
                "joint": "q3",
                "type": "bias",
                "magnitude": 0.05,
                "onset": 1.5,
            }
        ],
        "fdi": {
            "observer": {"type": "stw_tosmo", "scheme": "gos", "residual": "output"},
            "detector": {
                "type": "threshold",
                "threshold": 0.02,
                "persistence": 0.005,
                "startup": 1.0,
            },
        },
        "controller": {"type": f"{__name__}:RecordingSTW"},
        "output": {"rerun": False},
    }
    res = run_scenario(parse_scenario(doc))
    assert res.status == "ok"
    events = [e for e in res.events if e["action"].startswith("reading of")]
    assert events and events[0]["joint"] == "q3", res.events
    t_iso = events[0]["time"]
    assert 1.5 <= t_iso < 1.6  # within the detector's isolation delay
    c = res.columns
    t = np.asarray(c["t"])
    times = np.array([s[0] for s in SEEN])
    fb3 = np.array([s[1][2] for s in SEEN])
    ok3 = np.array([s[2][2] for s in SEEN])
    e3 = np.array([s[3] for s in SEEN])
    after = times > t_iso + 1e-9
    assert ok3.all()  # corrected, not substituted
    y3, q3, qref3 = (np.asarray(c[f"{k}.q3"]) for k in ("y", "q", "qref"))
    k = np.searchsorted(t, times[after])
    # the feedback is the reading under the logged correction, (y − c)/g; q3 is slow
    # at the onset (near its turning point), so bias and scale are weighed (c < 0.05,
    # g > 1), and what the weighing leaves is |g − 1|/g · |q3 − q3(onset)| at most
    offset, gain = events[0]["offset"], events[0]["gain"]
    assert np.allclose(fb3[after], (y3[k] - offset) / gain, atol=1e-9)
    assert abs(offset + (gain - 1.0) * q3[np.searchsorted(t, 1.5)] - 0.05) < 2e-3
    left = abs(gain - 1.0) / gain * np.max(np.abs(q3[k] - q3[np.searchsorted(t, 1.5)]))
    assert np.max(np.abs(fb3[after] - q3[k])) < left + 2e-3  # the 0.05 bias is not in it
    assert np.allclose(e3[after], fb3[after] - qref3[k])
    # from the jump to the correction the loop holds the feedback at its prediction:
    # the controller never sees the 0.05 jump (docs/fault-tolerance.md, feedback hold)
    held = (times >= 1.5) & ~after
    kh = np.searchsorted(t, times[held])
    assert held.sum() >= 5 and np.max(np.abs(fb3[held] - q3[kh])) < 2e-3


def test_actuator_bias_is_accommodated_once_the_observer_has_converged():
    # The ch4 fault (2 N·m on q3, abrupt) under stw_sosm_ftc with noise and mismatch:
    # f̂ converges to +Δτ in joint-torque units, and 5 s after the onset the tracking
    # error is back at its pre-fault level (the onset transient is docs/control.md's
    # "Why claim (b) fails"; it is not asserted here).
    onset, mag = 3.0, 2.0
    doc = {
        "name": "accommodate_q3",
        "duration": 10.0,
        "seed": 7,
        "reference": {
            "type": "sine",
            "amplitude": {"q1": 0.05, "q2": 0.3, "q3": 0.2, "q4": 0.2, "q5": 0.2},
            "frequency": 0.1,
        },
        "faults": [
            {
                "id": "act_q3",
                "target": "actuator",
                "joint": "q3",
                "type": "bias",
                "magnitude": mag,
                "onset": onset,
            }
        ],
        "fdi": FDI_ACT,
        "controller": {"type": "stw_sosm_ftc"},
        "output": {"rerun": False},
    }
    res = run_scenario(parse_scenario(doc))
    assert res.status == "ok", res.summary.get("error")
    c = res.columns
    t = np.asarray(c["t"])
    fhat3 = np.asarray(c["fhat.q3"])
    assert abs(fhat3[t >= onset + 5.0].mean() - mag) < 0.1 * mag
    e3 = np.asarray(c["qref.q3"]) - np.asarray(c["q.q3"])
    pre = np.sqrt(np.mean(e3[(t >= 1.5) & (t < onset)] ** 2))
    late = np.sqrt(np.mean(e3[t >= onset + 5.0] ** 2))
    assert late <= 2.0 * pre, (late, pre)
