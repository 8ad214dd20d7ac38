"""The skeleton graph: ST-GCN's distance partition and the pooling between levels, against hand values."""

import numpy as np

from jaxcontact.core.bodyparts import body_graph
from jaxcontact.core.profiles import get_profile
from jaxcontact.nn.graph import distance_partition, graph_levels, hop_distance, pool_time


def test_hop_distance_and_partition_of_a_chain_by_hand():
    # 0 - 1 - 2 - 3: hops from 0 are 0, 1, 2, 3 (inf beyond max_hop 2)
    a = np.zeros((4, 4))
    for i in range(3):
        a[i, i + 1] = a[i + 1, i] = 1
    d = hop_distance(a, 2)
    assert d[0].tolist() == [0, 1, 2, np.inf]
    A = distance_partition(a, 2)
    assert A.shape == (3, 4, 4)
    # node 0 reaches {0, 1, 2} within 2 hops: degree 3; node 1 reaches all four: degree 4
    assert A[0, 0, 0] == np.float32(1 / 3) and A[1, 1, 0] == np.float32(1 / 3) and A[2, 2, 0] == np.float32(1 / 3)
    assert A[1, 0, 1] == np.float32(1 / 4) and A[1, 2, 1] == np.float32(1 / 4) and A[2, 3, 1] == np.float32(1 / 4)
    assert A[:, 3, 0].sum() == 0  # 3 hops away: in no partition
    np.testing.assert_allclose(A.sum(axis=(0, 1)), 1.0, atol=1e-7)


def test_levels_of_the_bandai_skeleton():
    from jaxcontact.manifold import load

    m = load()
    g = graph_levels(tuple(m.skeleton.parents), body_graph(m.skeleton, get_profile(m.profile)))
    assert g.sizes == (21, 10, 5)
    for level, K in ((0, 3), (1, 2), (2, 2)):
        assert g.A(level).shape[0] == K
    np.testing.assert_allclose(g.P(0).sum(axis=0), 1.0, atol=1e-6)  # each mid node averages its joints
    np.testing.assert_allclose(g.U(0).sum(axis=0), 1.0, atol=1e-6)  # each joint gets the mean of its mid nodes
    # mid nodes: the legs' upper halves share the root joint, their lower halves nothing
    mid_adj = g.A(1)[1] > 0
    assert mid_adj[0, 2] and mid_adj[0, 1] and not mid_adj[1, 3]
    # parts: every part pools the spine's first mid node, so all five touch
    part_adj = g.A(2)[1] > 0
    assert part_adj.sum() == 20 and not part_adj.diagonal().any()


def test_pool_time_by_hand():
    x = np.arange(10, dtype=np.float32).reshape(1, 5, 1, 2)  # frames (0,1) (2,3) (4,5) (6,7) (8,9)
    out = np.asarray(pool_time(x))
    assert out.shape == (1, 2, 1, 2)
    np.testing.assert_array_equal(out[0, :, 0], [[1, 2], [5, 6]])  # the fifth frame is dropped


def _conv_reference(x, kernel, bias, k):
    """numpy float64: reflect padding by (k - 1) // 2 in front and k - 1 - that behind, then
    y[b, t, v] = Σ_i x_pad[b, t + i, v] @ kernel[i, 0] + bias."""
    pad = (k - 1) // 2
    xp = np.pad(x, [(0, 0), (pad, k - 1 - pad), (0, 0), (0, 0)], mode="reflect")
    T = x.shape[1]
    return sum(np.einsum("btvc,cf->btvf", xp[:, i : i + T], kernel[i, 0]) for i in range(k)) + bias


def test_temporal_conv_against_numpy_and_flax_conv_parameters():
    import flax.linen as nn
    import jax
    import jax.numpy as jnp

    from jaxcontact.nn.graph import temporal_conv

    class Net(nn.Module):
        k: int

        @nn.compact
        def __call__(self, x):
            return temporal_conv(x, 5, self.k, "tcn")

    rng = np.random.default_rng(3)
    x = rng.normal(size=(2, 11, 4, 3))
    for k in (1, 3, 4, 7):  # odd kernels, an even one (one more frame of padding behind) and none
        p = Net(k).init(jax.random.PRNGKey(0), jnp.zeros((1, 11, 4, 3)))["params"]["tcn"]
        # a file saved from flax.linen.Conv with kernel size (k, 1) has these parameters, of these shapes
        ref = nn.Conv(5, (k, 1), padding="VALID").init(jax.random.PRNGKey(0), jnp.zeros((1, 11, 4, 3)))["params"]
        assert jax.tree_util.tree_map(np.shape, p) == jax.tree_util.tree_map(np.shape, ref) == {"kernel": (k, 1, 3, 5), "bias": (5,)}
        kernel, bias = rng.normal(size=(k, 1, 3, 5)), rng.normal(size=5)
        params = {"tcn": {"kernel": jnp.asarray(kernel, jnp.float32), "bias": jnp.asarray(bias, jnp.float32)}}
        out = np.asarray(Net(k).apply({"params": params}, jnp.asarray(x, jnp.float32)), np.float64)
        want = _conv_reference(x, kernel, bias, k)
        assert out.shape == (2, 11, 4, 5)
        np.testing.assert_allclose(out, want, rtol=0, atol=1e-5 * np.abs(want).max())


def test_graph_conv_against_a_numpy_loop_in_both_orders():
    """ST-GCN's spatial convolution Σ_k (A_k ⊙ M_k)ᵀ over the joints of the 1×1 projection's k-th slice, against
    a float64 loop, with a narrower input (summed over the graph first) and a wider one (projected first); the
    parameters are ``nn.Dense``'s (``proj/kernel``, ``proj/bias``) and the edge importance, all drawn at random."""
    import flax.linen as nn
    import jax
    import jax.numpy as jnp

    from jaxcontact.nn.graph import GraphConv

    rng = np.random.default_rng(5)
    K, V, F = 3, 6, 4
    A = rng.uniform(0.0, 1.0, size=(K, V, V)) * (rng.uniform(size=(K, V, V)) < 0.5)
    for C in (2, 7):  # narrower and wider than F
        x = rng.normal(size=(2, 5, V, C))
        conv = GraphConv(F, A.astype(np.float32))
        template = conv.init(jax.random.PRNGKey(0), jnp.zeros((1, 5, V, C), jnp.float32))["params"]
        dense = nn.Dense(K * F).init(jax.random.PRNGKey(0), jnp.zeros((1, C)))["params"]
        assert jax.tree_util.tree_map(np.shape, template["proj"]) == jax.tree_util.tree_map(np.shape, dense)
        W, b, M = rng.normal(size=(C, K * F)), rng.normal(size=K * F), rng.uniform(0.5, 1.5, size=(K, V, V))
        params = {"proj": {"kernel": jnp.asarray(W, jnp.float32), "bias": jnp.asarray(b, jnp.float32)},
                  "edge_importance": jnp.asarray(M, jnp.float32)}
        out = np.asarray(jax.jit(conv.apply)({"params": params}, jnp.asarray(x, jnp.float32)), np.float64)
        want = np.zeros((2, 5, V, F))
        for k in range(K):
            h = x @ W[:, k * F : (k + 1) * F] + b[k * F : (k + 1) * F]  # (2, 5, V, F)
            for v in range(V):
                for w in range(V):
                    want[:, :, w] += A[k, v, w] * M[k, v, w] * h[:, :, v]
        np.testing.assert_allclose(out, want, rtol=0, atol=2e-5 * np.abs(want).max())
