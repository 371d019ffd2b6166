"""A plug-in observer written against the public stage contract (docs/extending.md) is
stepped in a batch like a built-in: one instance over every world's axis, each world
equal to its run alone, and its residual estimates each world's own fault."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from anat_mj.config.yaml_io import read_yaml
from anat_mj.errors import ScenarioError
from anat_mj.loop.batch import run_batch, structure_key
from anat_mj.loop.runner import run_scenario
from anat_mj.loop.validate import parse_scenario

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "docs" / "examples"
PLUGIN = EXAMPLES / "first_order_momentum.py"
THESIS = ROOT / "scenarios" / "thesis"


def plugin_scenarios(count: int, duration: float = 1.6, onset: float = 0.8) -> list:
    """``count`` worlds of the chapter-3 momentum scenario with the plug-in observer:
    actuator biases on q2–q5 (2, −1.5, 1, 0.8 N·m), one seed each."""
    faults = [("q2", 2.0), ("q3", -1.5), ("q4", 1.0), ("q5", 0.8)]
    scenarios = []
    for i in range(count):
        data = read_yaml(THESIS / "ch3_momentum_actuator_q3.yaml")
        joint, magnitude = faults[i % len(faults)]
        data.update(duration=duration, seed=i, output={"rerun": False})
        data["faults"][0].update(joint=joint, magnitude=magnitude, onset=onset, id="f")
        data["fdi"] = {
            "observer": {"type": "first_order_momentum:FirstOrderMomentum"},
            "detector": {"type": "threshold", "threshold": [60.0, 1.0, 1.0, 1.0, 0.4]},
        }
        scenarios.append(parse_scenario(data, "plugin.yaml", base_dir=EXAMPLES))
    return scenarios


def test_the_extending_page_shows_the_plugin_as_tested():
    text = (ROOT / "docs" / "extending.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    source = PLUGIN.read_text(encoding="utf-8")
    assert source in blocks
    assert len(source.splitlines()) <= 80


@pytest.mark.slow
def test_a_plugin_observer_steps_a_batch_of_32_like_a_builtin():
    scenarios = plugin_scenarios(32)
    assert len({structure_key(s) for s in scenarios}) == 1  # one world axis of 32
    batch = run_batch(scenarios)
    for w in (0, 13, 31):
        alone = run_scenario(scenarios[w])
        assert alone.columns.keys() == batch[w].columns.keys()
        for name, column in alone.columns.items():
            np.testing.assert_array_equal(batch[w].columns[name], column, err_msg=name)
    for result, scenario in zip(batch, scenarios, strict=True):
        fault = scenario.faults[0]
        late = result.columns["t"] >= fault.onset + 0.4  # four time constants 1/K
        fhat = np.median(result.columns[f"fhat.{fault.joint}"][late])
        assert abs(fhat - fault.magnitude) < 0.2 * abs(fault.magnitude), (fault, fhat)


def test_a_stage_without_the_world_axis_is_refused_at_the_first_tick(tmp_path):
    """A controller written for one world's (n,) arrays would be broadcast over every
    world of a batch: the loop refuses it, naming the stage and the shape expected."""
    (tmp_path / "one_world.py").write_text(
        "import numpy as np\nfrom anat_mj.stages import Controller\n\n\n"
        "class OneWorldPD(Controller):\n"
        "    def reset(self, nominal):\n        self.n = nominal.n\n\n"
        "    def compute(self, u):\n        return np.zeros(self.n)\n"
    )
    data = read_yaml(ROOT / "scenarios" / "examples" / "fault_free.yaml")
    data.update(duration=0.1, controller={"type": "one_world:OneWorldPD"})
    scenario = parse_scenario(data, "one_world.yaml", base_dir=tmp_path)
    with pytest.raises(
        ScenarioError, match=r"controller: compute must return torque .*\(1, 5\).*got \(5,\)"
    ):
        run_scenario(scenario)
    with pytest.raises(ScenarioError, match=r"\(2, 5\)"):
        run_batch([scenario, scenario], [1, 2])
