"""The trained f_δ as a pytree, and the pure functions that use it.

:class:`ContactModel` holds the network's parameters and the hip std it normalises by (leaves) and its
configuration and metadata (static), so it is an ordinary argument of jitted, vmapped and differentiated
functions. Every function takes the *raw* hip signal ``h (..., T, 3)`` (v_x, v_z in cm per frame, ω_y in
radians per frame, 30 fps) as :func:`jaxcontact.encode_motion` gives it:

* :func:`logits`: the network's pre-activations ``(..., T, 2)``, left leg first;
* :func:`hard_probability`: the paper's output, HardSigmoid of the logits (exactly 0 or 1 beyond
  |logit| = 3, so its gradient is 0 on most frames of a trained model);
* :func:`probability`: the smooth contact probability σ(2·logit/3) f_δ was trained through (the same
  0.5 crossing, a non-zero gradient everywhere): use it in losses and in the Eq. 6 solve;
* :func:`predict`: the contact states, HardSigmoid > 0.5 (equivalently logit > 0).
"""

from __future__ import annotations

import dataclasses
from functools import partial
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from ..core.pytree import Info, bundle
from ..io.storage import load_bundle, save_bundle
from ..nn.contact_net import ContactNet, ContactNetConfig, hard_sigmoid, smooth_sigmoid

__all__ = ["ContactModel", "DEFAULT_MODEL", "logits", "hard_probability", "probability", "predict", "load",
           "init_params", "param_template", "config_from_json"]

DEFAULT_MODEL = Path(__file__).resolve().parents[1] / "data" / "models" / "fdelta_bandai.msgpack"


@bundle("params", "hip_std")
@dataclasses.dataclass(frozen=True)
class ContactModel:
    """A trained f_δ: configuration (static), parameters and the hip std it normalises by (leaves),
    and ``info`` (static metadata: profile, model card, provenance)."""

    config: ContactNetConfig
    params: dict
    hip_std: jax.Array | np.ndarray
    info: Info = Info()

    def __post_init__(self):
        if not isinstance(self.info, Info):
            object.__setattr__(self, "info", Info(self.info))

    def logits(self, hip):
        return logits(self, hip)

    def hard_probability(self, hip):
        return hard_probability(self, hip)

    def probability(self, hip):
        return probability(self, hip)

    def predict(self, hip):
        return predict(self, hip)

    def save(self, path) -> None:
        """Write ``path`` (.msgpack parameters) and ``path.json`` (config, hip std, info), atomically."""
        meta = {"model": "contact_net", "config": dataclasses.asdict(self.config),
                "hip_std": np.asarray(self.hip_std).tolist(), "info": self.info.to_dict()}
        save_bundle(path, self.params, meta)


# logits, hard_probability, probability and predict compile themselves (one program per shape; inlined under an
# outer jit, vmap or grad): eagerly, op by op, predict on a 195-frame walk took 18 ms a call instead of 0.4 ms.
@jax.jit
def logits(model: ContactModel, hip):
    """Raw hip signals ``(..., T, 3)`` → pre-activations ``(..., T, 2)`` (left, right)."""
    h = jnp.asarray(hip)
    if h.ndim < 2 or h.shape[-1] != 3 or h.shape[-2] == 0:
        raise ValueError(f"f_δ takes hip signals of shape (..., T, 3) with at least one frame, got {h.shape}")
    return ContactNet(model.config).apply({"params": model.params}, h / jnp.asarray(model.hip_std, h.dtype))


@jax.jit
def hard_probability(model: ContactModel, hip):
    """The paper's contact probability: HardSigmoid of the logits, ``(..., T, 2)``."""
    return hard_sigmoid(logits(model, hip))


@jax.jit
def probability(model: ContactModel, hip):
    """The smooth contact probability σ(2·logit/3) ``(..., T, 2)``, differentiable everywhere."""
    return smooth_sigmoid(logits(model, hip))


@jax.jit
def predict(model: ContactModel, hip):
    """Contact states ``(..., T, 2)`` as booleans: the paper's HardSigmoid output above 0.5."""
    return logits(model, hip) > 0


def config_from_json(d: dict) -> ContactNetConfig:
    return ContactNetConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()})


@partial(jax.jit, static_argnames=("cfg", "frames"))
def _init(rng, *, cfg: ContactNetConfig, frames: int):
    return ContactNet(cfg).init(rng, jnp.zeros((1, frames, 3)))["params"]


def init_params(cfg: ContactNetConfig, rng=None, frames: int = 16):
    """Freshly initialised parameters (jitted: one compiled program)."""
    return _init(jax.random.PRNGKey(0) if rng is None else rng, cfg=cfg, frames=frames)


def param_template(cfg: ContactNetConfig):
    """The parameters' structure, shapes and dtypes (nothing computed): what loading fills in."""
    return jax.eval_shape(lambda: init_params(cfg))


def load(path=None) -> ContactModel:
    """A trained f_δ: a training workdir (its latest checkpoint), a bundled ``.msgpack`` file, or the
    package's default (trained on Bandai-Namco, CC BY-NC 4.0) when ``path`` is None."""
    from ..training import restore_params, workdir_config

    path = Path(path) if path is not None else DEFAULT_MODEL
    if path.is_dir():
        meta = workdir_config(path, "contact_net")
        cfg = config_from_json(meta["model_config"])
        params, step = restore_params(path, param_template(cfg))
        return ContactModel(cfg, params, np.asarray(meta["hip_std"], np.float32),
                            {"profile": meta.get("profile"), "step": step, "workdir": str(path)})
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no f_δ model here (a training workdir or a .msgpack file)")
    from ..io.storage import bundle_metadata, expect_model

    meta = bundle_metadata(path)
    expect_model(meta, path, "contact_net")
    if "config" not in meta:
        raise ValueError(f"{path}: its metadata has no f_δ configuration ('config')")
    cfg = config_from_json(meta["config"])
    params, meta = load_bundle(path, param_template(cfg))
    return ContactModel(cfg, params, np.asarray(meta["hip_std"], np.float32), meta.get("info", {}))
