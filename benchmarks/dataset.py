"""Dataset build time: all of ../shared/mocap/bandai-namco-* cold (empty cache) and warm (cached).

    python benchmarks/dataset.py [--data DIR ...]
"""

import argparse
import tempfile
import time

from jaxcontact import datasets


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    root = datasets.mocap_dir()
    ap.add_argument("--data", nargs="+", default=[str(root / "bandai-namco-1"), str(root / "bandai-namco-2")])
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as cache:
        t0 = time.perf_counter()
        sources = datasets.discover(args.data)
        ds = datasets.build_dataset(sources=sources, cache=cache)
        cold = time.perf_counter() - t0
        t0 = time.perf_counter()
        ds2 = datasets.build_dataset(sources=datasets.discover(args.data), cache=cache)
        b = ds2.batch(ds2.window_ids("train")[:256])
        warm = time.perf_counter() - t0
    n_test = int(ds.test.sum())
    print(f"clips {ds.num_clips} ({n_test} held out), frames {len(ds.features):,} at 30 fps, "
          f"windows {len(ds.windows):,} of {ds.config.window} (stride {ds.config.stride})")
    print(f"cold build {cold:.1f} s   warm (cached, incl. one 256-window batch) {warm:.2f} s")
    assert b["features"].shape[0] == 256


if __name__ == "__main__":
    main()
