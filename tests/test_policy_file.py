"""Policy files: a learner's actor saved alone, loaded back without its checkpoint, and
acting exactly as the learner did."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import jax
import numpy as np
import pytest
from flax import serialization

import polyrl
from polyrl.agents import AgentSpec, config_for, get_learner
from polyrl.agents.policy_file import RUN_POLICIES, Policy, load_policy, save_policy
from polyrl.integrations import SB3_MODEL
from polyrl.integrations.policy_evaluation import EVALUATION_FILE
from polyrl.training.run_dir import RUN_FILES, RunDirectory

# An asymmetric box, so that scaling to the box is exercised on every dimension.
SPEC = AgentSpec(obs_dim=5, action_dim=3, action_low=(-2.0, -1.0, 0.0), action_high=(2.0, 1.0, 3.0))
SRC = Path(polyrl.__file__).resolve().parents[1]


def trained_like_state(learner: str, seed: int, spec: AgentSpec = SPEC):
    """A learner state whose actor is moved off its initial weights, as training would."""
    state = get_learner(learner).init(jax.random.PRNGKey(0), spec, config_for(learner))
    leaves, tree = jax.tree.flatten(state.actor_params)
    keys = jax.random.split(jax.random.PRNGKey(seed), len(leaves))
    moved = [p + 0.05 * jax.random.normal(k, p.shape) for p, k in zip(leaves, keys, strict=True)]
    return state.replace(actor_params=jax.tree.unflatten(tree, moved))


def observations(n: int) -> np.ndarray:
    return np.random.default_rng(3).normal(size=(n, SPEC.obs_dim)).astype(np.float32)


# Loads each policy file in a fresh interpreter, from the files alone, and writes its
# actions for a batch and for each observation on its own.
_LOAD_AND_ACT = """
import sys
import numpy as np
from polyrl.agents.policy_file import load_policy
obs = np.load(sys.argv[1])
out = {}
for path in sys.argv[3:]:
    policy = load_policy(path)
    out[policy.learner + "_batch"] = policy.act(obs)
    out[policy.learner + "_single"] = np.stack([policy.act(o) for o in obs])
np.savez(sys.argv[2], **out)
# The policy needs no training code: neither the train layer nor a checkpoint reader.
training = ("polyrl.training", "polyrl.training.checkpoint", "torch")
print(sorted(m for m in training if m in sys.modules))
"""


@pytest.fixture(scope="module")
def reloaded(tmp_path_factory):
    """Each learner's state, and the actions its policy file gives in a fresh process."""
    root = tmp_path_factory.mktemp("policies")
    states, paths = {}, []
    for learner in ("ddpg", "td3", "sac"):
        states[learner] = trained_like_state(learner, seed=1)
        paths.append(
            save_policy(root / learner, "policy-final", states[learner], env_id="x", env_kwargs={})
        )
    obs = observations(16)
    np.save(root / "obs.npy", obs)
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")]),
    }
    done = subprocess.run(
        [sys.executable, "-c", _LOAD_AND_ACT, root / "obs.npy", root / "actions.npz", *paths],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    with np.load(root / "actions.npz") as data:
        actions = dict(data)
    return states, obs, actions, done.stdout.strip().splitlines()[-1], paths


@pytest.mark.parametrize("learner", ["ddpg", "td3", "sac"])
def test_reloaded_policy_acts_bit_for_bit_as_the_learner(reloaded, learner):
    states, obs, actions, _, paths = reloaded
    # Only the policy's two files were there to load from: no checkpoint.
    folder = next(p.parent for p in paths if p.parent.name == learner)
    assert sorted(p.name for p in folder.iterdir()) == ["policy-final.json", "policy-final.msgpack"]
    expected = np.asarray(get_learner(learner).act(states[learner], obs))
    batch = actions[f"{learner}_batch"]
    assert batch.dtype == np.float32 and batch.shape == (16, SPEC.action_dim)
    assert np.array_equal(batch.view(np.uint32), expected.view(np.uint32))
    # One observation at a time gives what the learner gives it as a batch of one.
    single = np.stack(
        [np.asarray(get_learner(learner).act(states[learner], o[None]))[0] for o in obs]
    )
    assert np.array_equal(actions[f"{learner}_single"].view(np.uint32), single.view(np.uint32))
    # The actions are inside the box, not pinned to its faces, so that equality above
    # compares the network's outputs rather than the clip.
    low, high = np.array(SPEC.action_low), np.array(SPEC.action_high)
    assert np.all(batch > low) and np.all(batch < high)
    assert np.all(batch.std(axis=0) > 1e-3)


def test_loading_needs_no_training_code(reloaded):
    assert reloaded[3] == "[]"


@pytest.fixture
def policy_path(tmp_path) -> Path:
    return save_policy(
        tmp_path,
        "policy-best",
        trained_like_state("td3", seed=2),
        env_id="Hopper-v5",
        env_kwargs={"width": 64},
        extra={"env_step": 5000, "eval_return": 12.5},
    )


def test_act_takes_one_observation_or_a_batch_and_stays_in_the_box(policy_path):
    policy = load_policy(policy_path)
    one = policy.act(observations(1)[0])
    assert one.shape == (SPEC.action_dim,) and one.dtype == np.float32
    batch = policy.act(observations(8))
    assert batch.shape == (8, SPEC.action_dim) and batch.dtype == np.float32
    # The same observation alone or in a batch: equal up to float32 rounding, as XLA
    # picks its matrix kernels by batch size (the learner's own act does the same).
    np.testing.assert_allclose(batch[0], policy.act(observations(8)[0]), rtol=1e-5, atol=1e-6)
    # Observations far out drive tanh to +-1: the actions then sit on the box's faces.
    extreme = policy.act(1e4 * observations(64))
    assert np.all(extreme >= policy.action_low) and np.all(extreme <= policy.action_high)
    assert np.isin(extreme, np.stack([policy.action_low, policy.action_high])).any()


@pytest.mark.parametrize("shape", [(4,), (2, 6), (2, 3, 5), ()])
def test_act_refuses_an_observation_of_another_shape(policy_path, shape):
    policy = load_policy(policy_path)
    with pytest.raises(ValueError, match=r"obs must have shape \(5,\) or \(B, 5\).*got shape"):
        policy.act(np.zeros(shape))


def test_predict_is_stable_baselines3s_signature(policy_path):
    policy = load_policy(policy_path)
    obs = observations(4)
    action, state = policy.predict(obs, state=None, episode_start=np.ones(4), deterministic=True)
    assert state is None and np.array_equal(action, policy.act(obs))
    with pytest.raises(ValueError, match="deterministic=True"):
        policy.predict(obs, deterministic=False)


def test_json_describes_the_policy_and_msgpack_holds_the_actor_params(policy_path):
    state = trained_like_state("td3", seed=2)
    meta = json.loads(policy_path.read_text())
    assert meta["learner"] == "td3" and meta["hidden_sizes"] == [256, 256]
    assert (meta["obs_dim"], meta["action_dim"]) == (5, 3)
    assert meta["action_low"] == [-2.0, -1.0, 0.0] and meta["action_high"] == [2.0, 1.0, 3.0]
    assert meta["env_id"] == "Hopper-v5" and meta["env_kwargs"] == {"width": 64}
    assert meta["polyrl_version"] == polyrl.__version__ and meta["format_version"] == 1
    assert meta["extra"] == {"env_step": 5000, "eval_return": 12.5}
    # The parameters are flax's msgpack of the actor's params, readable without pickle.
    restored = serialization.msgpack_restore(policy_path.with_suffix(".msgpack").read_bytes())
    assert jax.tree.structure(restored) == jax.tree.structure(state.actor_params)
    for got, want in zip(
        jax.tree.leaves(restored), jax.tree.leaves(state.actor_params), strict=True
    ):
        assert np.array_equal(got, np.asarray(want))
    policy = load_policy(policy_path)
    assert (policy.obs_dim, policy.action_dim, policy.learner) == (5, 3, "td3")
    assert policy.env_id == "Hopper-v5" and policy.env_kwargs == {"width": 64}
    assert policy.extra["env_step"] == 5000 and policy.path == policy_path


def test_the_json_the_msgpack_or_their_stem_load_the_same_policy(policy_path):
    obs = observations(4)
    stem = policy_path.with_suffix("")
    actions = [load_policy(p).act(obs) for p in (policy_path, stem.with_suffix(".msgpack"), stem)]
    assert all(np.array_equal(a, actions[0]) for a in actions)
    assert isinstance(load_policy(str(stem)), Policy)


def test_a_msgpack_from_another_save_is_refused(tmp_path, policy_path):
    other = save_policy(
        tmp_path / "other",
        "policy-best",
        trained_like_state("td3", seed=9),
        env_id="Hopper-v5",
        env_kwargs={},
    )
    shutil.copy(other.with_suffix(".msgpack"), policy_path.with_suffix(".msgpack"))
    with pytest.raises(ValueError, match=r"does not belong to .*SHA-256"):
        load_policy(policy_path)


def test_params_of_another_network_are_refused(policy_path):
    meta = json.loads(policy_path.read_text())
    # A wider network than the parameters': read, and refused for its shapes.
    wider = [2 * h for h in meta["hidden_sizes"]]
    policy_path.write_text(json.dumps({**meta, "hidden_sizes": wider}))
    shown = ", ".join(map(str, wider))
    with pytest.raises(ValueError, match=rf"other shapes .*hidden sizes \[{shown}\]"):
        load_policy(policy_path)
    # A narrower one: the parameters' file is larger than it can be, so it is not read.
    policy_path.write_text(json.dumps({**meta, "hidden_sizes": [8, 8]}))
    with pytest.raises(ValueError, match=r"more than the parameters of the network its JSON"):
        load_policy(policy_path)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("format_version", 2, "format version 2; this polyrl .* reads version 1"),
        ("format", "something-else", "is not a polyrl policy file"),
        ("learner", "ppo", "unknown learner 'ppo'; valid: ddpg, sac, td3"),
    ],
)
def test_a_json_of_another_format_is_refused(policy_path, field, value, message):
    meta = json.loads(policy_path.read_text())
    policy_path.write_text(json.dumps({**meta, field: value}))
    with pytest.raises(ValueError, match=message):
        load_policy(policy_path)


def test_a_missing_file_is_refused_naming_it(tmp_path, policy_path):
    policy_path.with_suffix(".msgpack").unlink()
    with pytest.raises(ValueError, match=r"is not a policy file: .*policy-best.msgpack does not"):
        load_policy(policy_path)
    with pytest.raises(ValueError, match=r"nothing.json does not exist"):
        load_policy(tmp_path / "nothing")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"name": "../escape"}, "name must be a file stem"),
        ({"name": "policy.json"}, "name must be a file stem"),
        ({"env_id": ""}, "env_id must be a non-empty gymnasium id"),
        ({"env_kwargs": {"wrapper": object()}}, "env_kwargs must be JSON-serialisable"),
        ({"extra": {"return": float("nan")}}, "extra must be JSON-serialisable"),
        ({"learner_state": {"actor_params": {}}}, "learner_state must be the state of a polyrl"),
    ],
)
def test_bad_save_arguments_are_refused_and_nothing_is_written(tmp_path, kwargs, message):
    arguments = {
        "name": "policy-final",
        "learner_state": trained_like_state("ddpg", seed=1),
        "env_id": "Hopper-v5",
        "env_kwargs": {},
        **kwargs,
    }
    with pytest.raises(ValueError, match=message):
        save_policy(tmp_path / "out", **arguments)
    assert not (tmp_path / "out").exists()


def test_polyrl_load_picks_a_runs_final_or_best_policy_or_a_file(tmp_path):
    run = RunDirectory(tmp_path / "run")
    run.write_config({"loop": {"env": "Hopper-v5", "agent": "sac"}})
    final = save_policy(
        run.path,
        RUN_POLICIES["final"],
        trained_like_state("sac", 1),
        env_id="Hopper-v5",
        env_kwargs={},
    )
    best = save_policy(
        run.path,
        RUN_POLICIES["best"],
        trained_like_state("sac", 2),
        env_id="Hopper-v5",
        env_kwargs={},
    )
    obs = observations(3)
    assert polyrl.load(run.path).path == final
    assert polyrl.load(run.path, policy="best").path == best
    assert np.array_equal(polyrl.load(best).act(obs), load_policy(best).act(obs))
    assert not np.array_equal(polyrl.load(run.path).act(obs), polyrl.load(best).act(obs))
    with pytest.raises(ValueError, match="unknown policy 'bets'; did you mean 'best'"):
        polyrl.load(run.path, policy="bets")
    best.unlink()
    with pytest.raises(ValueError, match=r"has no policy-best.json .* it has policy-final"):
        polyrl.load(run.path, policy="best")


@pytest.mark.parametrize("layout", ["missing", "empty dir", "config only", "other file"])
def test_polyrl_load_refuses_what_is_not_a_run_or_policy_naming_it(tmp_path, layout):
    path = tmp_path / "thing"
    if layout == "empty dir":
        path.mkdir()
    elif layout == "config only":
        RunDirectory(path).write_config({"loop": {"env": "Hopper-v5", "agent": "ddpg"}})
    elif layout == "other file":
        path.write_text("hello")
    message = {
        "missing": "'.*thing' does not exist: expected a run directory",
        "empty dir": "'.*thing' is neither a run nor a policy file",
        "config only": "run .*thing holds no trained policy: neither policy-final.json nor",
        "other file": "'.*thing' is neither a run nor a policy file",
    }[layout]
    with pytest.raises(ValueError, match=message):
        polyrl.load(path)


def test_a_runs_clear_removes_its_policy_files_model_and_evaluation(tmp_path):
    # The names other layers write are the names the run directory knows as its own.
    for name in RUN_POLICIES.values():
        assert {f"{name}.json", f"{name}.msgpack"} <= set(RUN_FILES)
    assert {SB3_MODEL, EVALUATION_FILE} <= set(RUN_FILES)
    run = RunDirectory(tmp_path)
    for name in RUN_POLICIES.values():
        save_policy(tmp_path, name, trained_like_state("ddpg", 1), env_id="x", env_kwargs={})
    (tmp_path / SB3_MODEL).write_bytes(b"zip")
    (tmp_path / EVALUATION_FILE).write_text("{}")
    (tmp_path / "notes.txt").write_text("mine")
    assert run.holds_run_files()
    run.clear()
    assert [p.name for p in tmp_path.iterdir()] == ["notes.txt"]
