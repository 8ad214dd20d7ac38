"""The trained style classifier as a pytree, and its predictions as pure functions of it.

Inputs are physical feature windows ``(..., T, J, 12)`` (cm, 30 fps) of the model's skeleton; clips of
any length are split into windows of the training length (half-overlapping) and their logits averaged."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from ..core.batching import pad_frames, window_starts
from ..core.pytree import Info, bundle
from ..io.bundles import read_model, write_model
from ..nn.classifier import ClassifierConfig, StyleNet
from ..transfer.model import hide_root
from ..core.normalizer import Normalizer

__all__ = ["StyleClassifier", "DEFAULT_CLASSIFIER", "classifier_input", "window_outputs", "logits", "embedding", "probabilities", "clip_logits",
           "clip_embedding", "load", "init_params"]

DEFAULT_CLASSIFIER = Path(__file__).resolve().parents[1] / "data" / "models" / "style_classifier_bandai.msgpack"


@bundle("params", "feature_mean", "feature_std")
@dataclasses.dataclass(frozen=True)
class StyleClassifier:
    """``labels``: the style names, in logit order (static); ``window``: the training window length."""

    config: ClassifierConfig
    params: dict
    feature_mean: jax.Array | np.ndarray
    feature_std: jax.Array | np.ndarray
    labels: tuple[str, ...]
    window: int = 64
    info: Info = Info()

    def __post_init__(self):
        object.__setattr__(self, "labels", tuple(self.labels))
        if not isinstance(self.info, Info):
            object.__setattr__(self, "info", Info(self.info))

    @property
    def feature_norm(self) -> Normalizer:
        """The hip-hidden features' normalisation (``feature_mean``, ``feature_std``)."""
        return Normalizer(self.feature_mean, self.feature_std)

    def save(self, path) -> None:
        """``path`` (.msgpack parameters) and ``path.json`` (configuration, statistics, labels, window, card)."""
        write_model(path, "style_classifier", self.params, config=self.config,
                    arrays={"feature_mean": self.feature_mean, "feature_std": self.feature_std},
                    settings={"labels": list(self.labels), "window": self.window}, info=self.info)


def classifier_input(model: StyleClassifier, features):
    """Physical features ``(..., T, J, 12)`` → the network's input ``(..., T, J·12)``: hip hidden, normalised."""
    f = jnp.asarray(features)
    if f.ndim < 3 or f.shape[-1] != 12:
        raise ValueError(f"the style classifier takes features (..., T, J, 12), got {f.shape}")
    x = model.feature_norm.normalize(hide_root(f))
    return x.reshape(x.shape[:-2] + (-1,))


def _net_apply(model, x, **kw):
    lead = x.shape[:-2]
    out = StyleNet(model.config).apply({"params": model.params}, x.reshape((-1,) + x.shape[-2:]), **kw)
    return out.reshape(lead + out.shape[1:])


# logits, embedding and probabilities compile themselves (one program per shape; inlined under an outer jit):
# eagerly, op by op, the bundled classifier took 18 ms a window instead of 1.3 ms.
@jax.jit
def logits(model: StyleClassifier, features):
    """Physical feature windows ``(..., T, J, 12)`` → class logits ``(..., classes)``."""
    return _net_apply(model, classifier_input(model, features))


@jax.jit
def embedding(model: StyleClassifier, features):
    """The penultimate features ``(..., embedding)`` (what style FMD compares)."""
    return _net_apply(model, classifier_input(model, features), embed_only=True)


@jax.jit
def probabilities(model: StyleClassifier, features):
    """Physical feature windows ``(..., T, J, 12)`` → class probabilities ``(..., classes)`` (softmax)."""
    return jax.nn.softmax(logits(model, features), axis=-1)


@jax.jit
def window_outputs(model, w):
    """Logits and embeddings of a batch of windows ``(B, T, J, 12)`` (one compiled program per shape)."""
    return logits(model, w), embedding(model, w)


def _clip_windows(model: StyleClassifier, features) -> np.ndarray:
    f = np.asarray(features, np.float32)
    J = len(model.feature_mean)
    if f.ndim != 3 or f.shape[1:] != (J, 12) or len(f) == 0:
        raise ValueError(f"the style classifier takes a clip's features (F, {J}, 12) with at least one frame, "
                         f"got {f.shape}")
    T = model.window
    f = pad_frames(f, max(len(f), T), axis=0)
    return np.stack([f[s : s + T] for s in window_starts(len(f), T)])


def clip_logits(model: StyleClassifier, features) -> np.ndarray:
    """A clip of any length ``(F, J, 12)`` → logits ``(classes,)``, the mean over its windows."""
    lg, _ = window_outputs(model, _clip_windows(model, features))
    return np.asarray(lg).mean(axis=0)


def clip_embedding(model: StyleClassifier, features) -> np.ndarray:
    """A clip → its embedding ``(embedding,)``, the mean over its windows."""
    _, e = window_outputs(model, _clip_windows(model, features))
    return np.asarray(e).mean(axis=0)


def init_params(cfg: ClassifierConfig, joints: int, frames: int, rng=None):
    """Freshly initialised parameters for ``joints`` joints and windows of ``frames``."""
    return StyleNet(cfg).init({"params": jax.random.PRNGKey(0) if rng is None else rng},
                              jnp.zeros((1, frames, 12 * joints)))["params"]


def load(path=None, step=None) -> StyleClassifier:
    """A training workdir (latest checkpoint or ``step``), a ``.msgpack`` file, or the bundled default."""
    stored = read_model(DEFAULT_CLASSIFIER if path is None else path, "style_classifier", step)
    cfg = ClassifierConfig(**stored.config)
    mean, window = stored.array("feature_mean"), stored.setting("window")
    params, step = stored.params(jax.eval_shape(lambda: init_params(cfg, len(mean), window)))
    info = stored.info if step is None else {"step": step, "workdir": str(stored.path)}
    return StyleClassifier(cfg, params, mean, stored.array("feature_std"), tuple(stored.setting("labels")), window, info)
