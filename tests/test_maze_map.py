"""A maze task's grid read from the env itself (``polyrl.envs.maze_map_of``): Maze2D's
layout, and gymnasium-robotics' PointMaze and AntMaze maps with their world positions in
metres mapped to cells; the free cells visited, the path picture and the goal counts the
report builds on it."""

from __future__ import annotations

import csv
import itertools

import numpy as np
import pytest

from polyrl.envs import GOAL_EPISODES, GOAL_STEPS, MazeMap, make, maze_map_of
from polyrl.envs.maze_drawing import GOAL_COLOR, PATH_COLOR, START_COLOR, WALL_COLOR

UMAZE = "gymnasium_robotics:PointMaze_UMaze-v3"
UMAZE_FILES = "gymnasium_robotics_PointMaze_UMaze-v3"  # the id in file names: no colon
MEDIUM = "gymnasium_robotics:PointMaze_Medium-v3"
ANT_UMAZE = "gymnasium_robotics:AntMaze_UMaze-v5"

# The U's corridor centre line, in world metres: along the top row from its left end,
# down the right column, and along the bottom row to its left end. The UMaze's map, rows
# top first: [[1,1,1,1,1],[1,0,0,0,1],[1,1,1,0,1],[1,0,0,0,1],[1,1,1,1,1]], 1 m a cell,
# its centre at the origin; so world (x, y) lies in column floor(x + 2.5) from the left
# and row floor(y + 2.5) from the bottom.
U_TURNS = np.array([[-1.0, 1.0], [1.0, 1.0], [1.0, -1.0], [-1.0, -1.0]])
TOP_ROW = [(1, 3), (2, 3), (3, 3)]
RIGHT_COLUMN = [(3, 2)]
BOTTOM_ROW = [(3, 1), (2, 1), (1, 1)]


def _along(corners: np.ndarray, per_metre: int = 20) -> np.ndarray:
    """The polyline through ``corners`` (K, 2), sampled ``per_metre`` points a metre."""
    pieces = []
    for a, b in itertools.pairwise(corners):
        fractions = np.linspace(0.0, 1.0, int(per_metre * np.abs(b - a).max()), endpoint=False)
        pieces.append(a + fractions[:, None] * (b - a))
    return np.concatenate([*pieces, corners[-1:]])


def test_the_umaze_grid_is_its_own_map_flipped_to_rows_from_the_bottom():
    env = make(UMAZE)
    maze = env.unwrapped.maze
    grid = maze_map_of(env)
    env.close()
    assert grid.walls.shape == (5, 5) and grid.free_cells == 7
    for row, cells in enumerate(maze.maze_map):
        for column, cell in enumerate(cells):
            assert grid.walls[column, 4 - row] == (cell == 1)
    assert (grid.origin, grid.cell_size) == ((-2.5, -2.5), 1.0)
    # Start and goal are drawn among the free cells each episode: none is fixed.
    assert grid.start is None and grid.goal is None
    # 1 on each step within 0.45 m of the goal, and the episode goes on.
    assert grid.reward_counts == GOAL_STEPS
    np.testing.assert_array_equal(maze_map_of(UMAZE).walls, grid.walls)  # from the id alone


def test_hand_picked_world_points_fall_in_the_cells_they_should():
    grid = maze_map_of(UMAZE)
    points = np.array([[0.0, 0.0], [-1.0, 1.0], [1.4, -1.4], [-2.4, 2.4], [0.3, 1.2]])
    cells = np.floor(grid.to_cells(points)).astype(int)
    # The origin is the centre cell (2, 2), the wall inside the U; (-1, 1) the top-left
    # free cell (1, 3); (1.4, -1.4) the bottom-right free cell (3, 1); (-2.4, 2.4) the
    # top-left corner of the outer wall (0, 4); (0.3, 1.2) the top row's middle cell.
    assert cells.tolist() == [[2, 2], [1, 3], [3, 1], [0, 4], [2, 3]]
    assert grid.walls[2, 2] and grid.walls[0, 4]
    assert not grid.walls[1, 3] and not grid.walls[3, 1] and not grid.walls[2, 3]


def test_the_cells_agree_with_gymnasium_robotics_own_cell_lookup():
    """On the 8 x 8 Medium maze, for points all over the map: the cell to_cells gives is
    the env's own ``cell_xy_to_rowcol`` answer, turned to (column, row from the bottom)."""
    env = make(MEDIUM)
    maze = env.unwrapped.maze
    grid = maze_map_of(env)
    env.close()
    assert grid.walls.shape == (8, 8)
    assert grid.free_cells == sum(cell != 1 for row in maze.maze_map for cell in row)
    points = np.random.default_rng(0).uniform(-3.99, 3.99, size=(500, 2))
    cells = np.floor(grid.to_cells(points)).astype(int)
    for (x, y), (column, row) in zip(points, cells, strict=True):
        top_row, left_column = maze.cell_xy_to_rowcol(np.array([x, y]))
        assert (column, row) == (left_column, 7 - top_row)
        assert grid.walls[column, row] == (maze.maze_map[top_row][left_column] == 1)


def test_a_path_through_the_u_counts_exactly_the_free_cells_it_passes():
    grid = maze_map_of(UMAZE)
    down_the_right = _along(U_TURNS[:3])
    assert grid.free_cells_visited(down_the_right) == len([*TOP_ROW, *RIGHT_COLUMN, (3, 1)])
    whole = _along(U_TURNS)
    assert grid.free_cells_visited(whole) == len(TOP_ROW + RIGHT_COLUMN + BOTTOM_ROW) == 7
    # Twice over, with a break between the two: the same cells.
    assert grid.free_cells_visited(np.concatenate([whole, [[np.nan, np.nan]], whole])) == 7
    assert grid.free_cells_visited(np.empty((0, 2))) == 0


def test_positions_in_a_wall_cell_or_outside_the_grid_are_not_counted():
    grid = maze_map_of(UMAZE)
    top_left = np.array([[-1.0, 1.0]])
    # A ball pressed a hair into the wall below the top row (y < 0.5 is row 2, whose
    # first cells are wall), the wall inside the U, and points off the map.
    walls_and_outside = np.array([[-1.0, 0.49], [0.0, 0.0], [-2.45, 1.0], [9.0, 0.0], [0.0, -3.0]])
    assert grid.free_cells_visited(walls_and_outside) == 0
    assert grid.free_cells_visited(np.concatenate([top_left, walls_and_outside])) == 1


def test_the_picture_is_the_grid_in_pixels_with_the_path_drawn_on_free_cells():
    grid = maze_map_of(UMAZE)
    plain = grid.picture(np.empty((0, 2)), cell_pixels=10)
    assert plain.shape == (50, 50, 3) and plain.dtype == np.uint8
    assert tuple(plain[0, 0]) == WALL_COLOR  # the top-left cell is wall
    for color in (PATH_COLOR, START_COLOR, GOAL_COLOR):  # no fixed start or goal
        assert not np.all(plain == color, axis=-1).any()
    image = grid.picture(_along(U_TURNS[:3]), cell_pixels=10)
    assert image.shape == (50, 50, 3)
    rows, cols = np.nonzero(np.all(image == PATH_COLOR, axis=-1))
    assert len(rows) > 30
    cells = {(c // 10, 4 - r // 10) for r, c in zip(rows, cols, strict=True)}
    # The path ran along the top row and down the right column to the bottom-right cell,
    # not along the bottom row.
    assert cells == {*TOP_ROW, *RIGHT_COLUMN, (3, 1)}


def test_the_ant_maze_s_cells_are_four_metres():
    grid = maze_map_of(ANT_UMAZE)
    assert grid.free_cells == 7 and grid.cell_size == 4.0
    assert grid.reward_counts == GOAL_STEPS
    cells = np.floor(grid.to_cells(np.array([[-4.0, 4.0], [0.0, 0.0], [5.9, -5.9]])))
    assert cells.tolist() == [[1, 3], [2, 2], [3, 1]]


def test_the_maze2d_grid_is_its_layout_and_counts_and_draws_as_before():
    from polyrl.envs.maze import Maze2DEnv
    from polyrl.settings.explore_config import ExploreConfig
    from polyrl.training.exploration_run import explore_alone

    env = Maze2DEnv()
    grid = maze_map_of(env)
    np.testing.assert_array_equal(grid.walls, env.layout.walls)
    assert (grid.start, grid.goal) == (env.layout.start, env.layout.goal)
    assert grid.free_cells == 32 and grid.reward_counts == GOAL_EPISODES
    assert np.array_equal(maze_map_of("polyrl/Maze2D-v0").walls, env.layout.walls)
    walk = ExploreConfig.make("gaussian", {"sigma": 0.5}, env="polyrl/Maze2D-v0", steps=2000)
    positions = explore_alone(walk).trace.positions
    np.testing.assert_array_equal(grid.to_cells(positions), positions)
    # The count the report gave before the grid was read from the env: the distinct cells
    # the positions fall in (Maze2D's point never enters a wall).
    before = np.unique(np.floor(positions).astype(np.int64), axis=0).shape[0]
    assert grid.free_cells_visited(positions) == before > 1
    np.testing.assert_array_equal(
        grid.picture(positions), env.render_trajectory(positions, show_point=False)
    )


def test_envs_that_are_no_maze_have_no_grid():
    assert maze_map_of("Pendulum-v1") is None
    assert maze_map_of("polyrl/NoSuchTask-v0") is None
    assert maze_map_of("no_such_package:Task-v0") is None
    # A dense PointMaze is a maze, but its reward, exp(-distance), counts no goals.
    dense = maze_map_of("gymnasium_robotics:PointMaze_UMazeDense-v3")
    assert dense.free_cells == 7 and dense.reward_counts is None


def test_a_grid_is_read_only_and_refuses_a_shape_that_is_no_grid():
    walls = np.ones((3, 3), dtype=bool)
    grid = MazeMap(walls)
    walls[1, 1] = False  # the caller's array is not the grid's
    assert grid.free_cells == 0
    with pytest.raises(ValueError, match="read-only"):
        grid.walls[1, 1] = False
    with pytest.raises(ValueError, match="non-empty 2-D grid"):
        MazeMap(np.ones(3, dtype=bool))
    with pytest.raises(ValueError, match=r"positions must have shape \(T, 2\)"):
        grid.to_cells(np.zeros((4, 3)))


# --- the report on a robotics maze -------------------------------------------------------


def _runs(task, counts):
    """RunRecords on ``task``: method -> per seed (training episodes, mean return); every
    final evaluation return is 0."""
    from polyrl.reporting.run_records import RunRecord

    runs = {}
    for method, per_seed in counts.items():
        explorer, agent = method.split(" + ")
        runs[method] = [
            RunRecord(
                path=None,
                env=task,
                explorer=explorer,
                agent=agent,
                seed=seed,
                config={},
                eval_steps=np.array([1]),
                eval_returns=np.array([0.0]),
                results=f"{method}{seed}",
                training_return=mean,
                training_episodes=episodes,
            )
            for seed, (episodes, mean) in enumerate(per_seed)
        ]
    return runs


def _read(path):
    return list(csv.reader(path.read_text().splitlines()))


def test_a_point_maze_s_goal_count_is_of_steps_at_the_goal(tmp_path):
    from polyrl.reporting.coverage_section import goal_episodes_section
    from polyrl.reporting.document import Document

    # gaussian: 5 episodes of mean return 2.4 (12 steps at the goal) and none; pink: none.
    runs = _runs(UMAZE, {"gaussian + ddpg": [(5, 2.4), (5, 0.0)], "pink + ddpg": [(5, 0.0)]})
    doc = Document("t")
    goal_episodes_section(doc, tmp_path, UMAZE, runs)
    rows = _read(tmp_path / f"{UMAZE_FILES}_goal_steps.csv")
    assert rows == [
        ["method", "seed", "episodes", "goal_steps"],
        ["gaussian + ddpg", "0", "5", "12"],
        ["gaussian + ddpg", "1", "5", "0"],
        ["pink + ddpg", "0", "5", "0"],
    ]
    assert not (tmp_path / f"{UMAZE_FILES}_goal_episodes.csv").exists()
    md = doc.markdown(tmp_path)
    assert "| method | seeds | training steps at the goal | runs that found the goal |" in md
    assert "| gaussian + ddpg | 2 | 12 | 1 of 2 |" in md
    assert "steps at the goal (the only reward, 1 on each step within 0.45 m" in md
    assert "this counts steps, not episodes" in md and "goal episodes" not in md
    # Every final return is 0: the closing paragraph names the count in its unit.
    assert "only in gaussian + ddpg (12 training steps at the goal)" in md


def test_the_maze2d_goal_count_is_still_of_goal_episodes(tmp_path):
    from polyrl.reporting.coverage_section import goal_episodes_section
    from polyrl.reporting.document import Document

    runs = _runs("polyrl/Maze2D-v0", {"gaussian + ddpg": [(4, 0.5), (3, 0.0)]})
    doc = Document("t")
    goal_episodes_section(doc, tmp_path, "polyrl/Maze2D-v0", runs)
    rows = _read(tmp_path / "polyrl_Maze2D-v0_goal_episodes.csv")
    assert rows[0] == ["method", "seed", "episodes", "goal_episodes"]
    assert rows[1:] == [["gaussian + ddpg", "0", "4", "2"], ["gaussian + ddpg", "1", "3", "0"]]
    md = doc.markdown(tmp_path)
    assert "| method | seeds | goal episodes | runs that found the goal |" in md
    assert "episodes that reached the goal" in md and "steps at the goal" not in md


def test_a_dense_maze_or_a_task_with_no_maze_has_no_goal_count(tmp_path):
    from polyrl.reporting.coverage_section import goal_episodes_section
    from polyrl.reporting.document import Document

    for task in ("gymnasium_robotics:PointMaze_UMazeDense-v3", "Pendulum-v1"):
        doc = Document("t")
        goal_episodes_section(doc, tmp_path, task, _runs(task, {"gaussian + ddpg": [(5, 1.0)]}))
        assert "goal" not in doc.markdown(tmp_path)
    assert not list(tmp_path.iterdir())


def test_a_point_maze_s_coverage_is_free_cells_of_its_map_with_a_picture(tmp_path):
    from PIL import Image

    from polyrl.reporting.coverage_section import coverage_measure, state_coverage_section
    from polyrl.reporting.document import Document
    from polyrl.settings.explore_config import ExploreConfig
    from polyrl.training.exploration_run import explore_alone

    walk = ExploreConfig.make("gaussian", {"sigma": 0.5}, env=UMAZE, steps=300, seed=0)
    trace = explore_alone(walk).trace
    positions = trace.positions
    visited = maze_map_of(UMAZE).free_cells_visited(positions)
    assert 1 <= visited <= 7
    assert coverage_measure(UMAZE, positions) == (float(visited), "free cells visited (of 7)")
    doc = Document("t")
    state_coverage_section(doc, tmp_path, UMAZE, {"gaussian": [trace]}, 300)
    text = (tmp_path / f"{UMAZE_FILES}_state_coverage.csv").read_text()
    (row,) = list(csv.DictReader(text.splitlines()))
    assert (row["free_cells_visited"], row["free_cells"]) == (str(visited), "7")
    assert "free cells visited (of 7)" in doc.markdown(tmp_path)
    picture = np.asarray(
        Image.open(tmp_path / f"{UMAZE_FILES}_exploration_paths.png").convert("RGB")
    )
    red = (picture[..., 0] > 150) & (picture[..., 1] < 110) & (picture[..., 2] < 110)
    assert red.sum() > 20  # the path, drawn over the maze's grey and white


@pytest.mark.slow
def test_a_real_point_maze_run_reports_steps_at_the_goal_and_its_path_in_the_maze(tmp_path):
    from PIL import Image

    from polyrl.cli.main import main
    from polyrl.reporting.build import build_report
    from polyrl.reporting.run_records import load_runs
    from polyrl.reporting.study_page import StudyPage

    run = tmp_path / "run"
    assert main([
        "train", "--env", UMAZE, "--explorer", "polyrl", "--agent", "ddpg", "--preset",
        "fast", "--steps", "1500", "--eval-every", "1500", "--hidden-sizes", "16,16",
        "--batch-size", "16", "--no-progress", "--out", str(run),
    ]) == 0  # fmt: skip
    out = tmp_path / "report"
    build_report([run], out, study=StudyPage("A PointMaze run.", goal_tasks=[UMAZE]))
    (record,) = load_runs([run])[0]
    steps = round(record.training_return * record.training_episodes)
    assert _read(out / f"{UMAZE_FILES}_goal_steps.csv") == [
        ["method", "seed", "episodes", "goal_steps"],
        ["polyrl + ddpg", "0", str(record.training_episodes), str(steps)],
    ]
    assert not (out / f"{UMAZE_FILES}_goal_episodes.csv").exists()
    md = (out / "report.md").read_text()
    assert "| method | seeds | training steps at the goal | runs that found the goal |" in md
    # The exploration phases' path, drawn in red on the map: it moves, and is not broken
    # at every step where the ball creeps along a wall.
    picture = np.asarray(Image.open(out / f"{UMAZE_FILES}_state_coverage.png").convert("RGB"))
    red = (picture[..., 0] > 150) & (picture[..., 1] < 110) & (picture[..., 2] < 110)
    assert red.sum() > 100


@pytest.mark.parametrize(
    ("env_id", "cell_size"),
    [("gymnasium_robotics:PointMaze_Large-v3", 1.0), ("gymnasium_robotics:AntMaze_Large-v5", 4.0)],
)
def test_the_large_layout_is_the_d4rl_large_maze(env_id, cell_size):
    """The D4RL large layout, counted by hand: 12 x 9 cells, 46 of them free; the ant's
    cells are 4 m, the point's 1 m."""
    grid = maze_map_of(env_id)
    assert (grid.width, grid.height, grid.free_cells) == (12, 9, 46)
    assert grid.cell_size == cell_size


def test_strategies_that_cover_as_much_are_ranked_equal_not_in_order():
    from polyrl.reporting.coverage_section import _coverage_statements

    (ranking, *_) = _coverage_statements(
        {"polyrl": [7, 7], "gaussian": [7, 7], "ou": [5, 6]}, "free cells visited (of 7)"
    )
    assert ranking == "By mean, polyrl (7) = gaussian (7) > ou (5.5) (free cells visited (of 7))."
