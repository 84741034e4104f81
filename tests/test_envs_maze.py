"""polyrl/Maze2D-v0: solid walls, sparse goal reward, layouts, rendering."""

import math

import gymnasium
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from polyrl.envs.maze import Maze2DEnv
from polyrl.envs.maze_drawing import PATH_COLOR, POINT_COLOR, WALL_COLOR
from polyrl.envs.maze_layout import DEFAULT_LAYOUT, parse_layout

CORRIDOR = """
#####
#S.G#
#####
"""


def _free_cells(env: Maze2DEnv) -> list[tuple[int, int]]:
    walls = env.layout.walls
    return [(int(i), int(j)) for i, j in zip(*np.nonzero(~walls), strict=True)]


def _is_free(env: Maze2DEnv, x: float, y: float) -> bool:
    w, h = env.layout.width, env.layout.height
    return 0 <= x < w and 0 <= y < h and not env.layout.walls[int(x), int(y)]


def _assert_step_stays_in_free_space(env: Maze2DEnv, before: np.ndarray, after: np.ndarray):
    assert _is_free(env, *after), f"{before} -> {after} ends outside the free space"
    assert np.all(np.abs(after - before) <= env.dt + 1e-12)
    # The straight segment is the path the point took: sample it densely.
    for s in np.linspace(0.0, 1.0, 65)[1:-1]:
        p = before + s * (after - before)
        assert _is_free(env, *p), f"{before} -> {after} passes through a wall at {p}"


layouts = st.integers(min_value=2, max_value=6).flatmap(
    lambda w: st.lists(
        st.text(alphabet="#..", min_size=w, max_size=w), min_size=1, max_size=5
    ).flatmap(
        lambda rows: st.tuples(
            st.just(rows),
            st.integers(0, len(rows) * w - 1),
            st.integers(0, len(rows) * w - 1),
        )
    )
)


def _place(rows: list[str], start: int, goal: int) -> list[str] | None:
    w = len(rows[0])
    if start == goal:
        return None
    grid = [list(r) for r in rows]
    grid[start // w][start % w] = "S"
    grid[goal // w][goal % w] = "G"
    return ["".join(r) for r in grid]


actions = st.lists(
    st.tuples(st.floats(-3.0, 3.0, allow_nan=False), st.floats(-3.0, 3.0, allow_nan=False)),
    min_size=1,
    max_size=40,
)


@settings(max_examples=150, deadline=None)
@given(
    cell=st.integers(0, 10_000),
    offset=st.tuples(st.floats(0.0, 1.0, exclude_max=True), st.floats(0.0, 1.0, exclude_max=True)),
    steps=actions,
    dt=st.sampled_from([0.1, 0.5, 0.99]),
)
def test_default_maze_point_never_enters_crosses_or_leaves_a_wall(cell, offset, steps, dt):
    env = Maze2DEnv(dt=dt)
    free = _free_cells(env)
    i, j = free[cell % len(free)]
    x, y = i + offset[0], j + offset[1]
    assume(_is_free(env, x, y))  # i + 0.9999999999999999 rounds up to the next cell
    env.set_position((x, y))
    for a in steps:
        before = env.position
        obs, *_ = env.step(np.array(a))
        _assert_step_stays_in_free_space(env, before, obs)
        assert env.observation_space.contains(obs)


@settings(max_examples=150, deadline=None)
@given(spec=layouts, steps=actions)
def test_any_layout_point_never_enters_crosses_or_leaves_a_wall(spec, steps):
    rows, start, goal = spec
    placed = _place(rows, start, goal)
    assume(placed is not None)
    try:
        env = Maze2DEnv(layout=placed, dt=0.7)
    except ValueError:
        assume(False)  # goal walled off from the start: refused, tested elsewhere
    env.reset(seed=0)
    for a in steps:
        before = env.position
        obs, _, terminated, *_ = env.step(np.array(a))
        _assert_step_stays_in_free_space(env, before, obs)
        if terminated:
            break


def test_a_step_into_a_wall_stops_at_the_wall_face():
    env = Maze2DEnv(layout=CORRIDOR, dt=0.5)
    # Cell x in [1, 4) is the corridor, walls at x < 1 and x >= 4, y outside [1, 2).
    env.set_position((1.2, 1.5))
    obs, *_ = env.step(np.array([-1.0, 0.0]))
    assert obs[0] == 1.0 and obs[1] == 1.5
    env.set_position((3.8, 1.5))
    env.step(np.array([0.0, 0.0]))
    obs, *_ = env.step(np.array([1.0, 0.0]))
    assert obs[0] == math.nextafter(4.0, 0.0)  # the last point before the wall line
    env.set_position((2.5, 1.9))
    obs, *_ = env.step(np.array([0.0, 1.0]))
    assert obs[1] == math.nextafter(2.0, 0.0) and obs[0] == 2.5


def test_the_point_slides_along_a_wall_it_pushes_against():
    env = Maze2DEnv(layout=CORRIDOR, dt=0.5)
    env.set_position((1.5, 1.9))
    obs, *_ = env.step(np.array([0.6, 1.0]))
    assert obs[1] == math.nextafter(2.0, 0.0)
    assert obs[0] == pytest.approx(1.5 + 0.6 * 0.5)


def test_free_motion_is_velocity_times_dt_with_the_action_clipped_to_the_box():
    env = Maze2DEnv(layout=CORRIDOR, dt=0.2)
    env.set_position((1.5, 1.5))
    obs, *_ = env.step(np.array([0.5, -0.25]))
    np.testing.assert_allclose(obs, [1.6, 1.45])
    obs, *_ = env.step(np.array([7.0, 0.0]))  # clipped to 1
    np.testing.assert_allclose(obs, [1.8, 1.45])


# Text row 0 is the top: the free cells (1, 1) and (2, 0) touch only at the corner (2, 1),
# where the walls (2, 1) and (1, 0) meet.
CORNER = """
S...
..#.
.#.G
"""


@pytest.mark.parametrize("start", [(1.95, 1.05), (1.95, 1.04), (1.96, 1.05)])
def test_the_point_cannot_squeeze_between_walls_that_touch_at_a_corner(start):
    env = Maze2DEnv(layout=CORNER, dt=0.5)
    env.set_position(start)
    obs, *_ = env.step(np.array([1.0, -1.0]))  # aimed through the corner into (2, 0)
    assert (int(obs[0]), int(obs[1])) == (1, 1)
    np.testing.assert_allclose(obs, [2.0, 1.0], atol=1e-12)  # stopped in the corner


def test_a_goal_behind_walls_touching_at_a_corner_is_unreachable():
    with pytest.raises(ValueError, match="no free path"):
        Maze2DEnv(layout=["#G", "S#"])


def test_reaching_the_goal_pays_one_and_ends_the_episode():
    env = gymnasium.make("polyrl/Maze2D-v0", layout=CORRIDOR, dt=0.5)
    env.reset(seed=0)
    rewards, terminated = [], False
    while not terminated:
        _, reward, terminated, truncated, _ = env.step(np.array([1.0, 0.0], dtype=np.float32))
        rewards.append(reward)
        assert not truncated
    assert rewards[-1] == 1.0 and set(rewards[:-1]) <= {0.0}
    assert int(env.unwrapped.position[0]) == env.unwrapped.layout.goal[0]


def test_episodes_are_truncated_at_the_registered_length():
    env = gymnasium.make("polyrl/Maze2D-v0")
    env.reset(seed=0)
    still = np.zeros(2, dtype=np.float32)
    for t in range(1, 1001):
        _, reward, terminated, truncated, _ = env.step(still)
        assert reward == 0.0 and not terminated
        assert truncated == (t == 1000)


def test_default_layout_starts_and_ends_in_far_corners_and_has_a_dead_end():
    layout = parse_layout(DEFAULT_LAYOUT)
    free = ~layout.walls
    cells = list(zip(*np.nonzero(free), strict=True))
    w, h = layout.width, layout.height
    assert layout.start == min(cells, key=lambda c: c[0] + c[1])
    assert layout.goal == max(cells, key=lambda c: c[0] + c[1])
    assert layout.start[0] < w / 2 and layout.start[1] < h / 2
    assert layout.goal[0] > w / 2 and layout.goal[1] > h / 2

    def neighbours(i, j):
        return sum(
            0 <= a < w and 0 <= b < h and free[a, b]
            for a, b in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1))
        )

    dead_ends = [c for c in cells if neighbours(*c) == 1 and c not in (layout.start, layout.goal)]
    assert len(dead_ends) >= 1


def test_reset_starts_near_the_start_cell_centre_and_follows_the_seed():
    env = gymnasium.make("polyrl/Maze2D-v0", start_spread=0.2)
    a, _ = env.reset(seed=5)
    b, _ = env.reset(seed=5)
    c, _ = env.reset(seed=6)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    centre = np.array(env.unwrapped.layout.start) + 0.5
    assert np.all(np.abs(a - centre) <= 0.2)


@pytest.mark.parametrize(
    ("layout", "message"),
    [
        (
            "#S.X#\n#..G#",
            r"unknown layout character 'X' at row 0, column 3; allowed characters: '#'",
        ),
        ("#S..#\n#.G#", r"same length, got lengths 5, 4"),
        ("#...#\n#..G#", r"exactly one start 'S', got 0 in \['#...#', '#..G#'\]; allowed"),
        ("#S..#\n#...#", r"exactly one goal 'G', got 0"),
        ("#SS.#\n#..G#", r"exactly one start 'S', got 2"),
        ("S#G", r"no free path from the start 'S' to the goal 'G'"),
        ("\n\n", r"layout is empty"),
        (42, r"layout must be a string or a list of strings, got int"),
    ],
)
def test_bad_layout_is_refused_naming_the_value_and_the_allowed_characters(layout, message):
    with pytest.raises(ValueError, match=message):
        gymnasium.make("polyrl/Maze2D-v0", layout=layout)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"dt": 0.0}, r"dt must be in \(0.0, 1.0\), got 0.0"),
        ({"dt": 1.0}, r"dt must be in \(0.0, 1.0\), got 1.0"),
        ({"dt": math.nan}, r"dt must be finite"),
        ({"start_spread": 0.5}, r"start_spread must be in \[0.0, 0.5\), got 0.5"),
        ({"start_spread": -0.1}, r"start_spread must be in"),
        (
            {"render_mode": "depth_array"},
            r"render_mode must be None or one of rgb_array, got 'depth_array'",
        ),
        ({"cell_pixels": 1}, r"cell_pixels must be an integer in \[2, 256\], got 1"),
    ],
)
def test_bad_numeric_kwargs_are_refused_naming_the_value_and_the_range(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gymnasium.make("polyrl/Maze2D-v0", **kwargs)


def test_non_finite_actions_and_positions_in_walls_are_refused():
    env = Maze2DEnv(layout=CORRIDOR)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be finite"):
        env.step(np.array([math.nan, 0.0]))
    with pytest.raises(ValueError, match=r"inside the wall cell \(0, 1\)"):
        env.set_position((0.5, 1.5))
    with pytest.raises(ValueError, match=r"must lie in \[0, 5\) × \[0, 3\)"):
        env.set_position((5.0, 1.5))


def test_rgb_render_draws_walls_and_the_point():
    env = gymnasium.make("polyrl/Maze2D-v0", render_mode="rgb_array", cell_pixels=10)
    env.reset(seed=0)
    image = env.render()
    layout = env.unwrapped.layout
    assert image.shape == (layout.height * 10, layout.width * 10, 3) and image.dtype == np.uint8
    assert tuple(image[0, 0]) == WALL_COLOR  # the top-left cell is wall
    x, y = env.unwrapped.position
    assert tuple(image[int((layout.height - y) * 10), int(x * 10)]) == POINT_COLOR


def test_render_trajectory_draws_the_path_through_the_given_points():
    env = Maze2DEnv(cell_pixels=10)
    env.reset(seed=0)
    points = [env.position]
    for _ in range(40):
        obs, *_ = env.step(np.array([0.0, 1.0]))
        points.append(obs)
    plain = env.render_trajectory(np.empty((0, 2)), show_point=False)
    assert not np.all(plain == PATH_COLOR, axis=-1).any()
    image = env.render_trajectory(np.array(points), show_point=False)
    path = np.all(image == PATH_COLOR, axis=-1)
    for x, y in points:
        assert path[min(int((env.layout.height - y) * 10), image.shape[0] - 1), int(x * 10)]
    # The path runs up the left column only: no path pixel right of it.
    assert not path[:, 2 * 10 :].any()
    with pytest.raises(ValueError, match=r"points must have shape \(N, 2\)"):
        env.render_trajectory(np.zeros((3, 3)))


def test_a_path_that_slides_along_walls_is_drawn_only_on_free_cells():
    """Points stopped at a wall face lie a rounding error from the wall; their pixels must
    still be pixels of their own cell."""
    env = Maze2DEnv(cell_pixels=12)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    points = [env.position]
    for t in range(1000):
        if t % 40 == 0:
            a = rng.uniform(-1, 1, size=2)
        obs, *_ = env.step(a)
        points.append(obs)
    image = env.render_trajectory(np.array(points), show_point=False)
    rows, cols = np.nonzero(np.all(image == PATH_COLOR, axis=-1))
    assert len(rows) > 100
    cells_i, cells_j = cols // 12, env.layout.height - 1 - rows // 12
    assert not env.layout.walls[cells_i, cells_j].any()


def test_render_without_a_render_mode_returns_none():
    env = Maze2DEnv()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="without a render_mode"):
        assert env.render() is None


def test_the_room_is_the_maze_in_an_open_room_with_short_episodes():
    """polyrl/Room2D-v0: 20 free cells, start and goal in opposite corners, 200-step
    episodes; heading up and right at full speed reaches the goal in 35 steps (from the
    start's centre (1.5, 1.5) at 0.1 cells a step, y enters the top row 4 at step 25 and
    x the goal column 5 at step 35)."""
    env = gymnasium.make("polyrl/Room2D-v0")
    room = env.unwrapped
    assert int((~room.layout.walls).sum()) == 20
    assert (room.layout.start, room.layout.goal) == ((1, 1), (5, 4))
    assert env.spec.max_episode_steps == 200
    env.reset(seed=0)
    steps, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        _, reward, terminated, truncated, _ = env.step(np.ones(2, dtype=np.float32))
        steps += 1
    assert terminated and reward == 1.0
    assert 34 <= steps <= 36  # the start is spread by start_spread = 0.1 around its centre
