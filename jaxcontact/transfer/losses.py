"""The generator's training loss, the paper's Eqs. 1–5 (spec §3.2), on the manifold's normalised units.

With G(a, b, c) the motion whose style comes from a, contact timing from b and trajectory from c, and
(H, z) the generator's hip and latent, the motion is D(z, H) (the frozen manifold decoder):

* L_rec = ‖G_ccc − M_c‖₁ + ‖G_sss − M_s‖₁
* L_cyc = ‖G(M_c, G_scc, G_scc) − M_c‖₁ + ‖G(G_scc, M_s, M_s) − M_s‖₁
* L_tj = ‖H_scc − h_c‖² + α_tj ‖proj(H_ssc) − proj(h_c)‖², α_tj = 0.2
* L_ctt = ‖f_δ(H_scc) − f_δ(h_c)‖² + ‖f_δ(H_ssc) − f_δ(h_s)‖² (the smooth f_δ output: the HardSigmoid's
  gradient is zero wherever it saturates)
* L_style = ‖g(E(G_scc)) − g(E(M_s))‖², g(F) = FᵀF / L the Gram matrix of the frozen encoder's μ (L tokens)
* L = L_rec + 0.5 (L_cyc + L_style + L_tj + L_ctt)

A departure, off by default (``LossWeights.foot`` = 0, as in the paper, which has no such term and argues
against constraining foot velocity, supplement §3.3.1, because it also carries style): a foot-sliding
term L_foot on G_scc, the motion the style experiment evaluates. With p the global positions of the four
foot joints of the animated G_scc (cm) and h those joints' heights in the animated content M_c, whose
contact timing G_scc is asked to keep, L_foot is the mean over frames and joints of
w · ‖p_xz(t+1) − p_xz(t)‖, w = clamp(2 − 2^(h̄/2.5 cm), 0, 1) with h̄ the mean height over the two frames: the
foot-skating measure Fv (``metrics.foot_skating``) with its height weights taken from the content rather
than from the output, so that lifting the output's feet does not lower it (weighted by the larger of the
output's and the content's weights instead, 400 steps from the bundled generator lifted its feet about 2.7 cm
off the floor on stance frames, under Fv's 2.5 cm, and Fv fell to 0.17 × the data's;
``experiments/results/transfer/README.md``).

A second departure, off by default (``LossWeights.latent`` = 0): a latent term L_z = ‖z_ccc − μ(M_c)‖² +
‖z_sss − μ(M_s)‖² (means over elements, no gradient into μ, the frozen encoder's posterior mean with the
motion's own hip), which keeps the generator's z where the encoder puts real motions: decoded along the
content's own hip, the bundled generator's z skates more than the encoder's μ of a real motion does.

A third departure, off by default (``LossWeights.latent_self`` = 0): a self-consistency term L_zs =
‖z_scc − μ(G_scc)‖² (mean over elements, no gradient into μ), G_scc's latent against the frozen encoder's
posterior mean of the motion it decodes to (with H_scc as its hip): it asks for a z that the encoder would
give back for its own motion, without pulling it towards the content's or the style's.

ASSUMED where the paper is silent: the norms are means over elements; motion terms on the normalised
12·J features, hip terms on the normalised hip; proj(·) is the ground path that integrating the hip gives
from the origin, x and z in units of ``LossWeights.path_unit_cm`` (10 cm) and the heading in radians (in
metres the term was about 1 % of the loss and the generator took the path from the contact code instead of
z_tj: on validation pairs after 1,000 steps, the contact experiment's path was 61 cm from the content's); G(·, G_scc, G_scc) takes the contact code
of the decoded G_scc and the trajectory code of H_scc. Both G_scc and G_ssc are built every step (the
paper alternates the contact source; L_tj and L_ctt need both).
"""

from __future__ import annotations

import dataclasses
import functools

import jax
import jax.numpy as jnp

from ..fdelta import model as fdm
from ..representation.features import foot_slide, integrate_hip
from .model import TransferModel, contact_code, decode_motion, encode_mean, generate, style_codes, trajectory_code

__all__ = ["LossWeights", "foot_slide", "gram", "ground_path", "style_loss", "transfer_loss", "l1", "l2"]

# The loss calls the generator and the decoder six times, each graph encoder three times and f_δ four times, on
# the same shapes. Called through these compiled functions, each is traced once per compile of the training
# step instead of at every call: tracing and lowering the ``cpu`` step took 7-8 s instead of 14 s here, with
# the same loss and gradient and the same run time per step (2.07-2.09 s; its XLA compile, about 50 s, varied
# as much as it changed).
_style_codes, _contact_code, _trajectory_code = jax.jit(style_codes), jax.jit(contact_code), jax.jit(trajectory_code)
_generate, _decode_motion = jax.jit(generate), jax.jit(decode_motion)
_probability = jax.jit(fdm.probability)


@dataclasses.dataclass(frozen=True)
class LossWeights:
    """The paper's weights (α = 0.5 for every term after L_rec, α_tj = 0.2). ``hip_rec``: weight of
    ‖H_ccc − h_c‖₁ + ‖H_sss − h_s‖₁ added to L_rec (the spec's optional term; 0 in the paper).
    ``path_unit_cm``: the length unit of proj(·) in L_tj (ASSUMED; the paper does not give it). ``foot``: weight
    of the foot-sliding term L_foot, ``latent`` of the latent term L_z, ``latent_self`` of the self-consistency
    term L_zs (departures: the paper has none of them; 0 leaves a term out of the loss). ``style_labels``:
    ``(label, weight)`` pairs weighting L_style on the pairs whose style motion has that label (a departure;
    the pairs of the other labels weigh 1, and empty is the paper's loss)."""

    cyc: float = 0.5
    style: float = 0.5
    tj: float = 0.5
    ctt: float = 0.5
    alpha_tj: float = 0.2
    hip_rec: float = 0.0
    path_unit_cm: float = 10.0
    foot: float = 0.0
    latent: float = 0.0
    latent_self: float = 0.0
    style_labels: tuple[tuple[str, float], ...] = ()

    def __post_init__(self):  # from JSON the pairs come back as lists
        object.__setattr__(self, "style_labels", tuple((str(k), float(w)) for k, w in self.style_labels))


def l1(a, b):
    return jnp.mean(jnp.abs(a - b))


def l2(a, b):
    return jnp.mean((a - b) ** 2)


def _cat(*trees):
    """Pytrees of arrays with the same structure → one, their leaves concatenated along the batch axis."""
    return jax.tree_util.tree_map(lambda *a: jnp.concatenate(a, axis=0), *trees)


def _split(tree, n: int):
    """The inverse of :func:`_cat` for ``n`` equal parts: a list of ``n`` pytrees."""
    leaves, treedef = jax.tree_util.tree_flatten(tree)
    parts = [jnp.split(a, n, axis=0) for a in leaves]
    return [jax.tree_util.tree_unflatten(treedef, [p[i] for p in parts]) for i in range(n)]


def gram(F):
    """``F (..., L, W)`` → ``FᵀF / L`` ``(..., W, W)``."""
    return jnp.einsum("...lw,...lv->...wv", F, F) / F.shape[-2]


def ground_path(hip_raw, unit_cm: float = 10.0):
    """proj(h): ``(x, z)`` in units of ``unit_cm`` and the heading in radians along a raw hip ``(B, T, 3)``
    from the origin."""
    pos, yaw = integrate_hip(hip_raw)
    return jnp.stack([pos[..., 0] / unit_cm, pos[..., 2] / unit_cm, yaw], axis=-1)


def _run(fn, model, *inputs, stack: bool = False):
    """``[fn(model, a) for a in inputs]``; with ``stack``, one call on the inputs stacked along the batch."""
    if not stack:
        return [fn(model, a) for a in inputs]
    return _split(fn(model, _cat(*inputs)), len(inputs))


def style_loss(model: TransferModel, generated, target, *, stack: bool = False, pair_weights=None):
    """L_style between two batches of normalised motions ``(B, T, J, 12)`` (``stack``: one encoder call on both).
    ``pair_weights (B,)``: each pair's squared Gram difference weighted by it (the mean over the batch of
    w · ‖·‖², so weights of 1 give the paper's term)."""
    mu_generated, mu_target = _run(encode_mean, model, generated, target, stack=stack)
    per_pair = jnp.mean((gram(mu_generated) - gram(mu_target)) ** 2, axis=(-2, -1))
    return jnp.mean(per_pair if pair_weights is None else pair_weights * per_pair)


def transfer_loss(weights: LossWeights = LossWeights(), *, stack: bool = False):
    """``loss_fn(params, batch, rng, frozen) -> (loss, aux)`` for the shared training loop: ``frozen`` is a
    :class:`TransferModel` whose ``params`` the loop's ``params`` replace (so only the generator gets
    gradients); ``batch`` holds normalised ``x_c, h_c, x_s, h_s`` (features ``(B, T, J, 12)``, hip ``(B, T, 3)``)
    and, where L_style is weighted by label, ``w_style (B,)``.

    ``stack``: run each network once per round on its inputs stacked along the batch (the four motions
    G_ccc, G_sss, G_scc, G_ssc together, then the two cycles; each encoder on the content and the style
    together; f_δ on its four hips at once) instead of once per input. None of the networks mixes the samples
    of a batch, so the loss and its gradient are the same to float rounding. XLA then compiles one copy of
    each network per round instead of one per call: the ``tiny`` training step compiled in 18-20 s instead of
    49 s with the test suite's compile flags. On a 2-core CPU the unstacked calls run side by side and the
    stacked step is slower (``cpu-residual``, batch 16, the two steps interleaved in one process: 2.27 against
    1.71 s per step, medians of 12), so the training configurations leave it off and ``tiny`` (tests and smoke
    runs) turns it on (``TransferTrainConfig.stack_motions``)."""

    run = functools.partial(_run, stack=stack)

    def loss_fn(params, batch, rng, frozen: TransferModel):
        model = dataclasses.replace(frozen, params=params)
        x_c, h_c, x_s, h_s = batch["x_c"], batch["h_c"], batch["x_s"], batch["h_s"]
        keys = iter(jax.random.split(rng, 8)) if model.config.dropout > 0 else iter([None] * 8)
        hip_std = model.manifold.hip_std

        zs_c, zs_s = run(_style_codes, model, x_c, x_s)
        zct_c, zct_s = run(_contact_code, model, x_c, x_s)
        ztj_c, ztj_s = run(_trajectory_code, model, h_c, h_s)

        def generate_and_decode(model, codes):  # codes: (zs, zct, ztj, h_tj), h_tj the hip ztj was made from
            zs, zct, ztj, h_tj = codes
            H, z = _generate(model, zs, zct, ztj, hip_base=h_tj, rng=next(keys))
            return _decode_motion(model, z, H), H, z

        (y_ccc, H_ccc, z_ccc), (y_sss, H_sss, z_sss), (y_scc, H_scc, z_scc), (y_ssc, H_ssc, _) = run(
            generate_and_decode, model, (zs_c, zct_c, ztj_c, h_c), (zs_s, zct_s, ztj_s, h_s), (zs_s, zct_c, ztj_c, h_c),
            (zs_s, zct_s, ztj_c, h_c))
        rec_content = l1(y_ccc, x_c)
        rec = rec_content + l1(y_sss, x_s)
        hip_rec = l1(H_ccc, h_c) + l1(H_sss, h_s)
        (y_cyc_c, _, _), (y_cyc_s, _, _) = run(
            generate_and_decode, model, (zs_c, _contact_code(model, y_scc), _trajectory_code(model, H_scc), H_scc),
            (_style_codes(model, y_scc), zct_s, ztj_s, h_s))
        cyc = l1(y_cyc_c, x_c) + l1(y_cyc_s, x_s)
        u = weights.path_unit_cm
        tj = l2(H_scc, h_c) + weights.alpha_tj * l2(ground_path(H_ssc * hip_std, u), ground_path(h_c * hip_std, u))
        p_scc, p_c, p_ssc, p_s = run(lambda fd, h: _probability(fd, h * hip_std), model.fdelta, H_scc, h_c, H_ssc, h_s)
        ctt = l2(p_scc, p_c) + l2(p_ssc, p_s)
        sty = style_loss(model, y_scc, x_s, stack=stack, pair_weights=batch.get("w_style"))
        loss = (rec + weights.hip_rec * hip_rec + weights.cyc * cyc + weights.style * sty + weights.tj * tj
                + weights.ctt * ctt)
        aux = {"rec": rec, "rec_content": rec_content, "hip_rec": hip_rec, "cyc": cyc, "tj": tj, "ctt": ctt, "style": sty}
        if weights.foot > 0:  # the departure; without it the loss has no animation in it
            aux["foot"] = _foot_term(model, y_scc, H_scc, x_c, h_c)
            loss = loss + weights.foot * aux["foot"]
        if weights.latent > 0:
            target = lambda x, h: jax.lax.stop_gradient(encode_mean(model, x, h))  # noqa: E731
            aux["latent"] = l2(z_ccc, target(x_c, h_c)) + l2(z_sss, target(x_s, h_s))
            loss = loss + weights.latent * aux["latent"]
        if weights.latent_self > 0:
            aux["latent_self"] = l2(z_scc, jax.lax.stop_gradient(encode_mean(model, y_scc, H_scc)))
            loss = loss + weights.latent_self * aux["latent_self"]
        return loss, aux

    return loss_fn


def _foot_term(model: TransferModel, y, H, x_c, h_c):
    """L_foot of the normalised output ``(y, H)`` against the normalised content ``(x_c, h_c)``."""
    from ..manifold import model as mm

    m = model.manifold
    feet = list(m.feet())
    out = mm.animate(m, m.feature_norm.denormalize(y), H * m.hip_std)[..., feet, :]
    ref = mm.animate(m, m.feature_norm.denormalize(x_c), h_c * m.hip_std)[..., feet, 1]
    return foot_slide(out, ref)
