"""Registering the polyrl gymnasium ids on import: light, complete and idempotent."""

import importlib
import subprocess
import sys
import warnings

import gymnasium

import polyrl
from polyrl.envs import MAZE_ID, SPARSE_TASKS, register_envs
from polyrl.envs.registration import GATHER_TASKS

POLYRL_IDS = [MAZE_ID, *SPARSE_TASKS, *GATHER_TASKS]


def test_import_polyrl_registers_every_polyrl_id():
    for env_id in POLYRL_IDS:
        assert env_id in gymnasium.registry, env_id
    names = ("Hopper", "HalfCheetah", "Ant", "Swimmer", "Walker2d")
    assert sorted(SPARSE_TASKS) == sorted(f"polyrl/Sparse{name}-v0" for name in names)


def test_import_polyrl_imports_neither_mujoco_nor_the_env_modules():
    code = (
        "import sys, polyrl; "
        "heavy = [m for m in ('mujoco', 'polyrl.envs.maze', 'polyrl.envs.sparse', "
        "'polyrl.envs.gather') "
        "if m in sys.modules]; print(heavy)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_registering_again_or_reloading_neither_warns_nor_fails():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        register_envs()
        importlib.reload(polyrl)
    for env_id in POLYRL_IDS:
        assert env_id in gymnasium.registry


def test_sparse_ids_take_the_episode_length_of_their_base_task():
    for env_id, (_, base_id) in SPARSE_TASKS.items():
        assert gymnasium.spec(env_id).max_episode_steps == gymnasium.spec(base_id).max_episode_steps
    assert gymnasium.spec(MAZE_ID).max_episode_steps == 1000
    for env_id in GATHER_TASKS:  # VIME's SwimmerGather path length
        assert gymnasium.spec(env_id).max_episode_steps == 500
