"""The trained manifold as a pytree, and the paper's operations as pure functions of it.

:class:`ManifoldModel` holds the network's parameters, the normalisation statistics and the skeleton's
bone offsets (leaves) with the configuration, profile, window length and inference rules (static). Every
function takes raw (unnormalised) arrays in physical units (cm, rad, 30 fps):

* motion features ``x (..., T, 12·J)``, the network's 12·J vector per frame (``(..., T, J, 12)`` as
  :class:`~jaxcontact.representation.clip.Clip` holds them is accepted too); outputs are ``(..., T, 12·J)``;
* hip signals ``h (..., T, 3)``; latents ``z (..., *latent_shape(T))``.

:func:`encode` gives the posterior (μ, log σ²), :func:`decode` the features of ``D(z, h)``,
:func:`sample` decodes z ~ N(0, I), :func:`project` is ``D(E(x).μ, h)`` and :func:`animate` reconstructs
joint positions. All of them can be jitted, vmapped and differentiated with the model as an argument.
"""

from __future__ import annotations

import dataclasses
from functools import partial
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from ..core.bodyparts import body_graph, main_children
from ..core.profiles import get_profile
from ..core.pytree import Info, bundle
from ..core.skeleton import Skeleton, forward_kinematics
from ..core.rules import InferenceRules
from ..io.bundles import read_model, write_model
from ..io.storage import skeleton_from_json, skeleton_to_json
from ..nn.manifold import Manifold, ManifoldConfig, latent_shape
from ..representation.features import encode as encode_features
from ..representation.footlock import HALF_LIFE, RADIUS_CM, leg_chains, lock_feet
from ..representation.features import joint_index
from ..representation.reconstruct import decode as reconstruct_decode
from ..core.normalizer import Normalizer

__all__ = ["DEFAULT_MANIFOLD", "ManifoldModel", "encode", "decode", "sample", "project", "animate",
           "animate_and_encode", "animation_features", "animation_encoding", "flat",
           "per_joint", "load", "init_params", "param_template"]

DEFAULT_MANIFOLD = Path(__file__).resolve().parents[1] / "data" / "models" / "manifold_bandai.msgpack"


@bundle("params", "feature_mean", "feature_std", "hip_std", "skeleton")
@dataclasses.dataclass(frozen=True)
class ManifoldModel:
    """A trained manifold with its statistics and skeleton.

    Attributes:
        config: the network's configuration (static).
        params: its parameters.
        feature_mean, feature_std: ``(J, 12)`` normalisation of the features; hip_std ``(3,)``.
        skeleton: the skeleton reconstruction uses (its offsets are a leaf).
        profile: the skeleton profile's name (static).
        info: metadata (model card, provenance; static).
        window: the training window length in frames (static).
        rules: the :class:`~jaxcontact.InferenceRules` this model is reconstructed by (static; its file's; the
            paper's by default; a shipped model records how its rules were chosen in ``info``).
    """

    config: ManifoldConfig
    params: dict
    feature_mean: jax.Array | np.ndarray
    feature_std: jax.Array | np.ndarray
    hip_std: jax.Array | np.ndarray
    skeleton: Skeleton
    profile: str
    info: Info = Info()
    window: int = 64
    rules: InferenceRules = InferenceRules()

    def __post_init__(self):
        if not isinstance(self.info, Info):
            object.__setattr__(self, "info", Info(self.info))
        if not isinstance(self.rules, InferenceRules):
            raise TypeError(f"rules must be an InferenceRules, got {type(self.rules).__name__}")

    @property
    def feature_norm(self) -> Normalizer:
        """The features' normalisation (``feature_mean``, ``feature_std``)."""
        return Normalizer(self.feature_mean, self.feature_std)

    @property
    def num_joints(self) -> int:
        return len(self.skeleton.names)

    @property
    def net(self) -> Manifold:
        return Manifold(self.config, 12 * self.num_joints)

    def latent_shape(self, frames: int) -> tuple[int, int]:
        return latent_shape(self.config, frames)

    def main_children(self) -> tuple[int, ...]:
        return main_children(self.skeleton, body_graph(self.skeleton, get_profile(self.profile)))

    def feet(self) -> tuple[int, int, int, int]:
        return get_profile(self.profile).foot_indices(self.skeleton)

    # thin wrappers over the module's pure functions
    def encode(self, x, h=None):
        return encode(self, x, h)

    def decode(self, z, h):
        return decode(self, z, h)

    def sample(self, h, n: int, rng):
        return sample(self, h, n, rng)

    def project(self, x, h):
        return project(self, x, h)

    def animate(self, x, h, start_pos=None, start_yaw=None, rules=None):
        return animate(self, x, h, start_pos, start_yaw, rules=rules)

    def with_rules(self, rules: InferenceRules) -> "ManifoldModel":
        """This model reconstructing by ``rules``."""
        if not isinstance(rules, InferenceRules):
            raise TypeError(f"rules must be an InferenceRules, got {type(rules).__name__}")
        return dataclasses.replace(self, rules=rules)

    def project_clip(self, features, hip):
        from .clips import project_clip

        return project_clip(self, features, hip)

    def sample_clip(self, hip, n: int, rng):
        from .clips import sample_clip

        return sample_clip(self, hip, n, rng)

    def save(self, path, dtype: str = "float32") -> None:
        """``path`` (.msgpack parameters, float32 or bfloat16) and ``path.json`` (everything else; the inference rules among it)."""
        write_model(path, "manifold", self.params, config=self.config, dtype=dtype,
                    arrays={"feature_mean": self.feature_mean, "feature_std": self.feature_std, "hip_std": self.hip_std},
                    settings={"profile": self.profile, "skeleton": skeleton_to_json(self.skeleton), "window": self.window,
                              "rules": self.rules.to_dict()},
                    info=self.info)


# ------------------------------------------------------------------------------ layouts


def flat(model: ManifoldModel, x):
    """Features as the network's ``(..., T, 12·J)`` vectors (from ``(..., T, J, 12)`` or already flat)."""
    x = jnp.asarray(x)
    J = model.num_joints
    if x.ndim >= 3 and x.shape[-2:] == (J, 12):
        x = x.reshape(x.shape[:-2] + (12 * J,))
    if x.ndim >= 2 and x.shape[-1] == 12 * J:
        if x.shape[-2] == 0:
            raise ValueError(f"features must have at least one frame, got {x.shape}")
        return x
    raise ValueError(f"features must be (..., T, {12 * J}) or (..., T, {J}, 12) for this {J}-joint manifold, "
                     f"got {x.shape}")


def per_joint(model: ManifoldModel, x):
    """Features as ``(..., T, J, 12)`` (from either layout)."""
    x = flat(model, x)
    return x.reshape(x.shape[:-1] + (model.num_joints, 12))


def _batched(fn, *arrays, core):
    """Call ``fn`` on arrays whose last ``core[i]`` axes are one example, with every leading axis folded into
    one batch axis (added when absent); the outputs get the leading axes back."""
    lead = arrays[0].shape[: arrays[0].ndim - core[0]]
    flat_in = [a.reshape((-1,) + a.shape[a.ndim - c:]) for a, c in zip(arrays, core)]
    out = fn(*flat_in)
    return jax.tree_util.tree_map(lambda o: o.reshape(lead + o.shape[1:]), out)


def _check_hip(h, frames=None):
    if h.ndim < 2 or h.shape[-1] != 3 or h.shape[-2] == 0:
        raise ValueError(f"hip signals must be (..., T, 3) with at least one frame, got {h.shape}")
    if frames is not None and h.shape[-2] != frames:
        raise ValueError(f"the hip signal has {h.shape[-2]} frames but the features have {frames}")


# ------------------------------------------------------------------------------ the operations
# encode, decode, sample and project compile themselves (one program per model configuration and shapes): called
# eagerly, op by op, the bundled manifold's encoder took 0.1 s a call instead of 5 ms; under an outer jit, vmap or
# grad they are inlined as before.


@jax.jit
def encode(model: ManifoldModel, x, h=None):
    """Raw features ``(..., T, 12·J)`` (and the hip, used only when the config says so) → the posterior
    ``(mu, logvar)``, each ``(..., *latent_shape(T))``."""
    x = flat(model, x)
    f = model.feature_norm.normalize(x.reshape(x.shape[:-1] + (model.num_joints, 12)))
    f = f.reshape(x.shape)
    if h is None:
        h = jnp.zeros(x.shape[:-1] + (3,), f.dtype)
    h = jnp.asarray(h)
    _check_hip(h, x.shape[-2])
    h = h / model.hip_std
    apply = lambda a, b: model.net.apply({"params": model.params}, a, b, method=Manifold.encode)  # noqa: E731
    return _batched(apply, f, jnp.broadcast_to(h, f.shape[:-1] + (3,)), core=(2, 2))


@jax.jit
def decode(model: ManifoldModel, z, h):
    """A latent ``z (..., *latent_shape(T))`` and a raw hip signal ``h (..., T, 3)`` → raw features
    ``(..., T, 12·J)``."""
    h = jnp.asarray(h)
    _check_hip(h)
    z = jnp.asarray(z)
    apply = lambda a, b: model.net.apply({"params": model.params}, a, b, method=Manifold.decode)  # noqa: E731
    y = _batched(apply, z, h / model.hip_std, core=(2, 2))
    J = model.num_joints
    y = model.feature_norm.denormalize(y.reshape(y.shape[:-1] + (J, 12)))
    return y.reshape(y.shape[:-2] + (12 * J,))


@partial(jax.jit, static_argnames=("n",))
def sample(model: ManifoldModel, h, n: int, rng):
    """``n`` motions per hip trajectory, z ~ N(0, I): ``h (T, 3)`` → ``(n, T, 12·J)``; ``h (B, T, 3)`` →
    ``(B, n, T, 12·J)``."""
    h = jnp.asarray(h)
    _check_hip(h)
    single = h.ndim == 2
    hb = h[None] if single else h
    B, T = hb.shape[:2]
    z = jax.random.normal(rng, (B, n) + model.latent_shape(T), hb.dtype)
    hh = jnp.broadcast_to(hb[:, None], (B, n, T, 3))
    out = decode(model, z, hh)
    return out[0] if single else out


@jax.jit
def project(model: ManifoldModel, x, h):
    """Onto the manifold: ``decode(encode(x, h).mu, h)``, raw features ``(..., T, 12·J)``."""
    mu, _ = encode(model, x, h)
    return decode(model, mu, h)


def _reconstructed(model: ManifoldModel, x, h, start_pos, start_yaw, rules):
    """:func:`jaxcontact.representation.reconstruct.decode` of features (either layout) and hip by ``rules``
    (None: the model's own): ``(local rotations, root positions, global positions)``."""
    rules = model.rules if rules is None else rules
    f = per_joint(model, x)
    lead = f.shape[:-3]
    sp = jnp.zeros(lead + (3,), f.dtype) if start_pos is None else start_pos
    sy = jnp.zeros(lead, f.dtype) if start_yaw is None else start_yaw
    return reconstruct_decode(f, h, model.skeleton.offsets, sp, sy, parents=model.skeleton.parents,
                              main_child=model.main_children(), rules=rules)


def lock(model: ManifoldModel, lq, root, contacts, half_life: float = HALF_LIFE, radius: float | None = RADIUS_CM):
    """:func:`jaxcontact.representation.footlock.lock_feet` on a reconstruction of this model's skeleton:
    ``contacts (..., T, 2)`` (left, right), ``radius`` in cm → ``(local rotations, global positions)``."""
    t = jnp.broadcast_to(jnp.asarray(model.skeleton.offsets, lq.dtype), lq.shape[:-1] + (3,)).at[..., 0, :].set(root)
    return lock_feet(lq, t, contacts, parents=model.skeleton.parents, legs=leg_chains(model.skeleton, model.feet()),
                     half_life=float(half_life), radius=None if radius is None else float(radius))


def animate_and_encode(model: ManifoldModel, x, h, *, rules=None, lock_contacts=None,
                       half_life: float = HALF_LIFE, radius: float | None = RADIUS_CM):
    """``(positions, features)`` of one reconstruction: what :func:`animate` and
    :func:`animation_features` give, without reconstructing twice. ``lock_contacts (..., T, 2)`` (or a
    function of the unlocked animation's global positions that gives them): the feet locked on those
    contacts after reconstruction (:func:`lock` with ``half_life`` and ``radius``, an IK
    post-process, not the paper's)."""
    gp, enc = _animated(model, x, h, rules, lock_contacts, half_life, radius)
    return gp, enc.features


def _animated(model, x, h, rules, lock_contacts=None, half_life=HALF_LIFE, radius=RADIUS_CM):
    lq, root, gp = _reconstructed(model, x, h, None, None, rules)
    if callable(lock_contacts):  # contacts worked out from the unlocked animation's positions
        lock_contacts = lock_contacts(gp)
    if lock_contacts is not None:
        lq = lock(model, lq, root, lock_contacts, half_life, radius)[0]
    t = jnp.broadcast_to(jnp.asarray(model.skeleton.offsets, lq.dtype), lq.shape[:-1] + (3,))
    gq, gp = forward_kinematics(model.skeleton.parents, lq, t.at[..., 0, :].set(root))  # the rotations too
    return gp, encode_features(gq, gp, joint_index(model.skeleton, get_profile(model.profile)))


def animation_encoding(model: ManifoldModel, x, h, *, rules=None):
    """The whole :class:`~jaxcontact.representation.features.Encoded` of the animation that ``x`` and ``h``
    reconstruct to (features, the hip signal re-estimated from the animated body, root, headings, floor),
    encoded the way the data are; :func:`animation_features` is its ``features``."""
    return _animated(model, x, h, rules)[1]


def animation_features(model: ManifoldModel, x, h, *, rules=None):
    """The 12·J features ``(..., T, J, 12)`` of the animation that features ``x`` and hip ``h`` reconstruct
    to, encoded the way the data are (:func:`jaxcontact.representation.features.encode`: floor, facing
    direction and velocities measured on the animated joints): what a classifier of the saved animation
    sees, rather than the decoded features, which velocity-based reconstruction does not follow exactly."""
    return animate_and_encode(model, x, h, rules=rules)[1]


def animate(model: ManifoldModel, x, h, start_pos=None, start_yaw=None, *, rules=None, lock_contacts=None):
    """Features (either layout) and hip → global joint positions ``(..., T, J, 3)`` in cm with the floor at
    y = 0 (the start defaults to the origin facing +Z; ``rules``, an :class:`~jaxcontact.InferenceRules`, None:
    the model's own; ``lock_contacts``: see :func:`animate_and_encode`)."""
    lq, root, gp = _reconstructed(model, x, h, start_pos, start_yaw, rules)
    return gp if lock_contacts is None else lock(model, lq, root, lock_contacts)[1]


# ------------------------------------------------------------------------------ storage


@partial(jax.jit, static_argnames=("cfg", "joints", "frames"))
def _init(rng, *, cfg: ManifoldConfig, joints: int, frames: int):
    net = Manifold(cfg, 12 * joints)
    return net.init({"params": rng}, jnp.zeros((1, frames, 12 * joints)), jnp.zeros((1, frames, 3)))["params"]


def init_params(cfg: ManifoldConfig, joints: int, rng=None, frames: int = 8):
    """Freshly initialised parameters (jitted: one compiled program, not one per layer)."""
    return _init(jax.random.PRNGKey(0) if rng is None else rng, cfg=cfg, joints=joints, frames=frames)


def param_template(cfg: ManifoldConfig, joints: int):
    """The parameters' structure, shapes and dtypes (nothing computed): what loading fills in."""
    return jax.eval_shape(lambda: init_params(cfg, joints))


def load(path=None, step=None) -> ManifoldModel:
    """A training workdir (its latest checkpoint, or that of ``step``), a ``.msgpack`` file, or the
    bundled default (trained on Bandai-Namco, CC BY-NC 4.0) when ``path`` is None."""
    stored = read_model(DEFAULT_MANIFOLD if path is None else path, "manifold", step)
    cfg = ManifoldConfig(**stored.config)
    skel = skeleton_from_json(stored.setting("skeleton"))
    params, step = stored.params(param_template(cfg, len(skel.names)))
    info = stored.info if step is None else {"step": step, **stored.info}
    window = stored.setting("data_config")["window"] if stored.is_workdir else stored.setting("window", 64)
    rules = InferenceRules(**stored.setting("rules", {}))
    return ManifoldModel(cfg, params, stored.array("feature_mean"), stored.array("feature_std"), stored.array("hip_std"),
                         skel, stored.setting("profile"), info, window, rules)
