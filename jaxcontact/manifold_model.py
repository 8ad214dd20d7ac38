"""Training, using and evaluating the CVAE motion manifold.

:class:`ManifoldModel` bundles a trained manifold with what it needs around it (normalisation
statistics, the skeleton for reconstruction) and exposes the paper's operations as pure, jit-able
functions of arrays in physical units (cm, rad, 30 fps):

* ``encode(features) -> (mu, logvar)``,
* ``decode(z, hip) -> features``,
* ``sample(hip, n, rng) -> features`` with z ~ N(0, I),
* ``project(features, hip) -> features`` = decode(encode(features).mu, hip),
* ``animate(features, hip, start_pos, start_yaw, mode)`` → global joint positions (velocity-based
  reconstruction by default).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from . import datasets as D
from .bodyparts import body_graph, main_children
from .contacts import feature_contacts, foot_contacts
from .features import integrate_hip
from .metrics import contact_precision_recall, fmd_velocity, foot_skating
from .models.manifold import CONFIGS, Manifold, ManifoldConfig, kl_divergence, reparameterize
from .profiles import get_profile
from .reconstruct import decode as reconstruct_decode
from .skeleton import Skeleton
from . import rotations as rot
from .train import TrainConfig, fit, restore_params

__all__ = ["DEFAULT_MANIFOLD", "ManifoldTrainConfig", "PRESETS", "ManifoldModel", "train_manifold",
           "evaluate_manifold", "load_manifold", "manifold_loss", "integrated_velocity_error",
           "foot_contact_error", "velocity_self_drift"]

DEFAULT_MANIFOLD = Path(__file__).resolve().parent / "data" / "models" / "manifold_bandai.msgpack"


@dataclasses.dataclass(frozen=True)
class ManifoldTrainConfig:
    """``random_offsets``: train on windows starting at any frame of the training clips (about 27×
    more distinct windows than the stride grid on Bandai), not only on the dataset's window table.
    ``validation_fraction``: hold this fraction of the training takes out of training as a ``val``
    split (:meth:`WindowDataset.with_validation` with ``validation_seed``), for choices made after
    training (a checkpoint, a reconstruction setting) without touching the test takes."""

    model: ManifoldConfig
    train: TrainConfig
    data: D.DatasetConfig = D.DatasetConfig()
    random_offsets: bool = True
    validation_fraction: float = 0.0
    validation_seed: int = 1


PRESETS = {
    # the paper: AdamW lr 1e-4, weight decay 1e-2; batch 128 (MLD's VAE default, ASSUMED)
    "paper": ManifoldTrainConfig(CONFIGS["paper"], TrainConfig(steps=100000, batch_size=128, learning_rate=1e-4,
                                                               weight_decay=1e-2, checkpoint_every=1000, log_every=100)),
    # this machine: the paper's lr of 1e-4 converges far too slowly at this size
    "cpu": ManifoldTrainConfig(CONFIGS["cpu"], TrainConfig(steps=10000, batch_size=32, learning_rate=1e-3,
                                                           weight_decay=1e-2, warmup_steps=300, clip_norm=1.0,
                                                           checkpoint_every=500, log_every=50),
                               validation_fraction=0.1),
    "tiny": ManifoldTrainConfig(CONFIGS["tiny"], TrainConfig(steps=50, batch_size=8, learning_rate=1e-3,
                                                             weight_decay=1e-2, warmup_steps=0, clip_norm=1.0,
                                                             checkpoint_every=25, log_every=5),
                                D.DatasetConfig(window=32, stride=16)),
}


def _smooth_l1(x, delta):
    a = jnp.abs(x)
    return jnp.where(a < delta, 0.5 * a * a / delta, a - 0.5 * delta)


def integrated_velocity_error(pred, target, hip, feature_mean, feature_std, hip_std):
    """The drift that velocity-based reconstruction of ``pred`` accumulates against ``target``.

    ``pred``, ``target``: normalised features ``(B, T, 12·J)``; ``hip``: the normalised hip ``(B, T, 3)``
    both share. Velocity-based reconstruction places joint j at frame t at
    ``R(0) p_j(0) + Σ_{s<t} R(s) v_j(s)`` (plus the root, the same for both), with R(s) the heading that
    integrating the hip gives; the difference of the two placements is returned ``(B, T, J, 3)`` in
    units of each joint's position std (world axes of the window's first frame).
    """
    mean = jnp.asarray(feature_mean)
    std = jnp.asarray(feature_std)
    J = mean.shape[0]
    B, T = pred.shape[:2]
    err = (pred - target).reshape(B, T, J, 12) * std  # physical units; the mean cancels
    _, yaw = integrate_hip(hip * jnp.asarray(hip_std))
    return _velocity_placement(err, rot.from_yaw(yaw)[..., None, :]) / std[:, 0:3]


def _velocity_placement(f, ry):
    """``R(0) p_j(0) + Σ_{s<t} R(s) v_j(s)`` for physical features ``f`` ``(B, T, J, 12)`` and headings
    ``ry`` ``(B, T, 1, 4)``: where velocity-based reconstruction places each joint, before the root."""
    first = rot.rotate(ry[:, :1], f[:, :1, :, 0:3])  # (B, 1, J, 3)
    steps = rot.rotate(ry[:, :-1], f[:, :-1, :, 3:6])  # (B, T-1, J, 3)
    return first + jnp.concatenate([jnp.zeros_like(first), jnp.cumsum(steps, axis=1)], axis=1)


def velocity_self_drift(pred, hip, feature_mean, feature_std, hip_std):
    """How far velocity-based reconstruction of ``pred`` ends from ``pred``'s own decoded positions.

    ``pred``: normalised features ``(B, T, 12·J)``; ``hip``: the normalised hip ``(B, T, 3)`` it was
    decoded with. With x_t and R(t) the root position and heading that integrating the hip gives,
    joint j is decoded at ``x_t + R(t) p_j(t)`` and reconstructed at ``x_0 + R(0) p_j(0) + Σ_{s<t} R(s)
    v_j(s)``; the second minus the first is returned ``(B, T, J, 3)`` in units of each joint's position
    std (world axes of the window's first frame; 0 at frame 0 and for features of real motion).
    """
    mean = jnp.asarray(feature_mean)
    std = jnp.asarray(feature_std)
    J = mean.shape[0]
    B, T = pred.shape[:2]
    f = pred.reshape(B, T, J, 12) * std + mean  # physical units
    root, yaw = integrate_hip(hip * jnp.asarray(hip_std))
    ry = rot.from_yaw(yaw)[..., None, :]  # (B, T, 1, 4)
    decoded = root[:, :, None, :] + rot.rotate(ry, f[..., 0:3])  # (B, T, J, 3)
    placed = root[:, :1, None, :] + _velocity_placement(f, ry)
    return (placed - decoded) / std[:, 0:3]


def foot_contact_error(pred, target, feature_mean, feature_std, feet, eps_v):
    """Mean over batch, frames and the ``feet`` joints of ``mask · Σ_xyz (v̂ / σ)²`` / 3, with v̂ the
    decoded velocity (features 3:6) of each foot joint, σ its std, and ``mask`` the frames where the
    data's same joint moves less than ``eps_v`` (squared cm per frame, the contact rule's limit).
    ``pred``, ``target``: normalised features ``(B, T, 12·J)``."""
    mean = jnp.asarray(feature_mean)
    std = jnp.asarray(feature_std)
    J = mean.shape[0]
    B, T = pred.shape[:2]
    f = jnp.asarray(feet)
    vd = (target.reshape(B, T, J, 12)[..., f, 3:6] * std[f, 3:6]) + mean[f, 3:6]
    still = jnp.sum(vd * vd, axis=-1) < eps_v  # (B, T, F)
    vp = (pred.reshape(B, T, J, 12)[..., f, 3:6] * std[f, 3:6] + mean[f, 3:6]) / std[f, 3:6]
    return jnp.mean(still * jnp.mean(vp * vp, axis=-1))


def manifold_loss(net: Manifold, cfg: ManifoldConfig, stats=None, feet=None, eps_v=None):
    """β-VAE loss on normalised arrays: mean smooth-L1 reconstruction + β · KL, the KL reduced as
    ``cfg.kl_reduction`` says (mean over all latent elements, or summed per example and averaged), plus
    ``cfg.velocity_integral_weight`` × the mean smooth-L1 of :func:`integrated_velocity_error`.

    ``stats``: ``(feature_mean (J, 12), feature_std (J, 12), hip_std (3,))``, needed for the
    integrated-velocity term (reported as ``velocity_drift``); ``feet`` (foot joint indices) and
    ``eps_v`` with them for the foot-contact term (:func:`foot_contact_error`, ``cfg.foot_contact_weight``,
    reported as ``foot_contact``). A term with weight 0 is not computed.

    With ``cfg.prior_fraction`` > 0 the last ``round(prior_fraction · B)`` rows of the batch are decoded
    from z ~ N(0, I) with their own hip: they are left out of the reconstruction and KL terms, their
    drift term is :func:`velocity_self_drift` (the batch's drift is the row-weighted mean of both, and
    ``prior_self_drift`` reports theirs), and the foot-contact term covers all rows.
    """
    if cfg.velocity_integral_weight > 0 and stats is None:
        raise ValueError("velocity_integral_weight > 0 needs the normalisation stats (feature mean, std, hip std)")
    if cfg.foot_contact_weight > 0 and (stats is None or feet is None or eps_v is None):
        raise ValueError("foot_contact_weight > 0 needs the normalisation stats, the foot joints and eps_v")

    def loss_fn(params, batch, rng):
        x, h = batch["x"], batch["h"]
        B = x.shape[0]
        n_prior = int(round(cfg.prior_fraction * B))  # static: the batch shape is
        if n_prior >= B:
            raise ValueError(f"prior_fraction {cfg.prior_fraction} leaves no posterior rows in a batch of {B}")
        # without prior rows the keys are those of the runs recorded before prior rows existed
        k_z, k_drop, k_prior = jax.random.split(rng, 3) if n_prior else (*jax.random.split(rng), None)
        n_post = B - n_prior
        xp = x[:n_post]
        mu, logvar = net.apply({"params": params}, xp, h[:n_post], deterministic=False, rngs={"dropout": k_drop},
                               method=Manifold.encode)
        z = reparameterize(k_z, mu, logvar)
        if n_prior:
            z = jnp.concatenate([z, jax.random.normal(k_prior, (n_prior,) + z.shape[1:], z.dtype)], axis=0)
        y = net.apply({"params": params}, z, h, deterministic=False, rngs={"dropout": k_drop}, method=Manifold.decode)
        yp = y[:n_post]
        rec = jnp.mean(_smooth_l1(yp - xp, cfg.smooth_l1_delta))
        kl_el = kl_divergence(mu, logvar)
        kl = jnp.mean(kl_el)
        penalty = kl if cfg.kl_reduction == "mean" else jnp.mean(jnp.sum(kl_el.reshape(len(kl_el), -1), axis=-1))
        loss = rec + cfg.beta * penalty
        aux = {"reconstruction": rec, "kl": kl}
        if cfg.velocity_integral_weight > 0:
            drift = jnp.mean(_smooth_l1(integrated_velocity_error(yp, xp, h[:n_post], *stats), cfg.smooth_l1_delta))
            if n_prior:  # prior rows have no data to drift from: their own decoded positions instead
                own = jnp.mean(_smooth_l1(velocity_self_drift(y[n_post:], h[n_post:], *stats), cfg.smooth_l1_delta))
                aux["prior_self_drift"] = own
                drift = (n_post * drift + n_prior * own) / B
            loss = loss + cfg.velocity_integral_weight * drift
            aux["velocity_drift"] = drift
        if cfg.foot_contact_weight > 0:
            fc = foot_contact_error(y, x, stats[0], stats[1], feet, eps_v)
            loss = loss + cfg.foot_contact_weight * fc
            aux["foot_contact"] = fc
        return loss, aux

    return loss_fn


@dataclasses.dataclass(frozen=True)
class ManifoldModel:
    """A trained manifold with its statistics and skeleton (see the module docstring)."""

    config: ManifoldConfig
    params: dict
    feature_mean: np.ndarray  # (J, 12)
    feature_std: np.ndarray  # (J, 12)
    hip_std: np.ndarray  # (3,)
    skeleton: Skeleton
    profile: str
    info: dict = dataclasses.field(default_factory=dict)
    window: int = 64  # the training window length (frames)
    # the velocity-mode drift gain this model is reconstructed with by default (0: the paper's rule);
    # a shipped model records how it was chosen in ``info["drift_gain_selection"]``
    drift_gain: float = 0.0

    def __post_init__(self):
        if not 0.0 <= float(self.drift_gain) <= 1.0:
            raise ValueError(f"drift_gain must be in [0, 1], got {self.drift_gain}")

    @property
    def net(self) -> Manifold:
        return Manifold(self.config, int(np.prod(self.feature_mean.shape)))

    @property
    def num_joints(self) -> int:
        return self.feature_mean.shape[0]

    def _x(self, features):
        f = (jnp.asarray(features) - self.feature_mean) / self.feature_std
        return f.reshape(f.shape[:-2] + (-1,))

    def _h(self, hip):
        return jnp.asarray(hip) / self.hip_std

    def encode(self, features, hip=None):
        """``(B, T, J, 12)`` → ``(mu, logvar)`` (the hip is used only when the config says so)."""
        h = self._h(hip) if hip is not None else jnp.zeros(jnp.shape(features)[:-2] + (3,))
        return self.net.apply({"params": self.params}, self._x(features), h, method=Manifold.encode)

    def decode(self, z, hip):
        """Latent ``z`` and hip ``(B, T, 3)`` → features ``(B, T, J, 12)``."""
        y = self.net.apply({"params": self.params}, z, self._h(hip), method=Manifold.decode)
        y = y.reshape(y.shape[:-1] + (self.num_joints, 12))
        return y * self.feature_std + self.feature_mean

    def latent_shape(self, frames: int):
        return self.net.latent_shape(frames)

    def sample(self, hip, n: int, rng):
        """``n`` motions per hip trajectory ``(T, 3)`` or ``(B, T, 3)`` → ``(n, T, J, 12)`` / ``(B, n, T, J, 12)``."""
        hip = jnp.asarray(hip)
        single = hip.ndim == 2
        hb = hip[None] if single else hip
        B, T = hb.shape[:2]
        z = jax.random.normal(rng, (B, n) + self.latent_shape(T), hb.dtype)
        hh = jnp.broadcast_to(hb[:, None], (B, n, T, 3)).reshape(B * n, T, 3)
        out = self.decode(z.reshape((B * n,) + z.shape[2:]), hh).reshape((B, n, T, self.num_joints, 12))
        return out[0] if single else out

    def project(self, features, hip):
        """Onto the manifold: decode(encode(features).mu, hip)."""
        mu, _ = self.encode(features, hip)
        return self.decode(mu, hip)

    def main_children(self):
        return main_children(self.skeleton, body_graph(self.skeleton, get_profile(self.profile)))

    # ------------------------------------------------------- whole clips of any length
    def _starts(self, F):
        T = self.window
        if F <= T:
            return [0]
        starts = list(range(0, F - T + 1, T // 2))
        if starts[-1] != F - T:
            starts.append(F - T)
        return starts

    def _blend(self, F, pieces):
        """Cross-fade overlapping windows ``[(start, (..., T, J, 12))]`` into ``(..., F, J, 12)``."""
        T = self.window
        ramp = np.minimum(np.arange(1, T + 1), np.arange(T, 0, -1)).astype(np.float32)
        acc = None
        wsum = np.zeros(F, np.float32)
        for s, x in pieces:
            x = np.asarray(x)
            n = min(T, F - s)
            if acc is None:
                acc = np.zeros(x.shape[:-3] + (F,) + x.shape[-2:], np.float32)
            acc[..., s : s + n, :, :] += x[..., :n, :, :] * ramp[:n, None, None]
            wsum[s : s + n] += ramp[:n]
        return acc / wsum[:, None, None]

    def _padded(self, a, F):
        from .skeleton import pad_frames

        return pad_frames(np.asarray(a), max(F, self.window), axis=0)

    def project_clip(self, features, hip):
        """Project a clip of any length ``(F, J, 12)``, ``(F, 3)``: overlapping training-length windows
        (half overlap), cross-faded."""
        F = np.shape(hip)[0]
        f, h = self._padded(features, F), self._padded(hip, F)
        T = self.window
        fn = jax.jit(lambda a, b: self.project(a[None], b[None])[0])
        return self._blend(F, [(s, fn(f[s : s + T], h[s : s + T])) for s in self._starts(F)])

    def sample_clip(self, hip, n, rng):
        """``n`` motions ``(n, F, J, 12)`` following a hip trajectory of any length; each sample keeps
        one latent along the clip (a per-frame latent is drawn for the whole clip)."""
        F = np.shape(hip)[0]
        h = self._padded(hip, F)
        T = self.window
        if self.config.variant == "frame":
            z = jax.random.normal(rng, (n,) + self.latent_shape(len(h)))
        else:
            z = jax.random.normal(rng, (n,) + self.latent_shape(T))
        fn = jax.jit(lambda zz, b: self.decode(zz, jnp.broadcast_to(b[None], (n,) + b.shape)))
        pieces = []
        for s in self._starts(F):
            zz = z[:, s : s + T] if self.config.variant == "frame" else z
            pieces.append((s, fn(zz, h[s : s + T])))
        return self._blend(F, pieces)

    def animate(self, features, hip, start_pos=None, start_yaw=None, mode: str = "velocity", drift_gain=None):
        """Features ``(..., T, J, 12)`` and hip → global joint positions ``(..., T, J, 3)`` in cm with the
        floor at y = 0 (the start defaults to the origin facing +Z; ``drift_gain`` None: the model's)."""
        drift_gain = self.drift_gain if drift_gain is None else drift_gain
        features = jnp.asarray(features)
        lead = features.shape[:-3]
        sp = jnp.zeros(lead + (3,)) if start_pos is None else start_pos
        sy = jnp.zeros(lead) if start_yaw is None else start_yaw
        _, _, gp = reconstruct_decode(features, hip, self.skeleton.offsets, sp, sy, parents=self.skeleton.parents,
                                      main_child=self.main_children(), mode=mode, drift_gain=drift_gain)
        return gp

    # --------------------------------------------------------------- storage
    def save(self, path, dtype="float32") -> None:
        """``path`` (.msgpack parameters, float32 or bfloat16) and ``path.json`` (everything else)."""
        from flax import serialization

        from .bvh import _atomic_write

        cast = jnp.bfloat16 if dtype == "bfloat16" else jnp.float32
        params = jax.tree_util.tree_map(lambda a: np.asarray(jnp.asarray(a, cast)), jax.device_get(self.params))
        path = Path(path)
        _atomic_write(path, serialization.to_bytes(params))
        meta = {"model": "manifold", "model_config": dataclasses.asdict(self.config), "dtype": dtype,
                "feature_mean": self.feature_mean.tolist(), "feature_std": self.feature_std.tolist(),
                "hip_std": np.asarray(self.hip_std).tolist(), "profile": self.profile,
                "skeleton": _skeleton_json(self.skeleton), "info": self.info, "window": self.window,
                "drift_gain": float(self.drift_gain)}
        _atomic_write(path.with_suffix(".json"), json.dumps(meta).encode())


def _skeleton_json(s: Skeleton):
    return {"names": list(s.names), "parents": list(s.parents), "offsets": np.asarray(s.offsets).tolist()}


def _skeleton_from(d) -> Skeleton:
    return Skeleton(tuple(d["names"]), tuple(d["parents"]), np.asarray(d["offsets"], np.float32))


def _template(cfg: ManifoldConfig, J: int):
    net = Manifold(cfg, 12 * J)
    return net.init({"params": jax.random.PRNGKey(0)}, jnp.zeros((1, 8, 12 * J)), jnp.zeros((1, 8, 3)))["params"]


def load_manifold(path=None, step=None) -> ManifoldModel:
    """A training workdir (its latest checkpoint, or that of ``step``), a ``.msgpack`` file, or the
    bundled default."""
    from flax import serialization

    if path is None and not DEFAULT_MANIFOLD.is_file():
        raise FileNotFoundError("this version bundles no trained manifold yet: pass --checkpoint with a "
                                "train-manifold workdir or a .msgpack file")
    path = Path(path) if path is not None else DEFAULT_MANIFOLD
    if path.is_dir():
        meta = json.loads((path / "config.json").read_text())
        if meta.get("model") != "manifold":
            raise ValueError(f"{path} holds a {meta.get('model')!r} model, not a manifold")
        cfg = ManifoldConfig(**meta["model_config"])
        skel = _skeleton_from(meta["skeleton"])
        params, step = restore_params(path, _template(cfg, len(skel.names)), step)
        info = {"step": step, "workdir": str(path)}
        if "validation" in meta:
            info["validation"] = meta["validation"]
        window = meta["data_config"]["window"]
    else:
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no manifold here (a training workdir or a .msgpack file)")
        if step is not None:
            raise ValueError(f"{path}: a .msgpack file holds one set of weights; step applies to training workdirs")
        meta = json.loads(path.with_suffix(".json").read_text())
        cfg = ManifoldConfig(**meta["model_config"])
        skel = _skeleton_from(meta["skeleton"])
        params = serialization.from_bytes(_template(cfg, len(skel.names)), path.read_bytes())
        params = jax.tree_util.tree_map(lambda a: np.asarray(a, np.float32), params)
        info = meta.get("info", {})
        window = meta.get("window", 64)
    return ManifoldModel(cfg, params, np.asarray(meta["feature_mean"], np.float32),
                         np.asarray(meta["feature_std"], np.float32), np.asarray(meta["hip_std"], np.float32),
                         skel, meta["profile"], info, window, float(meta.get("drift_gain", 0.0)))


def train_manifold(ds: D.WindowDataset, workdir, cfg: ManifoldTrainConfig, resume=False, callback=None,
                   stop_after=None, data_args=None) -> ManifoldModel:
    """Train the manifold on the training windows of ``ds`` (β-VAE); with ``cfg.validation_fraction``
    the validation takes are left out (evaluate them with ``ds.with_validation(...)`` and split ``val``)."""
    ds = ds.with_validation(cfg.validation_fraction, cfg.validation_seed)
    starts = ds.window_starts("train") if cfg.random_offsets else ds.windows[ds.window_ids("train")]
    if len(starts) == 0:
        raise ValueError("the dataset has no training windows")
    J = len(ds.skeleton.names)
    mean, std = ds.stats.feature_mean, ds.stats.feature_std
    hip_std = ds.stats.hip_std
    feet = tuple(ds.skeleton.index(n) for n in get_profile(ds.profile).foot_joints)
    net = Manifold(cfg.model, 12 * J)
    T = cfg.data.window

    def init(rng):
        return net.init({"params": rng}, jnp.zeros((1, T, 12 * J)), jnp.zeros((1, T, 3)))["params"]

    def get_batch(idx):
        b = ds.gather(starts[idx])
        x = ((b["features"] - mean) / std).reshape(len(idx), T, 12 * J).astype(np.float32)
        return {"x": x, "h": (b["hip"] / hip_std).astype(np.float32)}

    run_config = {"model": "manifold", "model_config": dataclasses.asdict(cfg.model),
                  "data_config": dataclasses.asdict(cfg.data), "feature_mean": mean.tolist(),
                  "feature_std": std.tolist(), "hip_std": hip_std.tolist(), "profile": ds.profile,
                  "skeleton": _skeleton_json(ds.skeleton), "train_windows": int(len(starts)),
                  "random_offsets": cfg.random_offsets,
                  "validation": {"fraction": cfg.validation_fraction, "seed": cfg.validation_seed,
                                 "clips": int(len(ds.clip_ids("val")))},
                  "data": data_args or {}}
    params, last = fit(workdir=workdir, init_params=init, loss_fn=manifold_loss(net, cfg.model, (mean, std, hip_std), feet, ds.config.eps_v), get_batch=get_batch,
                       num_examples=len(starts), config=cfg.train, run_config=run_config, resume=resume,
                       callback=callback, stop_after=stop_after)
    return ManifoldModel(cfg.model, params, np.asarray(mean), np.asarray(std), np.asarray(hip_std), ds.skeleton,
                         ds.profile, {"last_metrics": last}, cfg.data.window)


def _velocities(gp, hip):
    """Per-frame joint displacement t → t+1 in the root frame of t (as the features define it)."""
    _, yaw = integrate_hip(hip)
    d = jnp.diff(gp, axis=-3)
    d = jnp.concatenate([d, d[..., -1:, :, :]], axis=-3)
    return rot.inv_rotate(rot.from_yaw(yaw)[..., None, :], d)


def evaluate_manifold(model: ManifoldModel, ds: D.WindowDataset, split="test", samples=20, mode="velocity",
                      seed=0, batch=16, max_windows=None, drift_gain=None) -> dict:
    """Sample ``samples`` motions per held-out hip trajectory (window) with z ~ N(0, I), reconstruct
    them and compare with the clip that gave the hip (see the README for the metric definitions).
    ``drift_gain`` None: the model's own."""
    drift_gain = float(model.drift_gain if drift_gain is None else drift_gain)
    ids = ds.window_ids(split)
    if max_windows is not None:
        ids = ids[:max_windows]
    if len(ids) == 0:
        raise ValueError(f"no windows in split {split!r}")
    prof = get_profile(model.profile)
    feet = tuple(model.skeleton.index(n) for n in prof.foot_joints)
    cfg = ds.config

    @jax.jit
    def run(features, hip, rng):
        B, T = hip.shape[:2]
        real_gp = model.animate(features, hip, mode=mode, drift_gain=drift_gain)
        mu, _ = model.encode(features, hip)
        rec_gp = model.animate(model.decode(mu, hip), hip, mode=mode, drift_gain=drift_gain)
        smp = model.sample(hip, samples, rng)  # (B, n, T, J, 12)
        hh = jnp.broadcast_to(hip[:, None], (B, samples, T, 3))
        smp_gp = model.animate(smp, hh, mode=mode, drift_gain=drift_gain)
        return real_gp, rec_gp, smp_gp, feature_contacts(smp, feet, cfg.eps_v, cfg.eps_h)

    rng = jax.random.PRNGKey(seed)
    pred_c, ref_c, proj_c, feat_c = [], [], [], []
    fv_s, fv_d, rec_err, div = [], [], [], []
    vel_s, vel_d = [], []
    for k in range(0, len(ids), batch):
        chunk = ids[k : k + batch]
        b = ds.batch(chunk)
        n_valid = len(chunk)
        if n_valid < batch:  # pad to a fixed batch so run() compiles once
            b = {key: np.concatenate([v, np.repeat(v[-1:], batch - n_valid, 0)]) for key, v in b.items()}
        real_gp, rec_gp, smp_gp, fc = (np.asarray(a)[:n_valid]
                                       for a in run(b["features"], b["hip"], jax.random.fold_in(rng, k)))
        ref = b["contacts"][:n_valid].astype(bool)
        sc = np.asarray(foot_contacts(smp_gp, feet, cfg.eps_v, cfg.eps_h))
        pc = np.asarray(foot_contacts(rec_gp, feet, cfg.eps_v, cfg.eps_h))
        for i in range(n_valid):
            for s in range(samples):
                pred_c.append(sc[i, s])
                feat_c.append(fc[i, s])
                ref_c.append(ref[i])
            proj_c.append(pc[i])
            fv_d.append(foot_skating(real_gp[i][:, list(feet)]))
            fv_s.extend(foot_skating(smp_gp[i, s][:, list(feet)]) for s in range(samples))
            rec_err.append(np.linalg.norm(rec_gp[i] - real_gp[i], axis=-1).mean())
            # diversity: mean pairwise distance between samples of one hip (all joints and frames)
            g = smp_gp[i].reshape(samples, -1, 3)
            dsum = [np.linalg.norm(g[a] - g[c], axis=-1).mean() for a in range(samples) for c in range(a + 1, samples)]
            div.append(np.mean(dsum) if dsum else 0.0)
        hip = b["hip"][:n_valid]
        vel_d.append(np.asarray(b["features"][:n_valid, ..., 3:6]).reshape(-1, model.num_joints, 3))
        vs = np.asarray(_velocities(jnp.asarray(smp_gp), jnp.broadcast_to(hip[:, None], smp_gp.shape[:3] + (3,))))
        vel_s.append(vs.reshape(-1, model.num_joints, 3))
    counts = contact_precision_recall(pred_c, ref_c)
    proj = contact_precision_recall(proj_c, ref_c[::samples])
    feat = contact_precision_recall(feat_c, ref_c)
    vd, vsm = np.concatenate(vel_d), np.concatenate(vel_s)
    return {
        "contact_precision": counts.precision, "contact_recall": counts.recall,
        "fmd_vel": fmd_velocity(vsm, vd), "foot_skating": float(np.mean(fv_s)), "foot_skating_data": float(np.mean(fv_d)),
        "reconstruction_cm": float(np.mean(rec_err)),
        "projection_contact_precision": proj.precision, "projection_contact_recall": proj.recall,
        "sample_diversity_cm": float(np.mean(div)),
        "feature_contact_precision": feat.precision, "feature_contact_recall": feat.recall,
        "windows": int(len(ids)), "samples": samples, "mode": mode, "drift_gain": drift_gain, "split": split,
        "events": counts.reference // samples if samples else 0,
    }
