"""Rendering speed: a 10 s clip (300 frames at 30 fps) to a GIF and a film strip.

    python benchmarks/render.py

The first 300 frames (10 s at 30 fps) of a held-out Bandai walk from the shared motion capture
(`bandai-namco-2/data/dataset-2_walk_elderly_017.bvh.gz`), one stick figure, 400 × 400 pixels, every frame;
wall-clock seconds including matplotlib's import. Run it alone.
"""

import tempfile
import time
from pathlib import Path

import jaxcontact as jc
from jaxcontact.render import figure_of_clip, render_animation, render_strip

from jaxcontact.datasets import mocap_dir


def main():
    path = mocap_dir() / "bandai-namco-2" / "data" / "dataset-2_walk_elderly_017.bvh.gz"
    m = jc.load_bvh(path)
    full = jc.encode_motion(m)
    clip = jc.encode_motion(full.motion.replace(
        rotations=full.motion.rotations[:300], translations=full.motion.translations[:300]), full.profile)
    fig = figure_of_clip(clip, name=path.name.split(".")[0])
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        render_animation(Path(tmp) / "a.gif", [fig])
        gif = time.perf_counter() - t
        size = (Path(tmp) / "a.gif").stat().st_size
        t = time.perf_counter()
        render_strip(Path(tmp) / "s.png", [fig])
        strip = time.perf_counter() - t
    print(f"{clip.num_frames} frames ({clip.num_frames / 30:.1f} s at 30 fps): GIF {gif:.1f} s ({size / 1e6:.2f} MB), "
          f"film strip {strip:.1f} s")


if __name__ == "__main__":
    main()
