"""The demo behind ``jaxcontact demo``: the main job on the bundled clips and models, written to a folder
with a page that shows it.

On the bundled held-out Bandai-Namco walks (the first normal walk of the test takes as the content, the first
test take of each other style as the other motions: fixed pairs, not chosen ones), :func:`run_demo` makes

* style transfer of the normal walk in each of the six styles (style dial 1, the others 0), each with its
  visible style beside the classifier's verdict (:mod:`jaxcontact.evaluation.style`: how far the output
  moved towards the style in posture and gait, 1 being as far as a real take of the style);
* each dial alone at 0, 0.5 and 1 (style: elderly; contact timing: the exhausted walk's; trajectory: the
  feminine walk's path);
* a speed change (the hip's ground speed × 1.5), a hip swap (the elderly walk decoded along the normal
  walk's hip), a contact edit (the leading leg switched, Eq. 6) and the projection of a raw dataset-1 walk;

and writes for each a BVH file on the input's own skeleton, a GIF of it beside its inputs, film strips of
two of them, a contact-timeline figure and ``index.html`` with the metrics of each: contact
precision-recall of the written animation's labels against the motion whose timing was asked for, the
path's distance from the path asked for, and the style classifier's probability of the style label.

Library code: it prints nothing; ``progress(message)`` is called before each step.
"""

from __future__ import annotations

import dataclasses
import html
import json
import time
from pathlib import Path

import numpy as np

from .io.storage import atomic_write

__all__ = ["DEMO_CLIPS", "DemoItem", "run_demo", "write_index"]

DEMO_CLIPS = {
    "content": "dataset-2_walk_normal_017",
    "elderly": "dataset-2_walk_elderly_012",
    "feminine": "dataset-2_walk_feminine_001",
    "exhausted": "dataset-2_walk_exhausted_005",
    "active": "dataset-2_walk_active_006",
    "masculine": "dataset-2_walk_masculine_003",
    "youthful": "dataset-2_walk_youthful_005",
    "raw": "dataset-1_walk_normal_001",
}
STYLES = ("elderly", "feminine", "exhausted", "active", "masculine", "youthful")
DIAL_VALUES = (0.0, 0.5, 1.0)


@dataclasses.dataclass
class DemoItem:
    """One output of the demo: its ``key`` (file stem), a title, what it shows, the files written (relative
    to the demo folder) and its metrics (name → number or text)."""

    key: str
    title: str
    description: str
    bvh: str
    gif: str
    inputs: tuple
    metrics: dict
    group: str


CLIPS_DIR = Path(__file__).parent / "data" / "clips"


def _clip_path(name: str) -> Path:
    return CLIPS_DIR / f"{name}.bvh.gz"


def _path_xz(hip_a, hip_b) -> float:
    """Mean ground distance (cm) between the paths two hip signals integrate to, both from the origin, over
    the frames they share."""
    from .metrics import trajectory_error
    from .representation.features import integrate_hip

    F = min(len(hip_a), len(hip_b))
    (pa, ya), (pb, yb) = (integrate_hip(np.asarray(h[:F], np.float32)) for h in (hip_a, hip_b))
    return trajectory_error(pa, ya, pb, yb)[0]


def _pr(pred, ref) -> tuple[float, float]:
    from .metrics import contact_precision_recall

    F = min(len(pred), len(ref))
    c = contact_precision_recall([np.asarray(pred[:F], bool)], [np.asarray(ref[:F], bool)])
    return c.precision, c.recall


def _travelled(hip) -> float:
    from .representation.features import integrate_hip

    p, _ = integrate_hip(np.asarray(hip, np.float32))
    p = np.asarray(p)
    return float(np.linalg.norm(np.diff(p[:, [0, 2]], axis=0), axis=-1).sum())


def run_demo(out, *, seconds: float = 4.0, every: int = 2, progress=None) -> dict:
    """Run the demo into the folder ``out`` (made if missing) and return its manifest (also written as
    ``out/demo.json``): ``{"items": [...], "timeline": ..., "strips": [...], "clips": ..., "index": ...,
    "seconds_of_motion": ..., "wall_seconds": ...}``, each item a :class:`DemoItem` as a dict.

    ``seconds``: the length each bundled clip is cut to (at least the manifold's 2 s window); ``every``:
    GIF frame step (2: 15 frames per second of motion)."""
    from . import classifier as clf_mod
    from . import control, transfer
    from .io.bvh import load_bvh, save_bvh
    from .core.rules import InferenceRules
    from .io.bundles import read_model
    from .metrics import clip_foot_skating
    from .render.animation import aligned, figure_of_clip, render_animation, render_strip
    from .render.plots import plot_contact_timelines
    from .pipeline import DialWeights, edit_motion, project_motion, transfer_motion
    from .representation.clip import encode_motion
    from .evaluation import style as style_axes

    say = progress or (lambda msg: None)
    t_start = time.perf_counter()
    say("loading the bundled models")
    model = transfer.load()
    m, fd = model.manifold, model.fdelta
    # the generator's outputs by the rules its file carries; the manifold's own items by the manifold's
    # (the same network, by the rules its own file records: read from that file's metadata, not loaded again)
    named = read_model(transfer.DEFAULT_TRANSFER, "transfer").setting("manifold_file")
    m_own = m.with_rules(InferenceRules(**read_model(transfer.DEFAULT_TRANSFER.parent / named, "manifold").setting("rules")))
    clf = clf_mod.load()
    frames = int(round(seconds * 30))
    if frames < m.window:
        raise ValueError(f"seconds={seconds:g}: the clips must be at least the model's {m.window}-frame window "
                         f"({m.window / 30:g} s)")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for sub in ("bvh", "gif"):
        (out / sub).mkdir(exist_ok=True)

    say("reading the bundled clips")
    originals, clips = {}, {}
    for key, name in DEMO_CLIPS.items():
        motion = load_bvh(_clip_path(name))
        n = min(motion.num_frames, int(round(frames * motion.fps / 30.0)))  # ``frames`` at 30 fps
        motion = motion.frames(0, n)
        originals[key] = motion
        clips[key] = encode_motion(motion, m.profile, source=name)
    label_of = {key: clf.labels.index(key) for key in STYLES if key in clf.labels}
    axes = style_axes.load_axes()
    content_style = style_axes.descriptor(clips["content"].features)  # what each output's visible style starts from
    label_of["content"] = clf.labels.index("normal")

    def style_prob(feats, key):
        lg = clf_mod.clip_logits(clf, feats)
        p = np.exp(lg - lg.max())
        p /= p.sum()
        return float(p[label_of[key]]), clf.labels[int(np.argmax(p))]

    fv = clip_foot_skating

    items: list[DemoItem] = []
    written: dict[str, object] = {}

    def finish(key, title, description, group, motion, inputs, metrics_fn):
        """Write ``motion`` (a library function's output, on its input's skeleton), measure, render."""
        bvh = out / "bvh" / f"{key}.bvh"
        save_bvh(bvh, motion)
        clip = encode_motion(motion, m.profile, source=str(bvh))
        written[key] = clip
        metrics = metrics_fn(clip)
        gif = out / "gif" / f"{key}.gif"
        figs = [aligned(figure_of_clip(clips[k], name=k)) for k in inputs] + [aligned(figure_of_clip(clip, name=key))]
        render_animation(gif, figs, fps=30.0, every=every, size=3.2, dpi=72)
        items.append(DemoItem(key, title, description, f"bvh/{key}.bvh", f"gif/{key}.gif", tuple(inputs),
                              metrics, group))

    def transfer_metrics(style_key, contact_key="content", path_key="content"):
        def fn(clip):
            p, r = _pr(clip.contacts, clips[contact_key].contacts)
            prob, top = style_prob(clip.features, style_key)
            res = {f"contacts vs {contact_key} (P / R)": [round(p, 3), round(r, 3)],
                   f"path from {path_key}'s (cm)": round(_path_xz(clip.hip, clips[path_key].hip), 1),
                   f"P({style_key if style_key != 'content' else 'normal'})": round(prob, 3),
                   "classified as": top}
            if style_key in axes.labels:  # how much of the style shows, beside whether it is recognised
                res[f"visible style (towards {style_key}; a real take 1)"] = round(style_axes.shift(
                    axes, style_key, style_axes.descriptor(clip.features), content_style), 2)
            return res
        return fn

    # style transfer in three styles, and the last once more with its feet locked
    for key in STYLES:
        say(f"style transfer: normal walk → {key}")
        styled = transfer_motion(originals["content"], originals[key], weights=DialWeights(1.0, 0.0, 0.0), model=model)
        finish(f"style_{key}", f"Normal walk in the {key} style",
               f"Style dial 1, contact and trajectory dials 0: the {key} walk's style on the normal walk's contact "
               "timing and path.", "style transfer", styled, ["content", key], transfer_metrics(key))
    say("style transfer with the feet locked")

    def locked_metrics(clip):
        # both outputs on the content's floor, where the model puts them (a floor found again from each file
        # would move with the feet the lock lifts where a held foot is out of reach)
        floor = float(clips["content"].encoded.floor)
        return transfer_metrics("exhausted")(clip) | {
            "foot skating Fv (content, without the lock, locked)": [
                round(fv(clips["content"]), 3), round(fv(written["style_exhausted"], floor), 3), round(fv(clip, floor), 3)]}

    finish("style_exhausted_locked", "The exhausted style with the feet locked",
           "The same output with its feet locked by IK on the contacts f_δ reads from its hip (jaxcontact transfer "
           "--lock-feet): a post-process the paper compares its method against, not part of it.", "style transfer",
           transfer_motion(originals["content"], originals["exhausted"], weights=DialWeights(1.0, 0.0, 0.0),
                           model=model, lock_feet=True), ["content", "exhausted"], locked_metrics)

    # each dial alone at 0, 0.5, 1
    dials = (("style", "elderly", "the elderly walk's style"),
             ("contact", "exhausted", "the exhausted walk's contact timing"),
             ("trajectory", "feminine", "the feminine walk's path"))
    for dial, other, what in dials:
        for w in DIAL_VALUES:
            say(f"{dial} dial at {w:g}")
            dialled = transfer_motion(originals["content"], originals[other], weights={"style": 0.0, dial: w}, model=model)
            ck = other if dial == "contact" else "content"
            pk = other if dial == "trajectory" else "content"

            def metrics(clip, other=other, ck=ck, pk=pk, dial=dial):
                res = transfer_metrics(other if dial == "style" else "content", ck, pk)(clip)
                if dial != "style":  # how far from the content too, so the dial's motion shows
                    if dial == "contact":
                        p, r = _pr(clip.contacts, clips["content"].contacts)
                        res["contacts vs content (P / R)"] = [round(p, 3), round(r, 3)]
                    else:
                        res["path from content's (cm)"] = round(_path_xz(clip.hip, clips["content"].hip), 1)
                return res

            how = ""
            if dial == "trajectory" and model.rules.trajectory_dial == "path":
                how = (" This dial moves only the slow part of the hip, the gait staying the normal walk's (a departure: "
                       "the paper interpolates the trajectory code).")
            if dial == "contact" and model.rules.contact_dial in ("gait", "timing"):
                how = (" This dial moves only the gait riding on the hip's slow part (each step's surge, sway and turn), "
                       + ("the two walks' steps registered in time and blended in step, so that between 0 and 1 each "
                          "step falls between the two walks' times and matches neither within the contact measure's "
                          "one-frame tolerance, " if model.rules.contact_dial == "timing" else "")
                       + "the path and the style staying the normal walk's (a departure: the paper interpolates the "
                       "contact-timing code).")
            finish(f"dial_{dial}_{w:g}", f"{dial.capitalize()} dial at {w:g}",
                   f"Only the {dial} dial moves: {w:g} of the way from the normal walk to {what}; the other two dials at 0.{how}",
                   f"{dial} dial", dialled, ["content", other], metrics)

    # control through the hip
    say("speed × 1.5")
    c = clips["content"]

    def speed_metrics(clip):
        p, r = _pr(clip.contacts, c.contacts)
        return {"distance / input's": round(_travelled(clip.hip) / max(_travelled(c.hip), 1e-6), 3),
                "contacts vs input (P / R)": [round(p, 3), round(r, 3)]}

    finish("speed_1.5", "Speed × 1.5", "The normal walk's own latents decoded along its hip with the ground speed "
           "scaled by 1.5 (turning kept).", "control", project_motion(originals["content"], speed=1.5, model=m_own),
           ["content"], speed_metrics)

    say("hip swap: the elderly walk along the normal walk's hip")
    elderly = originals["elderly"]
    if clips["elderly"].num_frames > c.num_frames:  # cut to the donor hip's length (a shorter hip is refused)
        n = int(round(c.num_frames * elderly.fps / 30.0))
        elderly = elderly.frames(0, n)

    def swap_metrics(clip):
        p, r = _pr(clip.contacts, c.contacts)
        prob, top = style_prob(clip.features, "elderly")
        return {"contacts vs hip donor (P / R)": [round(p, 3), round(r, 3)],
                "path from hip donor's (cm)": round(_path_xz(clip.hip, c.hip), 1),
                "P(elderly)": round(prob, 3), "classified as": top}

    finish("hip_swap", "Hip swap", "The elderly walk's latents decoded along the normal walk's hip: timing and "
           "path follow the donor hip.", "control", project_motion(elderly, hip_from=originals["content"], model=m_own),
           ["elderly", "content"], swap_metrics)

    say("contact edit: switch the leading leg (Eq. 6)")
    edited, res = edit_motion(originals["content"], control.switch_legs, model=m_own, fdelta=fd, baselines=False)
    target = res.target

    def edit_metrics(clip):
        p, r = _pr(clip.contacts, target)
        return {"contacts vs pattern (P / R)": [round(p, 3), round(r, 3)],
                "requested contact events in the animation": f"{res.events_realised} of {len(res.events)}",
                "path from input's (cm)": round(_path_xz(clip.hip, c.hip), 1),
                "solve": res.solver["status"], "solver steps": res.solver["steps"]}

    finish("switch_legs", "Contact edit: legs switched", "Eq. 6 through f_δ, no reference motion: the left foot "
           "steps when the right one did and the other way round.", "control", edited, ["content"], edit_metrics)

    say("projection of a raw clip")
    r_ = clips["raw"]

    def proj_metrics(clip):
        p, r = _pr(clip.contacts, r_.contacts)
        return {"contacts vs input (P / R)": [round(p, 3), round(r, 3)],
                "path from input's (cm)": round(_path_xz(clip.hip, r_.hip), 1),
                "foot skating Fv (input, output)": [round(fv(r_), 3), round(fv(clip), 3)]}

    finish("projection", "Projection onto the manifold", "A raw dataset-1 walk encoded and decoded along its own "
           "hip (clean-up).", "control", project_motion(originals["raw"], model=m_own), ["raw"], proj_metrics)

    say("film strips and the contact timeline")
    strips = []
    for key, inputs in (("style_elderly", ["content"]), ("switch_legs", ["content"])):
        png = out / f"strip_{key}.png"
        render_strip(png, [figure_of_clip(clips[k], name=k) for k in inputs] + [figure_of_clip(written[key], name=key)])
        strips.append(png.name)
    rows = [("content: labels", c.contacts), ("switch legs: requested", target),
            ("switch legs: f_δ(ĥ)", res.predicted), ("switch legs: written", written["switch_legs"].contacts)]
    rows += [(f"style {k}: written", written[f"style_{k}"].contacts) for k in ("elderly", "feminine", "exhausted")]
    rows += [("exhausted: labels", clips["exhausted"].contacts), ("contact dial 1: written", written["dial_contact_1"].contacts)]
    plot_contact_timelines(out / "timeline.png", rows, title="Foot contacts (30 fps): left and right per row")

    manifest = {"items": [dataclasses.asdict(i) for i in items], "timeline": "timeline.png", "strips": strips,
                "clips": DEMO_CLIPS, "generator_departures": transfer.departures(model),
                "rules": {"generator": model.rules.to_dict(), "manifold": m_own.rules.to_dict()},
                "seconds_of_motion": seconds, "index": "index.html",
                "wall_seconds": round(time.perf_counter() - t_start, 1)}
    write_index(out, manifest)
    atomic_write(out / "demo.json", json.dumps(manifest, indent=2).encode())
    return manifest


def _shown(v) -> str:
    if isinstance(v, (list, tuple)):
        return " / ".join(_shown(x) for x in v)
    if isinstance(v, float):
        return f"{v:.3g}" if abs(v) < 10 else f"{v:.1f}"
    return str(v)


def write_index(out, manifest: dict) -> Path:
    """``out/index.html``: every item's GIF with its metrics, the film strips and the timeline; relative
    links only, no scripts, so it opens from the file system in any browser."""
    esc = html.escape
    groups: dict[str, list] = {}
    for it in manifest["items"]:
        groups.setdefault(it["group"], []).append(it)
    from .core.rules import InferenceRules

    r = {who: InferenceRules.from_record(d) for who, d in manifest.get("rules", {}).items()}
    gains = (f": the generator's outputs by the rules its file carries ({r['generator'].describe()}), the manifold's "
             f"own items by its own ({r['manifold'].describe()})") if r else ""
    parts = ["<!DOCTYPE html>", "<html lang=\"en\"><head><meta charset=\"utf-8\">",
             "<title>jaxcontact demo</title>",
             "<style>body{font-family:sans-serif;margin:1.5em;color:#222}"
             ".row{display:flex;flex-wrap:wrap;gap:1em}.card{border:1px solid #ddd;padding:.6em;width:330px}"
             ".card img{width:100%}table{border-collapse:collapse;font-size:.85em}td{padding:1px 6px}"
             "h2{margin-top:1.4em}.wide img{max-width:100%}</style></head><body>",
             "<h1>jaxcontact demo</h1>",
             "<p>Bundled Bandai-Namco walks (CC BY-NC 4.0; the dataset-2 ones are held-out test takes) through the bundled "
             "models, each cut to the same length. In each animation the "
             "inputs stand on the left and the output on the right; feet are red on the ground and blue in the air, "
             "from the contact labels of the drawn motion. Contacts are compared event by event at the paper's tolerance (precision / recall of touch-downs and lift-offs).</p>",
             "<p>Where this departs from the paper: the bundled models are reduced <code>cpu</code> configurations; every "
             "motion is reconstructed from its velocities pulled towards the predicted positions (the paper's rule "
             "is the plain sum, k = 0)" + gains +
             "; the generator's path loss is measured in decimetres (the paper gives no unit); the contact edit "
             "starts from the input hip shifted to the pattern's gait phase and searches smooth changes (the paper: ĥ per "
             "frame from h)" + "".join(f"; {esc(d)}" for d in manifest.get("generator_departures", ())) +
             ". The project's docs/paper.md lists them and where the paper's rule is reported beside each on held-out data.</p>"]
    for group, its in groups.items():
        parts.append(f"<h2>{esc(group.capitalize())}</h2><div class=\"row\">")
        for it in its:
            rows = "".join(f"<tr><td>{esc(str(k))}</td><td>{esc(_shown(v))}</td></tr>" for k, v in it["metrics"].items())
            parts.append(f"<div class=\"card\"><h3>{esc(it['title'])}</h3><img src=\"{esc(it['gif'])}\" "
                         f"alt=\"{esc(it['title'])}\"><p>{esc(it['description'])}</p><p>inputs: "
                         f"{esc(', '.join(it['inputs']))} · <a href=\"{esc(it['bvh'])}\">{esc(it['bvh'])}</a></p>"
                         f"<table>{rows}</table></div>")
        parts.append("</div>")
    parts.append("<h2>Film strips</h2><div class=\"wide\">")
    parts += [f"<p><img src=\"{esc(s)}\" alt=\"{esc(s)}\"></p>" for s in manifest["strips"]]
    parts.append(f"</div><h2>Contact timeline</h2><div class=\"wide\"><img src=\"{esc(manifest['timeline'])}\" "
                 "alt=\"contact timeline\"></div>")
    parts.append("</body></html>")
    path = Path(out) / "index.html"
    atomic_write(path, "\n".join(parts).encode())
    return path
