"""Style transfer on the Bandai-Namco dataset-2 styles: the classifier, what z carries, the generator.

    python experiments/transfer.py classifier [--run default]   # held-out accuracy + confusion of the style classifier
    python experiments/transfer.py probe                        # linear probes of the style label: from μ, from h
    python experiments/transfer.py eval [--run cpu] [--pairs 256] [--split test] [--drift-gain K] [--project] [--lock-feet L]
                                        [--trajectory-dial {code,path}] [--contact-dial {code,gait,timing}] [--slow-frames N]
        # eval_<split>[_<pairs>][_k<K>][_projected][_locked-<L>][_tj-path|_tj-anchored][_ct-gait|_ct-timing][_st-gait].json (code, the paper's dials, by default)
    python experiments/transfer.py dials [--run cpu] [--pairs 64] [--split test] [--lock-feet L] [the dials' options]
    python experiments/transfer.py lock-select [--run R] [--pairs 64]   # the foot lock's half-life and leash, validation
    python experiments/transfer.py feet [--run cpu] [--pairs 256] [--split test]   # Fv beside the feet's heights
    python experiments/transfer.py gait [--run cpu] [--pairs 256] [--split test] [--lock-feet L]   # gait by style; where Fv is
    python experiments/transfer.py root-path [--run cpu] [--pairs 256] [--split test]   # XZ from the hip and re-estimated from the body
    python experiments/transfer.py zswap [--run R] [--manifold W] [--pairs 256] [--split test] [--drift-gain K]
        # the z-swap alone, through R's manifold or W: zswap/zswap_<split>[_<pairs>][_k<K>][_manifold-<name>].json
    python experiments/transfer.py bundle [--run cpu]          # export both into the package with their cards
    python experiments/transfer.py recard [--run R] [--trajectory-dial path] [--contact-dial timing]   # the bundled generator's card from R's eval_test.json

Training (resumable, each a committed CLI command; logs in runs/):

    jaxcontact train-style-classifier --data <mocap>/bandai-namco-1 <mocap>/bandai-namco-2 --workdir runs/classifier/default
    jaxcontact train-transfer --data <mocap>/bandai-namco-1 <mocap>/bandai-namco-2 --config cpu --workdir runs/transfer/cpu

The studies live by what they study: ``transfer_classifier.py`` (classifier, probe), ``transfer_eval.py``
(eval, zswap, dials, per-style, root-path), ``transfer_feet.py`` (feet, gait, lock-select),
``transfer_release.py`` (bundle, recard) and ``transfer_common.py`` (what they share); this file is their
command line. Results go to experiments/results/transfer/<study>/. Pairs come from the test takes of the manifold's split
(dataset 2, content and style of different labels, seed 0); ``--split val`` uses the validation takes
(what choices are made on). Evaluations are compared at 64 validation and 256 test pairs; another count
goes to its own file. Models trained on Bandai-Namco data are CC BY-NC 4.0.
"""

import argparse
import importlib

from jaxcontact.core.rules import CONTACT_DIALS, STYLE_DIALS, TRAJECTORY_DIALS

# each subcommand: (the module that studies it, its function)
COMMANDS = {"classifier": ("transfer_classifier", "cmd_classifier"), "probe": ("transfer_classifier", "cmd_probe"),
            "eval": ("transfer_eval", "cmd_eval"), "zswap": ("transfer_eval", "cmd_zswap"),
            "dials": ("transfer_eval", "cmd_dials"), "per-style": ("transfer_eval", "cmd_per_style"),
            "root-path": ("transfer_eval", "cmd_root_path"), "feet": ("transfer_feet", "cmd_feet"),
            "gait": ("transfer_feet", "cmd_gait"), "lock-select": ("transfer_feet", "cmd_lock_select"),
            "bundle": ("transfer_release", "cmd_bundle"), "recard": ("transfer_release", "cmd_recard")}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("classifier")
    s.add_argument("--run", default="default")
    sub.add_parser("probe")
    s = sub.add_parser("bundle")
    s.add_argument("--run", default="cpu")
    s.add_argument("--models", metavar="DIR", help="export into DIR instead of the package (its test subset numbers "
                   "then not re-recorded)")
    s.add_argument("--classifier", default="default")
    s.add_argument("--manifold", metavar="FILE", help="the manifold file in the package, exported from the run's "
                   "manifold workdir, that the bundled generator names (its evaluation read from eval_test_manifold-<stem>.json)")
    s.add_argument("--drift-gain", type=float, help="the drift gain the generator's file carries, its evaluation "
                   "read from eval_test_k<K>.json (default: the manifold's own)")
    s.add_argument("--trajectory-dial", choices=TRAJECTORY_DIALS, help="the trajectory dial the generator's file "
                   "carries, its evaluation read from eval_test[_k<K>]_tj-path.json for path (default: code)")
    s.add_argument("--contact-dial", choices=CONTACT_DIALS, help="the contact dial the generator's file "
                   "carries (its evaluation's file name ends _ct-gait or _ct-timing; default: code)")
    s = sub.add_parser("recard")
    s.add_argument("--run", default="cpu-residual-then-style")
    s.add_argument("--manifold", metavar="FILE", help="as for bundle")
    s.add_argument("--drift-gain", type=float, help="as for bundle")
    s.add_argument("--trajectory-dial", choices=TRAJECTORY_DIALS,
                   help="the trajectory dial the bundled file carries from now on, its evaluation read from "
                        "eval_test[_k<K>]_tj-path.json for path (default: the file's own)")
    s.add_argument("--contact-dial", choices=CONTACT_DIALS, help="likewise the contact dial (_ct-gait, _ct-timing)")
    s = sub.add_parser("lock-select")
    s.add_argument("--run", default="cpu-residual-then-style")
    s.add_argument("--pairs", type=int, default=64)
    s.add_argument("--seed", type=int, default=0)
    for name in ("eval", "dials", "per-style", "feet", "gait", "root-path", "zswap"):
        s = sub.add_parser(name)
        s.add_argument("--run", default="cpu")
        s.add_argument("--pairs", type=int, default=64 if name == "dials" else 256)
        s.add_argument("--split", choices=("val", "test"), default="test")
        s.add_argument("--seed", type=int, default=0)
        s.add_argument("--drift-gain", type=float, help="reconstruct at this drift gain (default: the manifold's own)")
        s.add_argument("--manifold", metavar="W", help="decode through this manifold (a workdir or a file) instead of "
                       "the one the generator's run names, e.g. the file exported from that run's manifold workdir, "
                       "which carries its drift gain")
        if name in ("eval", "dials", "gait"):
            s.add_argument("--lock-feet", choices=("fdelta", "content", "self", "fdelta|self"),
                           help="lock the outputs' feet by IK on f_δ(H) of the output or on the content's contacts "
                                "(the post-process the paper compares against, its Table 4; not its method)")
        if name == "zswap":
            continue
        s.add_argument("--trajectory-dial", choices=TRAJECTORY_DIALS, default="code",
                       help="what the trajectory weight interpolates: the paper's trajectory code (the default, whatever "
                            "the generator's file carries), or the hip's slow part (a departure, the bundled file's)")
        s.add_argument("--contact-dial", choices=CONTACT_DIALS, default="code",
                       help="what the contact weight interpolates: the paper's contact-timing code (the default), or "
                            "the hip's gait, what its moving average leaves (a departure), or that gait blended in step "
                            "(timing, a departure, the bundled file's)")
        s.add_argument("--style-dial", choices=STYLE_DIALS, default="code",
                       help="what the style weight moves besides the style codes: nothing (code, the paper's, the "
                            "default), or the hip's gait too, re-timed into the output's steps (gait, a departure)")
        s.add_argument("--slow-frames", type=int, help="the path, gait and timing dials' moving average in frames (default 31)")
        s.add_argument("--content-detail", type=float, default=0.0,
                       help="add this share of the content's detail (what the manifold leaves out of it) to the outputs "
                            "(0, the paper's rule, the default; a departure)")
        s.add_argument("--detail-legs", choices=("all", "slow", "none"), default="all",
                       help="with --content-detail, the legs' share of the detail: all of it (the default), its slow "
                            "part, or none (InferenceRules.detail_legs)")
        if name == "eval":
            s.add_argument("--project", action="store_true",
                           help="project each output onto the manifold once more (a post-process probe, not the paper's)")
    args = ap.parse_args()
    module, name = COMMANDS[args.cmd]
    getattr(importlib.import_module(module), name)(args)


if __name__ == "__main__":
    main()
