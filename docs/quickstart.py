# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # anat-mj quickstart
#
# A sensor fault on the ANAT arm, its detection and the supervisor's response, from
# Python. Open this file as a notebook with jupytext (`jupytext --to notebook
# docs/quickstart.py`), or run it as a script; the test suite runs it
# (`tests/test_api.py`). Paths are relative to the repository root.

# %%
from pathlib import Path

import anat_mj

ROOT = Path(__file__).resolve().parents[1] if "__file__" in globals() else Path.cwd()
EXAMPLE = ROOT / "scenarios" / "examples" / "sensor_bias.yaml"

# %% [markdown]
# Load the example with an override (a key path, as a sweep axis writes it). The
# override is validated like the file: a fault onset after the end is refused.

# %%
scenario = anat_mj.load(EXAMPLE, overrides={"duration": 8.0})
try:
    anat_mj.load(EXAMPLE, overrides={"duration": 4.0})
except anat_mj.ScenarioError as err:
    print(err)

# %% [markdown]
# Run it on a seed, with the supervisor's response and without (`response: none`).

# %%
r = anat_mj.run(scenario, seed=3)
baseline = anat_mj.run(scenario, seed=3, overrides={"supervisor.response": "none"})
fault = r.summary.fault("bias_q3")
print(fault.detected, fault.detection_delay, fault.isolated_as)
for event in r.summary.responses:
    print(f"{event['time']:.3f} s  {event['action']}")
print(
    "q3 post-fault RMSE [rad]: response",
    round(r.summary.tracking_rmse_post_fault["q3"], 4),
    "none",
    round(baseline.summary.tracking_rmse_post_fault["q3"], 4),
)

# %% [markdown]
# The timeseries as a DataFrame, per-joint blocks as (T, n) arrays, and a quick look.

# %%
df = r.to_pandas()
q = r.joint("q")
print(df.shape, q.shape)
fig = r.plot()
