"""Loading an SB3 run's model.zip without running code from it.

SB3 stores some of a model's attributes in the ``data`` JSON of its zip as cloudpickle
(the policy class, the spaces, the schedule, the buffers' classes, the last
observations), and its ``load`` unpickles every such entry that ``custom_objects`` does
not replace. A planted entry would run code when the model is loaded. So polyrl replaces
every one: what a model needs it rebuilds from the run's own config.json (the agent's
policy class, the env's spaces; SB3's default buffer classes and schedule, which
``_setup_model`` sets again), and it empties the rest (last observations, episode-info
queues). A file with a serialized entry polyrl does not know is refused. The settings
SB3 allocates from at load (the buffer's size, the network's widths) are the run
config's own too, so a file cannot make loading allocate more than its run did.

The archive is checked before SB3 opens it (``polyrl.bounded_read``): only SB3's member
names, and each under a stated size. Its ``.pth`` members are torch tensors, which SB3
reads with ``weights_only=True``.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import gymnasium
from stable_baselines3.common.base_class import BaseAlgorithm

from polyrl.bounded_read import MiB, check_archive
from polyrl.envs.making import make_env
from polyrl.integrations.sb3_models import AGENTS
from polyrl.integrations.sb3_settings import sb3_arguments
from polyrl.settings import TrainConfig

DATA_CAP = 4 * MiB  # the data JSON is ~20 kB; its pickles are replaced, never read
TEXT_CAP = 64 * 1024  # _stable_baselines3_version and system_info.txt
# Tensors: every .pth together. A (400, 300) SAC on Humanoid, with its optimizers' state,
# is about 15 MB; 1 GiB holds networks some 60 times that size.
TENSORS_CAP = 1024 * MiB
_TEXT_MEMBERS = ("data", "_stable_baselines3_version", "system_info.txt")

# Serialized entries polyrl replaces with None: SB3 rebuilds these at setup (the buffer
# classes, from their defaults; the schedule, from learning_rate) or a loaded model does
# not use them (the last observations and episode statistics of training).
_EMPTIED = (
    "lr_schedule",
    "replay_buffer_class",
    "rollout_buffer_class",
    "_last_obs",
    "_last_episode_starts",
    "_last_original_obs",
    "ep_info_buffer",
    "ep_success_buffer",
)
# What SB3 allocates from at load (the replay buffer), taken from the run's config.
_SIZES = ("buffer_size", "batch_size")


def load_model(path: Path, config: TrainConfig) -> BaseAlgorithm:
    """The SB3 model at ``path``, of the run whose resolved config is ``config``, loaded
    without unpickling anything from the file.

    Raises:
        ValueError: one line naming the file, for a member SB3 never writes or one over its
            cap, a serialized entry polyrl does not rebuild, a network other than the
            config's, or tensors that do not fit it.
    """
    loop = config.loop
    data = _read_data(path)
    arguments = sb3_arguments(config).hyperparams
    net_arch = arguments["policy_kwargs"]["net_arch"]
    saved = data.get("policy_kwargs")
    if not isinstance(saved, dict) or saved.get("net_arch") != net_arch:
        raise ValueError(
            f"{path}: its policy_kwargs {saved!r} are not those of the run's config.json "
            f"(net_arch {net_arch}); it is not loaded"
        )
    env = make_env(loop.env, loop.env_kwargs, loop.wrappers)
    try:
        replaced = _replacements(loop.agent, env, arguments)
    finally:
        env.close()
    unknown = sorted(k for k, v in data.items() if _serialized(v) and k not in replaced)
    if unknown:
        raise ValueError(
            f"{path} holds serialized (pickled) entries polyrl does not rebuild: "
            f"{', '.join(unknown)}; unpickling them could run code, so it is not loaded"
        )
    try:
        return AGENTS[loop.agent].load(path, device="cpu", custom_objects=replaced)
    except (RuntimeError, KeyError, TypeError, ValueError) as err:
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise ValueError(f"{path} does not fit the run's {loop.agent} model: {first}") from None


def _read_data(path: Path) -> dict[str, Any]:
    """The model's data JSON, after the archive's members are checked."""
    caps = {name: (DATA_CAP if name == "data" else TEXT_CAP) for name in _TEXT_MEMBERS}
    check_archive(path, TENSORS_CAP, caps, _sb3_member)
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
    except (KeyError, ValueError, RecursionError, zipfile.BadZipFile) as err:
        raise ValueError(f"{path} has no readable data JSON ({err})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: its data JSON is not an object")
    return data


def _sb3_member(name: str) -> bool:
    """Whether SB3 writes a member of that name: its texts and flat .pth tensor files."""
    return name in _TEXT_MEMBERS or (name.endswith(".pth") and "/" not in name)


def _serialized(value: Any) -> bool:
    return isinstance(value, dict) and ":serialized:" in value


def _replacements(agent: str, env: gymnasium.Env, arguments: dict[str, Any]) -> dict[str, Any]:
    """Every entry SB3 would unpickle, rebuilt or emptied, and the sizes SB3 allocates
    from, as the run's config has them."""
    for name, space in (("observation", env.observation_space), ("action", env.action_space)):
        if not isinstance(space, gymnasium.spaces.Box):
            raise ValueError(f"the env's {name} space must be a Box, got {space}")
    cls = AGENTS[agent]
    sizes = {k: arguments[k] for k in _SIZES if k in arguments}
    replaced: dict[str, Any] = {name: None for name in _EMPTIED}
    replaced.update(sizes)
    replaced.update(
        policy_class=cls.policy_aliases["MlpPolicy"],
        observation_space=env.observation_space,
        action_space=env.action_space,
    )
    if "train_freq" in arguments:
        replaced["train_freq"] = arguments["train_freq"]  # a (k, "step") tuple; SB3 converts
    return replaced
