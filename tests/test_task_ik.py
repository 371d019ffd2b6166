"""Differential IK on anat7 and anat5, both solvers: convergence to reachable targets
from a bent pose, frozen joints, J q̇ = ẋ_ref, joint and velocity limits, orientation
hold, path tracking in kinematic simulation, and obstacle clearance."""

from __future__ import annotations

import copy
import functools
from pathlib import Path

import mujoco
import numpy as np
import pytest

from anat_mj.model.assemble import build, build_spec
from anat_mj.model.kinematics import tool_jacobian
from anat_mj.task.errors import TaskDefinitionError
from anat_mj.task.ik import IkSolver, MinkSolver, PinvSolver, make_solver
from anat_mj.task.metrics import (
    attained_positions,
    completed,
    iso9283,
    min_obstacle_distance,
    tool_max_error,
    tool_rmse,
)
from anat_mj.task.obstacles import Sphere, add_to_spec
from anat_mj.task.path import PathSample, ToolPath

SOLVERS = {"pinv": PinvSolver, "mink": MinkSolver}
#: Bent start poses: the straight ``home`` is at full extension (a singularity).
BENT = {
    "anat7": np.array([0.9, 0.5, -0.8, -0.8, 0.3, 0.0, 0.0]),
    "anat5": np.array([0.9, 0.5, -0.8, -0.8, 0.3]),
}
#: Reachable tool displacements from the bent pose [m].
OFFSETS = [(0.05, 0.0, 0.0), (0.0, 0.05, 0.0), (-0.05, 0.03, -0.02)]
DT = 0.01  # IK period [s]
CONVERGED = 1e-4  # [m]
FROZEN_DRIFT = 1e-9  # [rad]


@functools.cache
def _model(name: str) -> mujoco.MjModel:
    return build() if name == "anat7" else build(trunk=4, wrist=False)


def _solver(kind: str, model_name: str, **options) -> IkSolver:
    return SOLVERS[kind](_model(model_name), **options)


def _rest(position: np.ndarray, orientation: np.ndarray | None = None) -> PathSample:
    zero = np.zeros(3)
    return PathSample(0.0, np.asarray(position, float), zero, zero, orientation, 0, 0)


MODELS_DIR = Path(__file__).resolve().parent.parent / "models"


@pytest.mark.parametrize("model_name", ["anat7", "anat5"])
def test_built_models_are_the_checked_in_files(model_name):
    built = _model(model_name)
    checked_in = mujoco.MjModel.from_xml_path(str(MODELS_DIR / f"{model_name}.xml"))
    assert built.nq == checked_in.nq == len(BENT[model_name])
    q = BENT[model_name]
    a, b = mujoco.MjData(built), mujoco.MjData(checked_in)
    a.qpos[:] = b.qpos[:] = q
    mujoco.mj_kinematics(built, a)
    mujoco.mj_kinematics(checked_in, b)
    np.testing.assert_allclose(a.site("tool").xpos, b.site("tool").xpos, atol=1e-6)


@pytest.mark.parametrize("kind", SOLVERS)
@pytest.mark.parametrize("model_name", ["anat7", "anat5"])
@pytest.mark.parametrize("offset", OFFSETS)
@pytest.mark.parametrize("frozen", [(), (2,), (3,)])
def test_converges_to_reachable_targets_with_frozen_joints_still(kind, model_name, offset, frozen):
    solver = _solver(kind, model_name)
    q0 = BENT[model_name]
    target = _rest(solver.tool_position(q0) + np.array(offset))
    frozen_set = frozenset(frozen)
    q, qdots = q0.copy(), []
    for _ in range(100):
        step = solver.solve(q, target, DT, frozen_set)
        q = step.q
        qdots.append(step.qdot)
    error = np.linalg.norm(solver.tool_position(q) - target.position)
    assert error < CONVERGED
    assert np.all(q >= solver.lower) and np.all(q <= solver.upper)
    for j in frozen:
        assert abs(q[j] - q0[j]) <= FROZEN_DRIFT
        assert np.abs(np.array(qdots)[:, j]).max() <= FROZEN_DRIFT
    if frozen:  # the others did carry the task
        assert np.linalg.norm(q - q0) > 0.05


@pytest.mark.parametrize("kind", SOLVERS)
@pytest.mark.parametrize("model_name", ["anat7", "anat5"])
@pytest.mark.parametrize("frozen", [(), (2,)])
def test_joint_velocity_maps_to_the_reference_velocity(kind, model_name, frozen):
    """On the path (zero error) J q̇ = ẋ_ref: pinv to 1e-5 relative (damping floor),
    mink to 1e-3 (its posture and damping costs)."""
    model = _model(model_name)
    solver = SOLVERS[kind](model)
    q0 = BENT[model_name]
    velocity = np.array([0.03, -0.02, 0.01])
    p0 = solver.tool_position(q0)
    sample = PathSample(0.0, p0, velocity, np.zeros(3), None, 0, 0)
    step = solver.solve(q0, sample, DT, frozenset(frozen))
    jac = tool_jacobian(model, mujoco.MjData(model), q0)[:3]
    relative = np.linalg.norm(jac @ step.qdot - velocity) / np.linalg.norm(velocity)
    assert relative < (1e-5 if kind == "pinv" else 1e-3)
    assert step.position_error < 1e-15


@pytest.mark.parametrize("kind", SOLVERS)
def test_joint_limits_hold_and_the_other_joints_take_over(kind):
    model = copy.deepcopy(_model("anat7"))
    model.jnt_range[3] = [-0.82, 0.5]  # q4 may bend 0.02 rad more than at the start
    solver = SOLVERS[kind](model)
    q0 = BENT["anat7"]
    # bending towards the base would take q4 past -0.82 in the unconstrained solution
    target = _rest(solver.tool_position(q0) + np.array([-0.06, 0.03, 0.0]))
    unconstrained = PinvSolver(_model("anat7"))
    q = q0.copy()
    for _ in range(150):
        q = unconstrained.solve(q, target, DT).q
    assert q[3] < -0.82  # the test is meaningful: the limit would be crossed
    q = q0.copy()
    lowest = q[3]
    for _ in range(150):
        q = solver.solve(q, target, DT).q
        lowest = min(lowest, q[3])
    assert lowest >= -0.82 - 1e-9
    assert np.linalg.norm(solver.tool_position(q) - target.position) < CONVERGED


@pytest.mark.parametrize("kind", SOLVERS)
def test_velocity_limit(kind):
    solver = _solver(kind, "anat7", velocity_limit=0.2)
    q0 = BENT["anat7"]
    target = _rest(solver.tool_position(q0) + np.array([0.0, 0.05, 0.0]))
    q = q0.copy()
    for _ in range(300):
        step = solver.solve(q, target, DT)
        assert np.abs(step.qdot).max() <= 0.2 + 1e-6
        q = step.q
    assert step.position_error < CONVERGED


@pytest.mark.parametrize("kind", SOLVERS)
def test_orientation_hold(kind):
    model = _model("anat7")
    solver = SOLVERS[kind](model)
    q0 = BENT["anat7"]
    data = mujoco.MjData(model)
    data.qpos[:] = q0
    mujoco.mj_kinematics(model, data)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, data.site_xmat[model.site("tool").id])
    target = _rest(solver.tool_position(q0) + np.array([0.02, 0.02, 0.01]), orientation=quat)
    q = q0.copy()
    for _ in range(150):
        step = solver.solve(q, target, DT)
        q = step.q
    assert step.position_error < CONVERGED
    assert step.orientation_error < 1e-6


def _kinematic_run(solver: IkSolver, path: ToolPath, q0: np.ndarray, frozen=frozenset()):
    """Integrate the IK's q (q_{k+1} = step.q); the reference at t_k goes in."""
    steps = round(path.duration / DT) + 20
    t = DT * np.arange(steps + 1)
    qs = np.empty((steps + 1, len(q0)))
    qs[0] = q = q0.copy()
    for k in range(steps):
        q = solver.solve(q, path.sample(t[k]), DT, frozen).q
        qs[k + 1] = q
    tool = np.array([solver.tool_position(qk) for qk in qs])
    return t, qs, tool, path.positions(t)


@pytest.mark.parametrize("kind", SOLVERS)
@pytest.mark.parametrize("model_name", ["anat7", "anat5"])
@pytest.mark.parametrize("frozen", [(), (2,)])
def test_tracks_a_small_triangle_in_kinematic_simulation(kind, model_name, frozen):
    """A 4 cm triangle at 5 cm/s (peak 9.4 cm/s), 3 cycles at 100 Hz: below 20 µm
    (measured 2.4-4.0 µm RMSE, 5.8-6.4 µm max, 10.6 µm with q3 frozen on anat7;
    without the ½ p̈ dt feed-forward the lag p̈ dt / (2 K_p) alone is 37 µm)."""
    solver = _solver(kind, model_name)
    q0 = BENT[model_name]
    p0 = solver.tool_position(q0)
    path = ToolPath(p0 + np.array([[0, 0, 0], [0.04, 0, 0], [0, 0.04, 0.02]]), 0.05, cycles=3)
    t, qs, tool, ref = _kinematic_run(solver, path, q0, frozenset(frozen))
    assert tool_rmse(tool, ref) < 5e-6
    assert tool_max_error(tool, ref) < 2e-5
    assert completed(t, tool, path, tolerance=1e-4)
    stats = iso9283(path.waypoints, attained_positions(t, tool, path))
    assert stats.ap.max() < 1e-5 and stats.rp.max() < 1e-5
    for j in frozen:
        assert np.abs(qs[:, j] - q0[j]).max() <= FROZEN_DRIFT


def _obstacle_model() -> mujoco.MjModel:
    # beside link3 at mid-path, on the outside of the bend, 0.135 m from the tool's line
    spec = build_spec()
    add_to_spec(spec, [Sphere([0.22, 0.11, 0.9], 0.02)])
    return spec.compile()


@pytest.mark.parametrize("kind", SOLVERS)
def test_an_obstacle_beside_the_path_keeps_a_positive_clearance(kind):
    model = _obstacle_model()
    q0 = BENT["anat7"]
    blind = SOLVERS[kind](model, obstacles=[])  # the same solver, obstacle not passed
    p0 = blind.tool_position(q0)
    path = ToolPath([p0, p0 + np.array([0.0, 0.08, 0.0])], speed=0.04, closed=False)
    _, qs, tool, ref = _kinematic_run(blind, path, q0)
    assert min_obstacle_distance(model, qs) < -0.02  # link3 would pass through it
    aware = SOLVERS[kind](model)
    _, qs, tool, ref = _kinematic_run(aware, path, q0)
    clearance = min_obstacle_distance(model, qs)
    assert clearance > 0.005  # measured: pinv 6.7 mm, mink 9.8 mm (its minimum 10 mm)
    assert tool_max_error(tool, ref) < 5e-5  # avoided in the null space: task intact


def test_qddot_is_the_finite_difference_of_qdot_and_reset_forgets():
    solver = _solver("pinv", "anat7")
    q0 = BENT["anat7"]
    path = ToolPath(solver.tool_position(q0) + np.array([[0, 0, 0], [0.04, 0, 0]]), 0.05)
    first = solver.solve(q0, path.sample(0.2), DT)
    assert np.all(first.qddot == 0.0)
    second = solver.solve(first.q, path.sample(0.21), DT)
    np.testing.assert_allclose(second.qddot, (second.qdot - first.qdot) / DT)
    solver.reset()
    assert np.all(solver.solve(second.q, path.sample(0.22), DT).qddot == 0.0)


@pytest.mark.parametrize("kind", SOLVERS)
def test_solver_owns_a_copy_of_the_nominal_model(kind):
    model = copy.deepcopy(_model("anat7"))
    solver = SOLVERS[kind](model)
    assert solver.model is not model
    before = solver.tool_position(BENT["anat7"])
    model.body_pos[2, 0] += 0.1  # the caller's model changes: the solver's does not
    np.testing.assert_array_equal(solver.tool_position(BENT["anat7"]), before)


def test_bad_inputs_are_refused():
    solver = _solver("pinv", "anat7")
    sample = _rest(np.zeros(3))
    with pytest.raises(TaskDefinitionError, match="shape"):
        solver.solve(np.zeros(5), sample, DT)
    with pytest.raises(TaskDefinitionError, match="dt"):
        solver.solve(BENT["anat7"], sample, 0.0)
    with pytest.raises(TaskDefinitionError, match="frozen"):
        solver.solve(BENT["anat7"], sample, DT, frozenset({7}))
    with pytest.raises(TaskDefinitionError, match="site"):
        PinvSolver(_model("anat7"), site="nope")
    with pytest.raises(TaskDefinitionError, match="posture"):
        PinvSolver(_model("anat7"), posture=[0.0, 1.0])
    with pytest.raises(TaskDefinitionError, match="gain"):
        MinkSolver(_model("anat7"), gain=-1.0)
    with pytest.raises(TaskDefinitionError, match="velocity_limit"):
        PinvSolver(_model("anat7"), velocity_limit=[1.0, 2.0])
    with pytest.raises(TaskDefinitionError, match="velocity_limit"):
        PinvSolver(_model("anat7"), velocity_limit=0.0)
    with pytest.raises(TaskDefinitionError, match=r"ik\.solver"):
        make_solver("jacobian", _model("anat7"))
    assert isinstance(make_solver("mink", _model("anat5")), MinkSolver)
