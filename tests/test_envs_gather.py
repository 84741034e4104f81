"""polyrl/SwimmerGather-v0 and polyrl/AntGather-v0: the sensor, the catches, the placement
of the objects, seeding, a random rollout counted by hand, and refused kwargs."""

import copy
import math

import gymnasium
import mujoco
import numpy as np
import pytest
from gymnasium.envs.mujoco.swimmer_v5 import SwimmerEnv

from polyrl.envs import position_xy, task_info
from polyrl.envs.gather import AntGatherEnv, SwimmerGatherEnv, grid_spots
from polyrl.envs.kwargs import check_env_kwargs

SWIMMER, ANT = "polyrl/SwimmerGather-v0", "polyrl/AntGather-v0"
# rllab's grid with its defaults: x, y in {-6, -4, ..., 4}, (0, 0) too near the start.
DEFAULT_SPOTS = {(x, y) for x in range(-6, 5, 2) for y in range(-6, 5, 2)} - {(0, 0)}


def _place_swimmer(env: SwimmerGatherEnv, xy, heading: float) -> None:
    qpos = env.init_qpos.copy()
    qpos[0:2], qpos[2] = xy, heading
    env.set_state(qpos, np.zeros(env.model.nv))


def _at(xy, heading: float, relative_angle: float, dist: float) -> list[float]:
    """The point ``dist`` from ``xy`` at ``relative_angle`` from ``heading``."""
    a = heading + relative_angle
    return [xy[0] + dist * math.cos(a), xy[1] + dist * math.sin(a)]


def _bin_centre(k: int, n_bins: int = 10, span: float = math.pi) -> float:
    return -span / 2 + (k + 0.5) * span / n_bins


def test_sensor_bins_and_intensities_match_the_geometry_by_hand():
    env = SwimmerGatherEnv()
    env.reset(seed=0)
    xy, heading = (1.0, 2.0), math.pi / 2  # facing +y
    _place_swimmer(env, xy, heading)
    np.testing.assert_allclose(env.torso_xy(), xy)
    apples = [
        _at(xy, heading, _bin_centre(7), 3.0),  # bin 7, 1 - 3/6 = 0.5
        _at(xy, heading, _bin_centre(7) + 0.05, 1.5),  # bin 7 too, nearer: 0.75 wins
        _at(xy, heading, _bin_centre(0), 4.5),  # bin 0: 0.25
        _at(xy, heading, math.pi, 2.0),  # straight behind: unseen
        _at(xy, heading, 0.1, 6.5),  # ahead, beyond the 6 m range: unseen
    ]
    bombs = [
        _at(xy, heading, _bin_centre(2), 2.4),  # bin 2: 0.6
        _at(xy, heading, math.pi / 2 + 0.05, 1.0),  # just outside the span: unseen
        _at(xy, heading, _bin_centre(9), 5.7),  # bin 9: 0.05
    ]
    env.set_objects(apples, bombs)
    apple_readings, bomb_readings = env.sensor_readings()
    want_apples = np.zeros(10)
    want_apples[7], want_apples[0] = 0.75, 0.25
    want_bombs = np.zeros(10)
    want_bombs[2], want_bombs[9] = 0.6, 0.05
    np.testing.assert_allclose(apple_readings, want_apples, atol=1e-12)
    np.testing.assert_allclose(bomb_readings, want_bombs, atol=1e-12)
    # Turned by a quarter turn to face -x, the same objects fall elsewhere: apple 0, which
    # was in bin 7 at 45° left of +y, now lies at 45° right of -x, in bin 2.
    _place_swimmer(env, xy, math.pi)
    turned, _ = env.sensor_readings()
    assert turned[7] == 0.0 and turned[2] == pytest.approx(0.75)


def test_sensor_reads_other_bin_counts_and_spans():
    env = SwimmerGatherEnv(n_bins=4, sensor_span=2 * math.pi, sensor_range=10.0)
    env.reset(seed=0)
    _place_swimmer(env, (0.0, 0.0), 0.0)
    # With the full circle, bins are quarter turns from -π and behind is seen: just
    # above and just below the -x axis lie in the last and the first bin.
    env.set_objects([[-4.0, 0.1], [-4.0, -0.1], [-9.0, 0.5]], [[1.0, -1.0]])
    apples, bombs = env.sensor_readings()
    near = 1 - math.hypot(4.0, 0.1) / 10  # (-9, 0.5) shares bin 3 but is farther
    np.testing.assert_allclose(apples, [near, 0.0, 0.0, near], atol=1e-12)
    np.testing.assert_allclose(bombs, [0.0, 1 - math.sqrt(2) / 10, 0.0, 0.0], atol=1e-12)


def test_observation_is_the_robot_then_apple_then_bomb_readings():
    env = SwimmerGatherEnv()
    obs, _ = env.reset(seed=1)
    assert obs.shape == (8 + 20,) and env.observation_space.contains(obs)
    env.set_objects([[1.0, 0.5]], [[2.0, -0.5]])
    obs, *_ = env.step(np.zeros(2, dtype=np.float32))
    apples, bombs = env.sensor_readings()
    np.testing.assert_array_equal(obs[:8], SwimmerEnv._get_obs(env))
    np.testing.assert_array_equal(obs[8:18], apples)
    np.testing.assert_array_equal(obs[18:], bombs)
    assert apples.max() > 0 and bombs.max() > 0


def test_swimmer_and_ant_headings_are_the_torso_x_axis_in_the_ground_plane():
    for env, qpos in (
        (SwimmerGatherEnv(), None),
        (AntGatherEnv(), np.array([0.3, -0.2, 0.6, 0.9, 0.1, -0.2, 0.37])),  # tilted, yawed
    ):
        env.reset(seed=2)
        if qpos is None:
            _place_swimmer(env, (0.5, 0.5), 2.4)
        else:
            full = env.init_qpos.copy()
            full[:7] = qpos
            env.set_state(full, np.zeros(env.model.nv))
        data = mujoco.MjData(env.model)
        data.qpos[:] = env.data.qpos
        mujoco.mj_kinematics(env.model, data)
        axis = data.xmat[env.model.body("torso").id].reshape(3, 3)[:, 0]  # torso x in world
        assert env.heading() == pytest.approx(math.atan2(axis[1], axis[0]), abs=1e-12)
        np.testing.assert_allclose(env.torso_xy(), data.xpos[env.model.body("torso").id][:2])


def test_an_apple_within_catch_range_pays_1_once_and_a_bomb_costs_1():
    env = SwimmerGatherEnv()
    env.reset(seed=3)
    x, y = env.torso_xy()
    far = [x + 1.5, y]  # outside the 1 m catch range: stays
    env.set_objects([[x + 0.5, y], far], [[x - 3.0, y]])
    still = np.zeros(2, dtype=np.float32)
    _, reward, _, _, info = env.step(still)
    assert reward == 1.0 and info["apples_caught"] == 1 and info["bombs_caught"] == 0
    np.testing.assert_array_equal(env.apples, [far])
    assert info["apples_left"] == 1 and info["bombs_left"] == 1
    _, reward, *_ = env.step(still)
    assert reward == 0.0  # the apple is gone: not caught twice
    x, y = env.torso_xy()
    env.set_objects(env.apples, [[x, y - 0.9]])
    _, reward, _, _, info = env.step(still)
    assert reward == -1.0 and info["bombs_caught"] == 1 and len(env.bombs) == 0
    assert info["inner_reward"] != 0.0  # the swimmer's own reward is left out


@pytest.mark.parametrize(
    ("kwargs", "apples", "bombs"),
    [({}, 8, 8), ({"n_apples": 3, "n_bombs": 0}, 3, 0),
     ({"n_apples": 20, "n_bombs": 15}, 20, 15)],
)  # fmt: skip
def test_objects_are_placed_on_the_grid_apart_and_away_from_the_start(kwargs, apples, bombs):
    env = SwimmerGatherEnv(**kwargs)
    seen: set[tuple[int, int]] = set()
    for seed in range(30):
        env.reset(seed=seed)
        assert env.apples.shape == (apples, 2) and env.bombs.shape == (bombs, 2)
        spots = [(int(x), int(y)) for x, y in np.concatenate([env.apples, env.bombs])]
        assert np.array_equal(np.concatenate([env.apples, env.bombs]), spots)  # integers
        assert len(set(spots)) == len(spots)  # no two objects at one spot
        assert set(spots) <= DEFAULT_SPOTS  # even, in [-6, 4], 2 m or more from (0, 0)
        assert all(x * x + y * y >= 4 for x, y in spots)
        seen |= set(spots)
    if apples + bombs >= 16:  # 30 resets reach every spot (a miss has odds below 1e-6)
        assert seen == DEFAULT_SPOTS


def test_grid_spots_follow_activity_range_and_spacing():
    assert {tuple(map(int, s)) for s in grid_spots(6.0, 2.0)} == DEFAULT_SPOTS
    wide = {tuple(map(int, s)) for s in grid_spots(10.0, 5.0)}
    assert min(x for x, _ in wide) == -10 and max(x for x, _ in wide) == 8
    assert (4, 2) not in wide and (4, 4) in wide  # 4.47 < 5 <= 5.66
    env = SwimmerGatherEnv(activity_range=10.0, robot_object_spacing=5.0, n_apples=30)
    env.reset(seed=0)
    assert {tuple(map(int, s)) for s in env.apples} <= wide


def _rollout(env_id: str, seed: int, steps: int = 40):
    env = gymnasium.make(env_id)
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    objects = (env.unwrapped.apples, env.unwrapped.bombs)
    trajectory = [obs]
    rewards = []
    for _ in range(steps):
        obs, reward, *_ = env.step(env.action_space.sample())
        trajectory.append(obs)
        rewards.append(reward)
    env.close()
    return objects, np.array(trajectory), rewards


@pytest.mark.parametrize("env_id", [SWIMMER, ANT])
def test_a_seed_fixes_the_objects_and_the_trajectory(env_id):
    (apples_a, bombs_a), traj_a, rew_a = _rollout(env_id, 7)
    (apples_b, bombs_b), traj_b, rew_b = _rollout(env_id, 7)
    (apples_c, bombs_c), _, _ = _rollout(env_id, 8, steps=0)
    np.testing.assert_array_equal(apples_a, apples_b)
    np.testing.assert_array_equal(bombs_a, bombs_b)
    np.testing.assert_array_equal(traj_a, traj_b)
    assert rew_a == rew_b
    assert not np.array_equal(
        np.concatenate([apples_a, bombs_a]), np.concatenate([apples_c, bombs_c])
    )


def _hand_count(objects, positions, catch_range: float) -> tuple[int, int]:
    """Apples and bombs caught along one episode's torso positions, recounted from
    scratch: each object counts once, on the first step it is within catch_range."""
    apples, bombs = ([tuple(p) for p in kind] for kind in objects)
    caught = [0, 0]
    for x, y in positions:
        for k, left in enumerate((apples, bombs)):
            for p in list(left):
                if (p[0] - x) ** 2 + (p[1] - y) ** 2 < catch_range**2:
                    left.remove(p)
                    caught[k] += 1
    return caught[0], caught[1]


@pytest.mark.parametrize(("env_id", "seed"), [(SWIMMER, 5), (ANT, 0)])
def test_a_random_rollout_catches_what_a_hand_count_of_its_positions_says(env_id, seed):
    """1000 random steps, over as many episodes as they take: the rewards' positive and
    negative parts are the apples and bombs that the logged torso positions and the
    objects at each reset say were caught."""
    env = gymnasium.make(env_id)
    env.action_space.seed(seed)
    env.reset(seed=seed)
    episodes = []  # (objects at reset, torso positions, rewards)
    episode = ((env.unwrapped.apples, env.unwrapped.bombs), [], [])
    for step in range(1000):
        _, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        episode[1].append(position_xy(env))
        episode[2].append(reward)
        if terminated or truncated or step == 999:
            episodes.append(episode)
            env.reset()
            episode = ((env.unwrapped.apples, env.unwrapped.bombs), [], [])
    env.close()
    assert len(episodes) >= 2  # at least one episode boundary, the 500-step truncation
    total = [0, 0]
    for objects, positions, rewards in episodes:
        assert set(rewards) <= {-1.0, 0.0, 1.0}  # objects are 2 m apart: one per step
        apples, bombs = _hand_count(objects, positions, catch_range=1.0)
        assert sum(r for r in rewards if r > 0) == apples
        assert -sum(r for r in rewards if r < 0) == bombs
        total[0] += apples
        total[1] += bombs
    assert total[0] > 0 and (env_id == SWIMMER or total[1] > 0)  # the counts are not 0 = 0


def test_gather_tasks_are_listed_with_their_rule_episode_end_and_position():
    swimmer, ant = task_info(SWIMMER), task_info(ANT)
    assert (swimmer.observation_dim, swimmer.action_dim) == (28, 2)
    assert (ant.observation_dim, ant.action_dim) == (125, 8)
    assert swimmer.max_episode_steps == ant.max_episode_steps == 500
    for info in (swimmer, ant):
        assert info.reward == "sparse" and info.position == "torso (x, y), m"
        assert "+1 for an apple, -1 for a bomb caught within 1 m" in info.reward_rule
        assert "the object is then gone" in info.reward_rule
    assert not swimmer.has_invalid_states and swimmer.invalid_state.startswith("never")
    assert ant.has_invalid_states and "torso height outside [0.2, 1.0] m" in ant.invalid_state


def test_the_gather_kwargs_reach_the_task_and_survive_a_copy():
    env = gymnasium.make(SWIMMER, n_apples=2, n_bombs=1, n_bins=5, catch_range=0.5)
    assert env.observation_space.shape == (8 + 10,)
    clone = copy.deepcopy(env.unwrapped)
    assert (clone.n_apples, clone.n_bombs, clone.n_bins, clone.catch_range) == (2, 1, 5, 0.5)
    obs, _ = clone.reset(seed=0)
    assert obs.shape == (18,) and clone.apples.shape == (2, 2)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"n_apples": -1}, r"n_apples must be an integer >= 0, got -1"),
        ({"n_bombs": 2.5}, r"n_bombs must be an integer >= 0, got 2\.5"),
        ({"activity_range": 0.0}, r"activity_range must be > 0, got 0\.0"),
        ({"activity_range": math.nan}, r"activity_range must be finite, got nan"),
        ({"robot_object_spacing": -1.0}, r"robot_object_spacing must be >= 0, got -1\.0"),
        ({"catch_range": "1"}, r"catch_range must be a number, got '1'"),
        ({"n_bins": 0}, r"n_bins must be an integer >= 1, got 0"),
        ({"sensor_range": -6.0}, r"sensor_range must be > 0, got -6\.0"),
        ({"sensor_span": 7.0}, r"sensor_span must be in \(0\.0, 6\.28\d*\], got 7\.0"),
        (
            {"n_apples": 30, "n_bombs": 8},
            r"n_apples \+ n_bombs = 38 objects do not fit: activity_range=6\.0 with "
            r"robot_object_spacing=2\.0 leaves 35 free spots",
        ),
    ],
)
def test_bad_kwargs_are_refused_naming_the_value_and_the_range(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gymnasium.make(SWIMMER, **kwargs)


def test_a_misspelt_kwarg_is_refused_with_the_nearest_name():
    with pytest.raises(ValueError, match=r"unknown env kwarg 'n_apple'; did you mean 'n_apples'"):
        check_env_kwargs(ANT, {"n_apple": 4})
