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
from ..io.bundles import read_model, write_model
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
        write_model(path, "contact_net", self.params, config=self.config, arrays={"hip_std": self.hip_std},
                    info=self.info)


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
    stored = read_model(DEFAULT_MODEL if path is None else path, "contact_net")
    cfg = config_from_json(stored.config)
    params, step = stored.params(param_template(cfg))
    info = stored.info if step is None else {"profile": stored.setting("profile", None), "step": step, **stored.info}
    return ContactModel(cfg, params, stored.array("hip_std"), info)
