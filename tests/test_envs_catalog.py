"""Every known task: env_checker, seeding, what task_info reports, and position_xy."""

import gymnasium
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from polyrl.envs import known_env_ids, position_xy, task_info
from polyrl.envs.catalog import ROBOTICS_MAZES
from polyrl.envs.making import make_env

ALL_IDS = known_env_ids()
DENSE_IDS = [
    "Swimmer-v5", "Reacher-v5", "Hopper-v5", "HalfCheetah-v5", "Walker2d-v5", "Humanoid-v5",
    "Ant-v5",
]  # fmt: skip


def test_known_ids_are_the_v5_tasks_the_sparse_variants_and_the_maze():
    assert ALL_IDS[: len(DENSE_IDS)] == DENSE_IDS
    assert "polyrl/Maze2D-v0" in ALL_IDS
    assert sum(i.startswith("polyrl/Sparse") for i in ALL_IDS) == 5


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_env_checker_passes(env_id):
    env = gymnasium.make(env_id)
    # The checker renders every mode a task declares; MuJoCo's "human" mode opens a window,
    # which a headless machine cannot, so the MuJoCo tasks are checked without rendering.
    # The maze declares only "rgb_array" and is checked with it.
    check_env(
        env.unwrapped, skip_render_check=env_id not in ("polyrl/Maze2D-v0", "polyrl/Room2D-v0")
    )
    env.close()


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_same_seed_gives_the_same_trajectory(env_id):
    def rollout(seed):
        env = make_env(env_id)  # as polyrl makes it: a Dict observation laid flat
        env.action_space.seed(seed)
        obs, _ = env.reset(seed=seed)
        steps = [(obs, 0.0)]
        for _ in range(30):
            obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
            steps.append((obs, reward))
            if terminated or truncated:
                break
        env.close()
        return steps

    a, b, c = rollout(3), rollout(3), rollout(4)
    assert len(a) == len(b)
    for (oa, ra), (ob, rb) in zip(a, b, strict=True):
        np.testing.assert_array_equal(oa, ob)
        assert ra == rb
    assert not np.array_equal(a[0][0], c[0][0])  # the seed does reach the reset


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_task_info_reads_dimensions_and_bounds_from_the_spaces(env_id):
    info = task_info(env_id)
    env = make_env(env_id)
    assert info.observation_dim == env.observation_space.shape[0]
    assert info.action_dim == env.action_space.shape[0]
    np.testing.assert_array_equal(info.action_low, env.action_space.low)
    np.testing.assert_array_equal(info.action_high, env.action_space.high)
    assert info.max_episode_steps == env.spec.max_episode_steps
    sparse = env_id.startswith("polyrl/") or env_id in ROBOTICS_MAZES
    assert info.reward == ("sparse" if sparse else "dense")
    env.close()


def test_humanoid_action_box_is_reported_as_read_not_as_unit_box():
    info = task_info("Humanoid-v5")
    assert info.action_dim == 17
    np.testing.assert_allclose(info.action_high, 0.4, rtol=1e-6)
    np.testing.assert_allclose(info.action_low, -0.4, rtol=1e-6)


def test_unknown_env_id_is_refused_with_the_closest_known_ids():
    with pytest.raises(ValueError, match=r"unknown env id 'Hoper-v5'.*'Hopper-v5'"):
        task_info("Hoper-v5")


@pytest.mark.parametrize(
    ("env_id", "falls"),
    [("Hopper-v5", True), ("Walker2d-v5", True), ("Swimmer-v5", False), ("HalfCheetah-v5", False)],
)
def test_invalid_state_flag_matches_what_random_rollouts_do(env_id, falls):
    """Random actions topple Hopper and Walker2d within a few hundred steps; Swimmer and
    HalfCheetah never terminate."""
    assert task_info(env_id).has_invalid_states is falls
    env = gymnasium.make(env_id, max_episode_steps=400)
    env.action_space.seed(0)
    env.reset(seed=0)
    terminated = truncated = False
    while not (terminated or truncated):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
    assert terminated is falls
    env.close()


def _world_position(base, body: str) -> np.ndarray:
    """The body's position from MuJoCo's own forward kinematics on a scratch copy."""
    data = mujoco.MjData(base.model)
    data.qpos[:] = base.data.qpos
    mujoco.mj_kinematics(base.model, data)
    return data.xpos[base.model.body(body).id].copy()


@pytest.mark.parametrize(
    ("env_id", "body", "axes"),
    [
        ("Swimmer-v5", "torso", (0, 1)),
        ("Ant-v5", "torso", (0, 1)),
        ("Humanoid-v5", "torso", (0, 1)),
        ("Hopper-v5", "torso", (0, 2)),
        ("Walker2d-v5", "torso", (0, 2)),
        ("HalfCheetah-v5", "torso", (0, 2)),
        ("polyrl/SparseHalfCheetah-v0", "torso", (0, 2)),
        ("Reacher-v5", "fingertip", (0, 1)),
    ],
)
def test_position_xy_matches_mujoco_forward_kinematics(env_id, body, axes):
    env = gymnasium.make(env_id)
    env.action_space.seed(1)
    env.reset(seed=1)
    for _ in range(20):
        env.step(env.action_space.sample())
    expected = _world_position(env.unwrapped, body)[list(axes)]
    got = position_xy(env)
    assert got.shape == (2,) and got.dtype == np.float64
    np.testing.assert_allclose(got, expected, atol=1e-12)
    env.close()


def test_position_xy_of_the_maze_is_the_observation():
    env = gymnasium.make("polyrl/Maze2D-v0")
    obs, _ = env.reset(seed=0)
    obs, *_ = env.step(np.array([0.0, 1.0], dtype=np.float32))
    np.testing.assert_array_equal(position_xy(env), obs)


def test_position_xy_refuses_an_env_it_does_not_know():
    env = gymnasium.make("Pendulum-v1")
    with pytest.raises(ValueError, match="position_xy does not know PendulumEnv"):
        position_xy(env)


def test_the_robotics_mazes_are_listed_and_observed_flat_in_a_fixed_order():
    """With the robotics extra (installed by dev), gymnasium-robotics' PointMazes are
    known tasks; polyrl observes their Dict laid flat in the Dict space's key order
    (achieved_goal, desired_goal, observation), step for step the env's own Dict, and
    position_xy is the point's (x, y), the achieved goal."""
    from polyrl.envs.flat_observation import observation_layout

    assert set(ROBOTICS_MAZES) <= set(ALL_IDS)
    env_id = "gymnasium_robotics:PointMaze_UMaze-v3"
    flat, raw = make_env(env_id), gymnasium.make(env_id)
    assert observation_layout(flat) == (
        ("achieved_goal", 2), ("desired_goal", 2), ("observation", 4)
    )  # fmt: skip
    got, _ = flat.reset(seed=0)
    want, _ = raw.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(10):
        parts = [want["achieved_goal"], want["desired_goal"], want["observation"]]
        np.testing.assert_array_equal(got, np.concatenate(parts))
        np.testing.assert_array_equal(position_xy(flat), want["achieved_goal"])
        action = rng.uniform(-1, 1, 2).astype(np.float32)
        got, *_ = flat.step(action)
        want, *_ = raw.step(action)
    flat.close()
    raw.close()
