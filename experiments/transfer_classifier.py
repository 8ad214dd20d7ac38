"""The style classifier and what the manifold's z carries of the style (``python experiments/transfer.py
classifier | probe``): the classifier's held-out accuracy and confusion, and linear probes of the style label
from μ and from the hip."""

import numpy as np
from common import RUNS, record_run, run_dir, write_json
from transfer_common import dataset


def cmd_classifier(args):
    from jaxcontact.classifier import evaluate_classifier, load

    ds = dataset()
    model = load(RUNS / "classifier" / args.run)
    out = {"command": f"python experiments/transfer.py classifier --run {args.run}",
           "trained_by": f"jaxcontact train-style-classifier --data <mocap>/bandai-namco-1 <mocap>/bandai-namco-2 "
                         f"--workdir runs/classifier/{args.run}",
           "step": model.info.get("step")}
    for split in ("val", "test"):
        out[split] = evaluate_classifier(model, ds, split)
        r = out[split]
        print(f"{split}: clips {r['clip_accuracy']:.3f} ({r['clips']}), windows {r['window_accuracy']:.3f} ({r['windows']})")
        for lab, row in zip(r["labels"], r["confusion"]):
            print(f"  {lab:10s} {row}")
    write_json(run_dir("transfer", f"classifier-{args.run}") / "result.json", out)
    record_run("transfer", f"classifier-{args.run}", model="style classifier", status="trained",
               command=out["trained_by"], headline=f"test clip accuracy {out['test']['clip_accuracy']:.3f}, "
                                                   f"windows {out['test']['window_accuracy']:.3f}")


def _probe(train_x, train_y, test_x, test_y, classes, steps=1500, lr=1e-2, l2=1e-3):
    """Multinomial logistic regression (a linear probe), standardised inputs, Adam; test accuracy."""
    import jax
    import jax.numpy as jnp
    import optax

    mu, sd = train_x.mean(0), train_x.std(0) + 1e-6
    xt, xe = (train_x - mu) / sd, (test_x - mu) / sd
    w = {"W": jnp.zeros((xt.shape[1], classes)), "b": jnp.zeros(classes)}
    tx = optax.adam(lr)
    st = tx.init(w)

    @jax.jit
    def step(w, st):
        def loss(w):
            lg = xt @ w["W"] + w["b"]
            return jnp.mean(optax.softmax_cross_entropy_with_integer_labels(lg, train_y)) + l2 * jnp.sum(w["W"] ** 2)

        g = jax.grad(loss)(w)
        up, st = tx.update(g, st)
        return optax.apply_updates(w, up), st

    for _ in range(steps):
        w, st = step(w, st)
    acc = lambda x, y: float(np.mean(np.argmax(np.asarray(x @ w["W"] + w["b"]), -1) == y))  # noqa: E731
    return acc(xt, train_y), acc(xe, test_y)


def cmd_probe(args):
    import jax

    from jaxcontact.classifier import labelled_clips
    from jaxcontact.manifold import encode, load

    ds = dataset().with_validation(0.1, 1)
    m = load()
    enc = jax.jit(lambda x: encode(m, x)[0])
    rng = np.random.default_rng(0)
    feats = {}
    for split, n in (("train", 4000), ("test", 1500)):
        clips, y, labels = labelled_clips(ds, split, "dataset-2")
        lab = np.full(ds.num_clips, -1)
        lab[clips] = y
        starts = ds.window_starts(split)
        starts = starts[lab[starts[:, 0]] >= 0]
        pick = starts[rng.choice(len(starts), size=min(n, len(starts)), replace=False)]
        b = ds.gather(pick)
        mu = np.concatenate([np.asarray(enc(b["features"][k : k + 256])) for k in range(0, len(pick), 256)])
        h = b["hip"]
        hip_stats = np.concatenate([h.reshape(len(h), -1), h.mean(1), h.std(1)], axis=1)
        feats[split] = (mu.reshape(len(mu), -1), hip_stats, lab[pick[:, 0]])
    out = {"command": "python experiments/transfer.py probe", "labels": list(labels),
           "windows": {"train": int(len(feats["train"][2])), "test": int(len(feats["test"][2]))}}
    for name, k in (("mu", 0), ("hip", 1)):
        tr, te = _probe(feats["train"][k], feats["train"][2], feats["test"][k], feats["test"][2], len(labels))
        out[name] = {"train_accuracy": tr, "test_accuracy": te}
        print(f"linear probe from {name}: train {tr:.3f}, held-out test windows {te:.3f}")
    out["chance"] = float(np.max(np.bincount(feats["test"][2])) / len(feats["test"][2]))
    write_json(run_dir("transfer", "probe") / "result.json", out)
