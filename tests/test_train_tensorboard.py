"""A run's TensorBoard events: its metrics rows, each training episode, each evaluation's
spread, and its settings as text and hparams (tensorboardX's public writer)."""

from __future__ import annotations

import numpy as np
import pytest
from tensorboard.backend.event_processing import event_file_loader
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

import polyrl


@pytest.fixture(scope="module")
def run(tmp_path_factory, tiny_run):
    """A tiny run (tests/conftest.py) of 900 steps, evaluated twice on 3 episodes."""
    out = tmp_path_factory.mktemp("tb") / "run"
    tiny_run(
        out, explorer="gaussian", agent="ddpg", steps=900, seed=1, learning_starts=200,
        eval_every=450, eval_episodes=3, eval_max_steps=30, log_every=150, hidden_sizes=(16,),
    )  # fmt: skip
    events = EventAccumulator(
        str(out / "tensorboard"), size_guidance={"scalars": 0, "histograms": 0, "tensors": 0}
    )
    events.Reload()
    return out, events


def test_every_training_episode_is_logged_at_the_step_it_ended(run):
    _, events = run
    # Pendulum's episodes are 200 steps: four end within 900 steps.
    ends = [e.step for e in events.Scalars("train/episode_length")]
    assert ends == [200, 400, 600, 800]
    assert [e.value for e in events.Scalars("train/episode_length")] == [200] * 4
    returns = [e.value for e in events.Scalars("train/episode_return")]
    assert len(returns) == 4 and all(-2000 < r < 0 for r in returns)


def test_each_evaluation_has_its_spread_and_the_rows_scalars_match_metrics(run, metrics_rows):
    out, events = run
    rows = metrics_rows(out)
    evals = [(int(r["env_step"]), float(r["eval_return"])) for r in rows if r["eval_return"]]
    means = [(e.step, e.value) for e in events.Scalars("eval/return_mean")]
    assert [s for s, _ in means] == [s for s, _ in evals] == [450, 900]
    np.testing.assert_allclose([v for _, v in means], [v for _, v in evals], rtol=1e-6)
    assert all(e.value >= 0 for e in events.Scalars("eval/return_std"))
    lows = [e.value for e in events.Scalars("eval/return_min")]
    highs = [e.value for e in events.Scalars("eval/return_max")]
    assert all(lo <= m <= hi for lo, (_, m), hi in zip(lows, means, highs, strict=True))
    assert [e.step for e in events.Histograms("eval/returns")] == [450, 900]
    assert [e.step for e in events.Scalars("critic_loss")] == [300, 450, 600, 750, 900]


def test_the_settings_are_a_text_summary_and_hparams(run):
    out, events = run
    texts = events.Tensors("settings/text_summary")
    assert '"persistence_length"' not in texts[0].tensor_proto.string_val[0].decode()
    assert '"explorer": "gaussian"' in texts[0].tensor_proto.string_val[0].decode()
    # The hparams in the run's own events: one TensorBoard run per run directory.
    assert [p for p in (out / "tensorboard").iterdir() if p.is_dir()] == []
    [stream] = (out / "tensorboard").glob("events.out.tfevents.*")
    plugins = {
        value.tag: value.metadata.plugin_data.plugin_name
        for event in event_file_loader.EventFileLoader(str(stream)).Load()
        for value in event.summary.value
    }  # read raw: EventAccumulator keeps no hparams plugin data
    for tag in ("experiment", "session_start_info", "session_end_info"):
        assert plugins[f"_hparams_/{tag}"] == "hparams"
    [final] = events.Scalars("hparam/eval_return")
    assert final.step == 900
    assert final.value == pytest.approx(events.Scalars("eval/return_mean")[-1].value)
    assert polyrl.load(out).env_id == "Pendulum-v1"


def test_each_quantity_has_one_tag(run):
    """The rows' eval_return is the evaluation's mean, logged as eval/return_mean."""
    _, events = run
    assert "eval_return" not in events.Tags()["scalars"]
    assert "eval/return_mean" in events.Tags()["scalars"]
