"""Checkpoints without pickle: real states round trip bitwise through ``state_encoding``,
``state_decoding`` and the .npz file, what cannot be stored is refused by path, and a
planted pickle never runs."""

from __future__ import annotations

import dataclasses
import io
import json
import math
import os
import pickle
import shlex

import jax
import numpy as np
import pytest

from polyrl import replay
from polyrl.agents import AgentSpec, Batch, config_for, get_learner, learner_names
from polyrl.explore import explorer_names, make_explorer
from polyrl.training import checkpoint, state_decoding, state_encoding, state_format
from polyrl.training.rollout import TransitionBlock
from polyrl.training.run_dir import CHECKPOINT, LEGACY_CHECKPOINT

SPEC = AgentSpec(obs_dim=3, action_dim=2, action_low=(-1.0, -1.0), action_high=(1.0, 1.0))
OBS = np.random.default_rng(0).normal(size=(2, 5))
CONFIG = {"loop": {"seed": 0, "env": "Pendulum-v1"}, "agent": {"hidden_sizes": (8, 8)}}


def _through_file(skeleton, arrays):
    """What a checkpoint file gives back: the JSON text parsed, the arrays read without pickle."""
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    buf.seek(0)
    with np.load(buf, allow_pickle=False) as data:
        loaded = {name: data[name] for name in data.files}
    return json.loads(json.dumps(skeleton, allow_nan=False)), loaded


def _round_trip(tree, template):
    return state_decoding.decode(*_through_file(*state_encoding.encode(tree)), template)


def _explorer(name, seed):
    explorer = make_explorer(name, low=-1.0, high=1.0, dim=3, batch_size=2, seed=seed)
    explorer.reset()
    return explorer


def _act(explorer, n):
    return [explorer.act(np.zeros((2, 3)), OBS) for _ in range(n)]


# --- round trips of real states -----------------------------------------------------------


# gsde lives inside SB3's SAC policy, vime in a learner's rewards (the plain loop saves its
# inner strategy, one of these): no strategies polyrl drives or saves.
@pytest.mark.parametrize("name", [e for e in explorer_names() if e not in ("gsde", "vime")])
def test_every_strategy_continues_bitwise_after_a_round_trip(name):
    explorer = _explorer(name, seed=0)
    _act(explorer, 30)
    ended = np.array([True, False])
    explorer.end_episode(ended)
    explorer.reset(ended)
    _act(explorer, 20)
    # Another seed: whatever makes the template continue like the original is the file's.
    fresh = _explorer(name, seed=1)
    restored = _round_trip({"explorer": explorer}, {"explorer": fresh})
    assert restored["explorer"] is fresh  # filled in place
    after, after_restored = _act(explorer, 50), _act(fresh, 50)
    for a, b in zip(after, after_restored, strict=True):
        np.testing.assert_array_equal(a, b)
    if name != "none":  # the one strategy with no state: its actions are the policy's
        unrestored = _act(_explorer(name, seed=1), 50)
        assert not all(np.array_equal(a, b) for a, b in zip(after, unrestored, strict=True))


def _never_used_polyrl_2021(seed):
    return make_explorer("polyrl-2021", low=-1.0, high=1.0, dim=3, batch_size=2, seed=seed)


def test_a_used_polyrl_2021_strategy_restores_bitwise_into_a_fresh_one():
    explorer = _explorer("polyrl-2021", seed=0)
    _act(explorer, 20)
    fresh = _never_used_polyrl_2021(seed=1)  # not reset, no act: its statistics unsized
    assert fresh.stats.centre.shape == (2, 0) and explorer.stats.centre.shape == (2, 5)
    restored = _round_trip({"explorer": explorer}, {"explorer": fresh})
    assert restored["explorer"] is fresh and fresh.stats is not explorer.stats
    for name, value in vars(explorer.stats).items():
        got = getattr(fresh.stats, name)
        assert (got.dtype, got.shape, got.tobytes()) == (value.dtype, value.shape, value.tobytes())
    after, after_restored = _act(explorer, 30), _act(fresh, 30)
    for a, b in zip(after, after_restored, strict=True):
        np.testing.assert_array_equal(a, b)
    unrestored = _never_used_polyrl_2021(seed=1)
    unrestored.reset()
    assert not all(np.array_equal(a, b) for a, b in zip(after, _act(unrestored, 30), strict=True))


class _Tally:
    """A plain object, stored by its attributes."""

    def __init__(self):
        self.count = 3


@pytest.mark.parametrize(("template", "held"), [({"tally": None}, "None"), ({}, "nothing")])
def test_an_object_where_the_template_holds_none_or_nothing_is_refused_naming_the_path(
    tmp_path, template, held
):
    path = tmp_path / CHECKPOINT
    checkpoint.save(path, CONFIG, {"owner": {"tally": _Tally()}})
    with pytest.raises(ValueError) as err:
        checkpoint.load(path, CONFIG, {"owner": template})
    assert str(err.value) == (
        f"checkpoint {str(path)!r} cannot be restored: state.owner.tally: the file holds a "
        f"{_Tally.__module__}._Tally, restored into the template's object at the same place, "
        f"but the template holds {held}; delete it to restart the run from the beginning"
    )


def test_aliases_stay_aliases():
    explorer = _explorer("polyrl-2021", seed=0)
    shared = np.arange(4.0)
    tree = {"a": shared, "b": [shared], "explorer": explorer}
    template = {"explorer": _explorer("polyrl-2021", seed=1)}
    restored = _round_trip(tree, template)
    assert restored["a"] is restored["b"][0]
    assert restored["explorer"].rng is restored["explorer"].chain.rng  # one stream, shared


@pytest.mark.parametrize("name", learner_names())
def test_every_learner_state_round_trips_bitwise(name):
    learner = get_learner(name)
    state = learner.init(jax.random.PRNGKey(0), SPEC, config_for(name))
    template = learner.init(jax.random.PRNGKey(1), SPEC, config_for(name))
    restored = _round_trip(state, template)
    assert type(restored) is type(state)
    assert restored.spec is template.spec and restored.config is template.config
    assert jax.tree.structure(restored) == jax.tree.structure(state)
    for a, b in zip(jax.tree.leaves(state), jax.tree.leaves(restored), strict=True):
        a = np.asarray(a)
        assert isinstance(b, np.ndarray) and (b.dtype, b.shape) == (a.dtype, a.shape)
        assert a.tobytes() == b.tobytes()


@pytest.mark.parametrize("name", sorted(state_format.BIT_GENERATORS))
def test_generators_continue_and_spawn_identically(name):
    rng = np.random.Generator(
        state_format.BIT_GENERATORS[name](np.random.SeedSequence(7, spawn_key=(3,)))
    )
    rng.normal(size=11)
    rng.random(dtype=np.float32)  # leaves half a 64-bit word buffered
    rng.spawn(2)
    restored = _round_trip({"rng": rng}, {})["rng"]
    assert type(restored.bit_generator) is type(rng.bit_generator)
    np.testing.assert_array_equal(restored.random(5, dtype=np.float32), rng.random(5, np.float32))
    np.testing.assert_array_equal(restored.integers(0, 2**62, 100), rng.integers(0, 2**62, 100))
    child, restored_child = rng.spawn(1)[0], restored.spawn(1)[0]
    np.testing.assert_array_equal(restored_child.normal(size=10), child.normal(size=10))


def test_a_pcg64_state_beyond_64_bits_round_trips_exactly():
    rng = np.random.default_rng(12345)
    rng.normal(size=3)
    state = rng.bit_generator.state["state"]
    assert state["state"] >= 2**64 and state["inc"] >= 2**64  # 128-bit JSON integers
    assert _round_trip({"rng": rng}, {})["rng"].bit_generator.state["state"] == state


def test_a_generator_on_another_bit_generator_is_not_rebuilt():
    skeleton, arrays = state_encoding.encode({"rng": np.random.default_rng(0)})
    skeleton["items"]["rng"]["bit_generator"] = "os.system"
    with pytest.raises(ValueError, match=r"^state\.rng: bit generator 'os.system' is not one"):
        state_decoding.decode(skeleton, arrays, {})


def test_non_finite_floats_round_trip_and_the_meta_is_strict_json(tmp_path, strict_json):
    path = tmp_path / CHECKPOINT
    values = [math.nan, math.inf, -math.inf, -0.0, 5e-324, 1.7976931348623157e308, 2**70]
    checkpoint.save(path, CONFIG, {"values": values, "f32": np.float32("nan"), "none": None})
    with np.load(path, allow_pickle=False) as data:
        meta = strict_json(data[checkpoint.META].tobytes().decode("utf-8"))
    assert meta["format"] == "polyrl-checkpoint" and meta["version"] == 2
    restored = checkpoint.load(path, CONFIG, {})
    got = restored["values"]
    assert math.isnan(got[0]) and got[1:3] == [math.inf, -math.inf]
    assert math.copysign(1.0, got[3]) == -1.0 and got[4:] == values[4:]
    assert type(restored["f32"]) is np.float32 and np.isnan(restored["f32"])
    assert restored["none"] is None


def test_a_loop_state_resumes_through_the_checkpoint_file(tmp_path):
    """A state shaped as the training loop saves it, with buffers packed, restored into a
    fresh state of the same run."""

    def loop_state(seed, steps):
        learner = get_learner("ddpg").init(jax.random.PRNGKey(seed), SPEC, config_for("ddpg"))
        buffer = replay.init(8, 3, 2)
        pending = TransitionBlock(4, 3, 2)
        for i in range(steps):  # 11 transitions into 8 slots: a wrapped buffer
            reward = np.full(1, i, np.float32)
            step = Batch(np.full((1, 3), i, np.float32), np.zeros((1, 2), np.float32), reward,
                         np.ones((1, 3), np.float32), np.zeros(1, np.float32))  # fmt: skip
            buffer = replay.add(buffer, step)
            pending.append(step.obs[0], step.action[0], float(i), step.next_obs[0], i % 2 == 0)
            pending.size %= 3
        chain = _explorer("polyrl", seed)
        _act(chain, steps)
        return {
            "learner": learner,
            "buffers": {"replay": checkpoint.pack_buffer(buffer)},
            "explorers": {"chain": chain},
            "eval_rng": np.random.default_rng(seed),
            "runner_state": {"rng": np.random.default_rng(seed + 10), "returns": [1.5] * steps},
            "pending": pending,
            "recorded": [{"action": np.full((2, 3), i), "cycle": [i, i]} for i in range(steps)],
            "last_metrics": {"critic_loss": jax.numpy.float32(0.25)} if steps else {},
            "last_eval": -3.5 if steps else None,
            "env_step": steps,
        }  # fmt: skip

    path = tmp_path / CHECKPOINT
    saved = loop_state(seed=0, steps=11)
    checkpoint.save(path, CONFIG, saved)
    assert sorted(os.listdir(tmp_path)) == [CHECKPOINT]  # one file, no temporary left
    template = loop_state(seed=1, steps=0)
    restored = checkpoint.load(path, CONFIG, template)

    buffer, back = saved["buffers"]["replay"], restored["buffers"]["replay"]
    assert buffer["arrays"]["reward"].shape == (8,)  # wrapped: stored whole
    original = checkpoint.unpack_buffer(buffer)
    unpacked = checkpoint.unpack_buffer(back)
    for a, b in zip(jax.tree.leaves(original), jax.tree.leaves(unpacked), strict=True):
        np.testing.assert_array_equal(a, b)
    assert restored["pending"] is template["pending"] and restored["pending"].size == 2
    np.testing.assert_array_equal(restored["pending"].obs, saved["pending"].obs)
    assert len(restored["recorded"]) == 11  # grown from the template's empty list
    np.testing.assert_array_equal(restored["recorded"][7]["action"], np.full((2, 3), 7))
    assert restored["runner_state"]["returns"] == [1.5] * 11
    assert restored["last_metrics"]["critic_loss"] == np.float32(0.25)
    assert (restored["last_eval"], restored["env_step"]) == (-3.5, 11)
    np.testing.assert_array_equal(restored["eval_rng"].random(3), saved["eval_rng"].random(3))
    chain, restored_chain = saved["explorers"]["chain"], restored["explorers"]["chain"]
    for a, b in zip(_act(chain, 20), _act(restored_chain, 20), strict=True):
        np.testing.assert_array_equal(a, b)


def test_an_unfilled_buffer_is_stored_up_to_its_fill_level(tmp_path):
    buffer = replay.init(100, 3, 2)
    step = Batch(np.ones((5, 3), np.float32), np.ones((5, 2), np.float32),
                 np.arange(5, dtype=np.float32), np.ones((5, 3), np.float32),
                 np.zeros(5, np.float32))  # fmt: skip
    buffer = replay.add(buffer, step)
    path = tmp_path / CHECKPOINT
    checkpoint.save(path, CONFIG, {"replay": checkpoint.pack_buffer(buffer)})
    with np.load(path, allow_pickle=False) as data:
        assert max(data[name].size for name in data.files if name != checkpoint.META) == 15
    restored = checkpoint.unpack_buffer(checkpoint.load(path, CONFIG, {})["replay"])
    assert restored.capacity == 100 and int(restored.count) == 5
    np.testing.assert_array_equal(restored.reward, buffer.reward)


def _buffer_of(capacity, rows):
    buffer = replay.init(capacity, 3, 2)
    step = Batch(np.ones((rows, 3), np.float32), np.ones((rows, 2), np.float32),
                 np.arange(rows, dtype=np.float32), np.ones((rows, 3), np.float32),
                 np.zeros(rows, np.float32))  # fmt: skip
    return checkpoint.pack_buffer(replay.add(buffer, step))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"capacity": 10**12}, "capacity 1000000000000 where the run's config gives 100"),
        ({"count": 500, "cursor": 500}, "capacity 100 with count 500, cursor 500 and [5] rows"),
        ({"count": 5, "cursor": 7}, "capacity 100 with count 5, cursor 7 and [5] rows"),
        ({"rows": 200}, "capacity 100 with count 5, cursor 5 and [200] rows"),
    ],
    ids=["capacity", "count", "cursor", "rows"],
)
def test_a_buffer_whose_counters_and_rows_disagree_is_refused_before_it_is_unpacked(
    tmp_path, change, message
):
    """Each array of a buffer fits the template alone (its rows are free: a fresh buffer
    holds none), so a planted checkpoint could make ``unpack_buffer`` allocate a capacity
    of 10^12 or copy 200 rows into 100; the counters and rows are checked together."""
    packed = _buffer_of(100, 5)
    rows = change.pop("rows", None)
    if rows is not None:
        packed["arrays"] = {k: np.concatenate([a] * 40)[:rows] for k, a in packed["arrays"].items()}
    packed.update(change)
    path = tmp_path / CHECKPOINT
    checkpoint.save(path, CONFIG, {"replay": packed})
    template = {"replay": checkpoint.pack_buffer(replay.init(100, 3, 2))}
    with pytest.raises(ValueError) as err:
        checkpoint.load(path, CONFIG, template)
    assert f"cannot be restored: state.replay: a replay buffer of {message}" in str(err.value)
    assert str(err.value).endswith("delete it to restart the run from the beginning")


def test_a_wrapped_buffer_is_accepted_with_any_cursor():
    buffer = checkpoint.unpack_buffer(_buffer_of(8, 6))
    packed = checkpoint.pack_buffer(replay.add(buffer, replay.sample(buffer, jax.random.key(0), 5)))
    assert (packed["count"], packed["cursor"]) == (8, 3)  # 11 into 8 slots: stored whole
    assert packed["arrays"]["reward"].shape == (8,)
    template = {"replay": checkpoint.pack_buffer(replay.init(8, 3, 2))}
    assert checkpoint._check_buffers({"replay": packed}, template, "state") is None


def test_a_nan_in_a_network_is_refused_and_a_state_that_starts_infinite_may_stay_so(tmp_path):
    """A NaN weight would make every later update NaN without a word; an array the fresh
    state holds at ±inf (a running extremum) may hold it later too."""
    path = tmp_path / CHECKPOINT
    learner = get_learner("ddpg").init(jax.random.PRNGKey(0), SPEC, config_for("ddpg"))
    kernel = np.array(learner.actor_params["params"]["MLP_0"]["Dense_0"]["kernel"])
    planted = {"kernel": kernel.copy(), "extremum": np.array([1.0, np.inf])}
    planted["kernel"][1, 2] = np.nan
    checkpoint.save(path, CONFIG, planted)
    template = {"kernel": np.zeros_like(kernel), "extremum": np.array([-np.inf, -np.inf])}
    with pytest.raises(ValueError, match=r"state\.kernel: the file's float32 array of shape "
                       r"\(3, 400\) holds 1 NaN or infinite values where the run's state holds "
                       "finite ones"):  # fmt: skip
        checkpoint.load(path, CONFIG, template)
    checkpoint.save(path, CONFIG, {**planted, "kernel": kernel})
    restored = checkpoint.load(path, CONFIG, template)
    np.testing.assert_array_equal(restored["kernel"], kernel)
    np.testing.assert_array_equal(restored["extremum"], [1.0, np.inf])


# --- what is refused --------------------------------------------------------------------


def _chain_with_a_function():
    explorer = _explorer("polyrl", seed=0)
    explorer.chain._foo = lambda: 0
    return {"explorer": explorer}


def _cycle():
    items = []
    items.append(items)
    return {"items": items}


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (_chain_with_a_function, r"^state\.explorer\.chain\._foo: a function cannot be stored"),
        (lambda: {"blocks": [np.array([1, "a"], dtype=object)]},
         r"^state\.blocks\[0\]: an array of dtype object cannot be stored"),
        (lambda: {"counts": {1: 2}}, r"^state\.counts: dict key 1 is a int; .* str keys only"),
        (lambda: {"seen": {1, 2}}, r"^state\.seen: a set cannot be stored"),
        (lambda: {"key": jax.random.key(0)}, r"^state\.key: a jax array of dtype key<fry>"),
        (_cycle, r"^state\.items\[0\]: refers back to state\.items, which holds it"),
    ],
)  # fmt: skip
def test_what_cannot_be_stored_is_refused_by_path_and_nothing_is_written(tmp_path, build, message):
    with pytest.raises(ValueError, match=message):
        checkpoint.save(tmp_path / CHECKPOINT, CONFIG, build())
    assert not (tmp_path / CHECKPOINT).exists()


def test_a_file_of_another_type_than_the_template_is_refused(tmp_path):
    with pytest.raises(
        ValueError,
        match=r"^state\.explorer: the file holds a polyrl\.explore\.noise\.GaussianNoise where "
        r"the template holds a polyrl\.explore\.noise\.OrnsteinUhlenbeckNoise$",
    ):
        _round_trip({"explorer": _explorer("gaussian", 0)}, {"explorer": _explorer("ou", 0)})
    path = tmp_path / CHECKPOINT
    sac = get_learner("sac").init(jax.random.PRNGKey(0), SPEC, config_for("sac"))
    checkpoint.save(path, CONFIG, {"learner": sac})
    ddpg = get_learner("ddpg").init(jax.random.PRNGKey(0), SPEC, config_for("ddpg"))
    with pytest.raises(ValueError) as err:
        checkpoint.load(path, CONFIG, {"learner": ddpg})
    assert str(err.value) == (
        f"checkpoint {str(path)!r} cannot be restored: state.learner: the file holds a "
        "polyrl.agents.sac.SACState where the template holds a "
        "polyrl.agents.deterministic.DeterministicState; delete it to restart the run from "
        "the beginning"
    )


def test_a_learner_made_for_other_spaces_is_refused():
    state = get_learner("td3").init(jax.random.PRNGKey(0), SPEC, config_for("td3"))
    other = AgentSpec(obs_dim=4, action_dim=2, action_low=(-1.0, -1.0), action_high=(1.0, 1.0))
    template = get_learner("td3").init(jax.random.PRNGKey(0), other, config_for("td3"))
    # The first array the file holds for other spaces is refused, before the spec is reached.
    with pytest.raises(
        ValueError,
        match=r"^state\.actor_params\..*kernel: the file holds a float32 array of shape "
        r"\(3, 256\) where the run's state holds a float32 array of shape \(4, 256\)$",
    ):
        _round_trip(state, template)
    # Arrays that fit, a spec that differs (another action box): refused at the spec.
    wider = dataclasses.replace(SPEC, action_high=tuple(2 * h for h in SPEC.action_high))
    template = get_learner("td3").init(jax.random.PRNGKey(0), wider, config_for("td3"))
    with pytest.raises(
        ValueError, match=r"^state\.spec: the file's AgentSpec\(obs_dim=3, .* the template's "
    ):
        _round_trip(state, template)


@pytest.mark.parametrize(
    "skeleton",
    [
        {"type": "evil"},
        [1, 2],
        {"type": "array", "key": ["a0"]},
        {"type": "array", "key": "a9"},
        {"type": "list", "items": 3},
        {"type": "ref", "path": ["state"]},
        {"type": "float", "value": "1e400"},
        {"type": "generator", "bit_generator": "PCG64", "state": None, "seed_sequence": None},
        {"type": "seed_sequence", "entropy": "x", "spawn_key": None, "pool_size": 4,
         "n_children_spawned": 0},
    ],
)  # fmt: skip
def test_a_malformed_skeleton_is_a_value_error(skeleton):
    with pytest.raises(ValueError, match=r"^state: "):
        state_decoding.decode(skeleton, {"a0": np.zeros(2)}, None)


def test_no_file_is_no_checkpoint(tmp_path):
    assert checkpoint.load(tmp_path / CHECKPOINT, CONFIG, {}) is None


def test_a_checkpoint_of_another_config_is_refused_naming_the_difference(tmp_path):
    path = tmp_path / CHECKPOINT
    checkpoint.save(path, CONFIG, {"step": 1})
    other = {**CONFIG, "loop": {**CONFIG["loop"], "seed": 99}}
    with pytest.raises(ValueError, match=r"another configuration .*\(they differ in: loop\.seed\)"):
        checkpoint.load(path, other, {})


def _write_npz(path, **arrays):
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    path.write_bytes(buf.getvalue())


def _meta(obj):
    return np.frombuffer(json.dumps(obj).encode("utf-8"), np.uint8)


def test_other_formats_versions_and_damaged_files_are_refused_with_a_working_hint(tmp_path):
    path = tmp_path / CHECKPOINT
    _write_npz(path, a0=np.zeros(3))
    with pytest.raises(ValueError, match=r"is not a polyrl checkpoint \(it has no __meta__\)"):
        checkpoint.load(path, CONFIG, {})
    _write_npz(path, __meta__=_meta({"format": "other"}))
    with pytest.raises(ValueError, match=r"is not a polyrl checkpoint$"):
        checkpoint.load(path, CONFIG, {})
    _write_npz(path, __meta__=_meta({"format": "polyrl-checkpoint", "version": 3}))
    with pytest.raises(ValueError, match=r"has format version 3; this polyrl reads version 2$"):
        checkpoint.load(path, CONFIG, {})

    checkpoint.save(path, CONFIG, {"step": np.arange(1000)})
    good = path.read_bytes()
    text = json.dumps({"format": "polyrl-checkpoint", "version": 2, "x": math.nan})
    damaged = [good[: len(good) // 2], b"not a checkpoint at all", None]
    for data in damaged:
        if data is None:  # NaN in the JSON
            _write_npz(path, __meta__=np.frombuffer(text.encode(), np.uint8))
        else:
            path.write_bytes(data)
        with pytest.raises(ValueError) as err:
            checkpoint.load(path, CONFIG, {})
        message = str(err.value)
        assert message.startswith(f"checkpoint {str(path)!r} is corrupt (")
        assert message.endswith("; delete it to restart the run from the beginning")
        assert "\n" not in message and "--force" not in message
    path.unlink()  # the hint works: without the file, the run starts from the beginning
    assert checkpoint.load(path, CONFIG, {}) is None


# --- planted pickles --------------------------------------------------------------------


class _Plant:
    """Unpickling this runs a shell command that creates ``marker``."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {shlex.quote(str(self.marker))}",))


def _payload(marker) -> bytes:
    state = {"format": "polyrl-checkpoint", "version": 1, "config": CONFIG, "state": _Plant(marker)}
    return pickle.dumps(state)


def test_the_planted_payload_does_run_code_when_unpickled(tmp_path):
    marker = tmp_path / "ran"
    pickle.loads(_payload(marker))  # the attack the tests below defend against is real
    assert marker.exists()


def test_a_pickle_planted_as_the_checkpoint_is_never_unpickled(tmp_path):
    marker = tmp_path / "ran"
    path = tmp_path / CHECKPOINT
    array = {"type": "array", "key": "a0"}
    good_meta = _meta(
        {"format": "polyrl-checkpoint", "version": 2, "config": CONFIG, "state": array}
    )
    plants = {
        "a pickle file": lambda: path.write_bytes(_payload(marker)),
        "a pickled __meta__": lambda: np.savez(
            path, __meta__=np.array([_Plant(marker)], dtype=object), allow_pickle=True
        ),
        "a pickled array beside a good __meta__": lambda: np.savez(
            path, __meta__=good_meta, a0=np.array([_Plant(marker)], dtype=object), allow_pickle=True
        ),
    }
    for plant in plants.values():
        plant()
        with pytest.raises(ValueError, match=r"is corrupt \(ValueError: .*delete it to restart"):
            checkpoint.load(path, CONFIG, {})
        assert not marker.exists()


def test_a_legacy_pickled_checkpoint_is_refused_and_never_opened(tmp_path):
    marker = tmp_path / "ran"
    legacy = tmp_path / LEGACY_CHECKPOINT
    legacy.write_bytes(_payload(marker))
    with pytest.raises(ValueError) as err:
        checkpoint.load(tmp_path / CHECKPOINT, CONFIG, {})
    assert not marker.exists()
    assert str(err.value) == (
        f"{str(legacy)!r} is a pickled checkpoint of an older polyrl; checkpoints from before "
        "format version 2 cannot be resumed safely (reading one could run code), so it is not "
        "read: delete it to restart the run from the beginning"
    )
    checkpoint.save(tmp_path / CHECKPOINT, CONFIG, {"step": 3})  # a new one beside it wins
    assert checkpoint.load(tmp_path / CHECKPOINT, CONFIG, {}) == {"step": 3}
    assert not marker.exists()
