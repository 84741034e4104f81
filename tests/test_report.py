"""Reports built from real small runs made here; tables checked against independent sums."""

from __future__ import annotations

import csv
import json
import pickle
import shutil

import numpy as np
import pytest
from PIL import Image
from scipy import stats

from polyrl.cli.main import main
from polyrl.training.run_dir import RunDirectory

# Tiny runs (tests/conftest.py): two cycles of Algorithm 1, evaluated every 200 steps.
TINY = {
    "steps": 400, "eval_every": 200, "checkpoint_every": 200, "learning_starts": 50,
    "train_every": 50, "exploration_steps": 150, "policy_steps": 50,
}  # fmt: skip


@pytest.fixture(scope="module")
def runs(tmp_path_factory, tiny_run):
    """Two seeds each of PolyRL-DDPG and DDPG with Gaussian noise, and one failed run."""
    root = tmp_path_factory.mktemp("runs")
    for explorer in ("polyrl", "gaussian"):
        for seed in (0, 1):
            tiny_run(root / f"{explorer}-{seed}", explorer=explorer, seed=seed, **TINY)
    failed = root / "broken"
    failed.mkdir()
    (failed / "status.json").write_text(json.dumps({"state": "failed", "error": "boom"}))
    return root


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def final_returns(root, explorer):
    out = []
    for seed in (0, 1):
        rows = [
            r
            for r in read_csv(root / f"{explorer}-{seed}" / "metrics.csv")
            if r["eval_return"] not in ("", "nan")
        ]
        out.append(float(rows[-1]["eval_return"]))
    return np.array(out)


def test_report_tables_match_independent_statistics(runs, tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["report", str(runs), "--out", str(out)]) == 0
    assert "report.html" in capsys.readouterr().out
    table = {r["method"]: r for r in read_csv(out / "Pendulum-v1_final_returns.csv")}
    for explorer in ("polyrl", "gaussian"):
        x = final_returns(runs, explorer)
        row = table[f"{explorer} + ddpg"]
        assert float(row["iqm"]) == pytest.approx(stats.trim_mean(x, 0.25))
        assert float(row["median"]) == pytest.approx(np.median(x))
        assert float(row["mean"]) == pytest.approx(np.mean(x))
        assert float(row["iqm_ci_low"]) <= float(row["iqm"]) <= float(row["iqm_ci_high"])
        assert int(row["seeds"]) == 2
    poi = read_csv(out / "Pendulum-v1_probability_of_improvement.csv")[0]
    p, g = final_returns(runs, "polyrl"), final_returns(runs, "gaussian")
    expected = np.mean([(a > b) + 0.5 * (a == b) for a in p for b in g])
    assert float(poi["p"]) == pytest.approx(expected)
    curves = read_csv(out / "Pendulum-v1_curves.csv")
    last = [r for r in curves if r["method"] == "gaussian + ddpg" and r["env_step"] == "400"]
    assert float(last[0]["mean"]) == pytest.approx(np.mean(g))


def test_report_lists_skipped_runs_and_says_how_many_seeds(runs, tmp_path):
    out = tmp_path / "report"
    assert main(["report", str(runs), "--out", str(out)]) == 0
    md = (out / "report.md").read_text()
    assert "broken: run failed" in md
    assert "gaussian + ddpg: 2, polyrl + ddpg: 2" in md
    assert "overlap" in md or "lies above" in md
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") >= 3  # self-contained


def test_report_figures_are_non_trivial_images(runs, tmp_path):
    out = tmp_path / "report"
    assert main(["report", str(runs), "--out", str(out)]) == 0
    pngs = sorted(out.glob("*.png"))
    names = {p.name for p in pngs}
    assert {
        "Pendulum-v1_curves.png",
        "Pendulum-v1_polyrl-ddpg_actions.png",
        "Pendulum-v1_polyrl-ddpg_chain.png",
    } <= names
    for p in pngs:
        img = np.asarray(Image.open(p).convert("L"), dtype=float)
        assert img.shape[0] >= 250 and img.shape[1] >= 400
        assert img.std() > 5  # not blank
        assert (img < 128).mean() > 0.005  # something is drawn in dark ink


def test_report_gives_the_chain_time_scale_in_steps_and_box_widths(runs, tmp_path):
    out = tmp_path / "report"
    assert main(["report", str(runs), "--out", str(out)]) == 0
    rows = read_csv(out / "Pendulum-v1_polyrl-ddpg_chain_time_scale.csv")
    value = {r["quantity"]: float(r["value"]) for r in rows}
    # The fast preset's chain (Lp = 0.08, b0 = 0.0004) on Pendulum: episodes of 200
    # steps, the action box [-2, 2].
    assert value["persistence_steps"] == pytest.approx(200.0)
    assert value["episode_steps"] == 200
    assert value["episode_contour"] == pytest.approx(0.08)
    assert value["episode_contour_fraction"] == pytest.approx(0.02)
    assert value["relative_step"] == pytest.approx(0.0001)
    assert 0 < value["episode_end_to_end"] < value["episode_contour"]
    md = (out / "report.md").read_text()
    assert "| persistence (Lp / b0) | 200 steps |" in md


def test_report_refuses_when_nothing_is_readable(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["report", str(empty), "--out", str(tmp_path / "r")]) == 2
    assert "nothing to report" in capsys.readouterr().err
    assert main(["report", str(tmp_path / "missing"), "--out", str(tmp_path / "r")]) == 2
    assert "no such run or sweep directory" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_maze_runs_get_a_state_coverage_picture_of_their_exploration(tmp_path, tiny_run):
    tiny_run(
        tmp_path / "maze", env="polyrl/Maze2D-v0", explorer="polyrl", seed=0,
        step_size=0.02, persistence_length=0.5, **TINY,
    )  # fmt: skip
    positions = RunDirectory(tmp_path / "maze").read_exploration()["position"]
    assert positions.shape == (300, 2)  # every exploration step of the two cycles
    out = tmp_path / "report"
    assert main(["report", str(tmp_path / "maze"), "--out", str(out)]) == 0
    img = np.asarray(Image.open(out / "polyrl_Maze2D-v0_state_coverage.png").convert("RGB"))
    # The path is drawn in red over the maze's grey and white.
    red = (img[..., 0] > 150) & (img[..., 1] < 110) & (img[..., 2] < 110)
    assert red.sum() > 50


ROOM = ["#######", "#S....#", "#.....#", "#....G#", "#######"]


def test_runs_of_one_env_with_other_env_kwargs_are_other_tasks(tmp_path, tiny_run):
    """Two runs of Maze2D, one in its own maze and one in a room given as env kwargs: two
    task sections with files of their own, each coverage counted on its own layout."""
    from polyrl.reporting.outputs import task_slug
    from polyrl.reporting.task_labels import task_env, task_label

    for name, kwargs in (("maze", {}), ("room", {"layout": ROOM})):
        tiny_run(
            tmp_path / "runs" / name, env="polyrl/Maze2D-v0", env_kwargs=kwargs,
            explorer="polyrl", seed=0, step_size=0.02, persistence_length=0.5, **TINY,
        )  # fmt: skip
    out = tmp_path / "report"
    assert main(["report", str(tmp_path / "runs"), "--out", str(out)]) == 0
    md = (out / "report.md").read_text()
    room = task_label("polyrl/Maze2D-v0", {"layout": ROOM})
    assert task_env(room) == ("polyrl/Maze2D-v0", {"layout": ROOM}, [])
    assert "## polyrl/Maze2D-v0\n" in md and f"## {room}\n" in md
    # One seed each: neither task's table counts the other's run.
    for task in ("polyrl/Maze2D-v0", room):
        (row,) = read_csv(out / f"{task_slug(task)}_final_returns.csv")
        assert row["seeds"] == "1"
    assert task_slug(room).startswith("polyrl_Maze2D-v0__") and " " not in task_slug(room)
    # The room's map is the room's (15 free cells), not the default maze's (32).
    from polyrl.reporting.exploration_section import task_maze_map

    assert task_maze_map(room).free_cells == 15
    assert task_maze_map("polyrl/Maze2D-v0").free_cells == 32


# --- one run counted once, whatever the paths ---------------------------------------------


def copy_run(src, dst, edit=None):
    """A copy of run directory ``src``; ``edit(rows)`` may change its metrics rows."""
    shutil.copytree(src, dst)
    if edit is not None:
        rows = read_csv(dst / "metrics.csv")
        edit(rows)
        with open(dst / "metrics.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]), lineterminator="\n")
            w.writeheader()
            w.writerows(rows)
    return dst


def seeds_line(out):
    return next(ln for ln in (out / "report.md").read_text().splitlines() if "Seeds per" in ln)


def test_a_run_named_three_times_and_copied_is_counted_once(runs, tmp_path, capsys):
    run = runs / "gaussian-0"
    copy = copy_run(run, tmp_path / "copy")
    out = tmp_path / "report"
    assert main(["report", str(run), str(run), f"{run}/", str(copy), "--out", str(out)]) == 0
    console = capsys.readouterr().out
    assert f"counted once: {copy} duplicates {run} (same config, seed and results)" in console
    assert seeds_line(out) == "Seeds per method: gaussian + ddpg: 1."
    assert read_csv(out / "Pendulum-v1_final_returns.csv")[0]["seeds"] == "1"
    md, html = (out / "report.md").read_text(), (out / "report.html").read_text()
    assert f"- {copy}: duplicates {run}, dropped" in md
    assert f"<li>{copy}: duplicates {run}, dropped</li>" in html
    assert "1 completed runs (1 copies of runs already counted were dropped)" in md


def test_a_copy_beside_its_sweep_adds_no_seed_and_timing_alone_makes_no_difference(
    runs, tmp_path, capsys
):
    def other_machine(rows):  # what a rerun elsewhere changes: the timing columns only
        for r in rows:
            r["sps"], r["wall_time"] = "1.0", str(float(r["wall_time"]) * 3)

    copy = copy_run(runs / "polyrl-1", tmp_path / "elsewhere", other_machine)
    out = tmp_path / "report"
    assert main(["report", str(runs), str(copy), "--out", str(out)]) == 0
    assert f"counted once: {copy} duplicates {runs / 'polyrl-1'}" in capsys.readouterr().out
    assert seeds_line(out) == "Seeds per method: gaussian + ddpg: 2, polyrl + ddpg: 2."


def test_one_config_and_seed_with_different_results_is_counted_once_and_flagged(
    runs, tmp_path, capsys
):
    def edited(rows):
        last = [r for r in rows if r["eval_return"] not in ("", "nan")][-1]
        last["eval_return"] = str(float(last["eval_return"]) + 100.0)

    run = runs / "gaussian-0"
    altered = copy_run(run, tmp_path / "altered", edited)
    out = tmp_path / "report"
    assert main(["report", str(run), str(altered), "--out", str(out)]) == 0
    captured = capsys.readouterr()
    flag = f"same config and seed, different results: {run}, {altered}"
    assert f"polyrl report: warning: {flag}\n" in captured.err
    assert "counted once" not in captured.out
    assert seeds_line(out) == "Seeds per method: gaussian + ddpg: 1."
    md, html = (out / "report.md").read_text(), (out / "report.html").read_text()
    assert f"- {flag}" in md and f"<li>{flag}</li>" in html
    assert "the first listed is counted, the others are not" in md
    assert "Warning: some runs share one config and seed but differ in results" in md


def test_report_refuses_an_out_that_cannot_be_a_folder_and_writes_nothing(
    runs, tmp_path, capsys, monkeypatch
):
    (tmp_path / "afile").write_text("keep me")
    here = tmp_path / "cwd"
    here.mkdir()
    monkeypatch.chdir(here)
    cases = [
        (str(tmp_path / "afile"), "is a file, not a folder"),
        (str(tmp_path / "afile" / "sub"), "which is a file, not a folder"),
        ("", "--out must name a folder, got ''"),
    ]
    for out, message in cases:
        assert main(["report", str(runs), "--out", out]) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1
    assert (tmp_path / "afile").read_text() == "keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "cwd"]
    assert list(here.iterdir()) == []


def test_a_report_into_its_last_folder_replaces_it_whole_or_leaves_it_whole(
    runs, tmp_path, monkeypatch
):
    def files(folder):
        return {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*")}

    out = tmp_path / "report"
    assert main(["report", str(runs), "--out", str(out)]) == 0
    (out / "notes.txt").write_text("the user's own")
    first = files(out)
    # The same folder again with the Gaussian runs alone: it holds what that report writes
    # into a folder of its own (no PolyRL chain figures), the user's file, nothing else.
    gaussian = [str(runs / "gaussian-0"), str(runs / "gaussian-1")]
    assert main(["report", *gaussian, "--out", str(out)]) == 0
    assert main(["report", *gaussian, "--out", str(tmp_path / "alone")]) == 0
    second = files(out)
    assert set(second) == set(files(tmp_path / "alone")) | {"notes.txt"}
    assert set(first) - set(second)  # the PolyRL runs' files are gone
    assert second["notes.txt"] == b"the user's own"
    # A report that fails on its way leaves the last one as it was, byte for byte.
    import polyrl.reporting.build as build

    def broken(*args, **kwargs):
        raise RuntimeError("a section failed")

    monkeypatch.setattr(build, "_set_aside_runs", broken)
    with pytest.raises(RuntimeError, match="a section failed"):
        main(["report", str(runs), "--out", str(out)])
    assert files(out) == second


def test_a_report_sets_aside_each_run_with_a_bad_file_and_counts_the_good_ones(
    runs, tmp_path, capsys
):
    """Five good runs (the fixture's four and one more seed) and one run with each kind of
    bad file: the report completes, lists the six with their reasons and counts five."""
    root = tmp_path / "runs"
    shutil.copytree(runs, root)
    fifth = copy_run(runs / "gaussian-1", root / "gaussian-5") / "config.json"
    data = json.loads(fifth.read_text())
    data["config"]["loop"]["seed"] = 5
    fifth.write_text(json.dumps(data))

    def cell(rows):
        rows[-1]["eval_return"] = "abc"

    copy_run(runs / "gaussian-0", root / "bad-cell", cell)
    short = copy_run(runs / "gaussian-0", root / "short-row")
    lines = (short / "metrics.csv").read_text().splitlines()
    (short / "metrics.csv").write_text("\n".join([*lines[:-1], lines[-1].rsplit(",", 3)[0]]) + "\n")
    (copy_run(runs / "gaussian-1", root / "status-list") / "status.json").write_text("[]")
    (copy_run(runs / "gaussian-1", root / "config-list") / "config.json").write_text(
        '{"config": []}'
    )
    part = copy_run(runs / "polyrl-0", root / "bad-part") / "exploration" / "part-00000.npz"
    np.savez(part, action=np.array([object()], dtype=object), allow_pickle=True)
    pickled = copy_run(runs / "polyrl-1", root / "pickled-metrics") / "metrics.csv"
    pickled.write_bytes(pickle.dumps({"env_step": [100]}))
    out = tmp_path / "report"
    assert main(["report", str(root), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    reasons = {
        "bad-cell": "metrics.csv is unreadable (ValueError: row ",
        "short-row": "fewer cells than the header",
        "status-list": "status.json is not a JSON object",
        "config-list": "config.json is corrupt",
        "bad-part": "holds object data",
        "pickled-metrics": "metrics.csv is unreadable (UnicodeDecodeError: ",
    }
    md = (out / "report.md").read_text()
    for name, reason in reasons.items():
        line = next(ln for ln in err.splitlines() if f"{root / name}:" in ln)
        assert line.startswith("polyrl report: skipped ") and reason in line, line
        assert f"- {root / name}: " in md
    assert "5 completed runs on 1 task(s)" in md
    assert seeds_line(out) == "Seeds per method: gaussian + ddpg: 3, polyrl + ddpg: 2."


def test_a_run_killed_while_running_is_reported_as_interrupted(runs, tmp_path, capsys):
    root = tmp_path / "runs"
    shutil.copytree(runs, root)
    killed = copy_run(runs / "gaussian-0", root / "killed")
    (killed / "status.json").write_text('{"state": "running", "env_step": 200}')
    out = tmp_path / "report"
    assert main(["report", str(root), "--out", str(out)]) == 0
    assert (
        f"polyrl report: skipped {killed}: run interrupted (its process died while running; "
        "--resume continues it)"
    ) in capsys.readouterr().err


def test_a_run_recorded_before_the_bonus_columns_is_the_same_result_after_them():
    """metrics.csv rows without the bonus and model columns, and the same rows with them
    at the values a run without a bonus writes, are one result; a bonus run's are not."""
    from polyrl.reporting.run_identity import results_digest

    old = [{"env_step": "1000", "eval_return": "-3.5", "sps": "10"}]
    new = [{**old[0], "sps": "12", "bonus_mean": "", "model_loss": "", "model_updates": "0"}]
    assert results_digest(old) == results_digest(new)
    trained = [{**new[0], "bonus_mean": "0.01", "model_updates": "500"}]
    assert results_digest(trained) != results_digest(new)
