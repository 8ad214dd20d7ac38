"""Progress bars and lines for the command line (the library reports only through callbacks)."""

from __future__ import annotations

import sys

__all__ = ["StageProgress", "StepReporter", "print_result"]


def print_result(result: dict, as_json: bool, width: int = 20) -> None:
    """A command's result: one line of valid JSON (``null`` for a non-finite number), or one ``key value`` line
    per entry."""
    import json

    from ..core.checks import json_safe

    if as_json:
        print(json.dumps(json_safe(result), allow_nan=False))
    else:
        for k, v in result.items():
            print(f"  {k:<{width}} {v}")


class StageProgress:
    """A tqdm bar per stage, fed by the library's ``progress(stage, done, total)`` callback; silent when
    standard error is not a terminal or when disabled."""

    def __init__(self, enabled=True, unit: str = "clip"):
        self.enabled = enabled and sys.stderr.isatty() or enabled == "always"
        self.bar, self.stage, self.unit = None, None, unit

    def __call__(self, stage, done, total):
        if not self.enabled:
            return
        from tqdm import tqdm

        if stage != self.stage:
            self.close()
            self.bar, self.stage = tqdm(total=total, desc=stage, unit=self.unit, file=sys.stderr), stage
        self.bar.n = done
        self.bar.refresh()

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None


class StepReporter:
    """A tqdm bar over training steps on a terminal, plain lines otherwise; a context manager that closes
    the bar however the training ends (``with StepReporter(...) as report: train(..., callback=report)``)."""

    def __init__(self, total, desc, keys):
        self.keys = keys
        self.bar = None
        if sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=desc, unit="step", file=sys.stderr)

    def __call__(self, step, m):
        vals = {k: f"{m[k]:.4f}" for k in self.keys if k in m}
        if self.bar is not None:
            self.bar.n = step
            self.bar.set_postfix(vals)
            self.bar.refresh()
        else:
            print(f"step {step}  " + "  ".join(f"{k} {v}" for k, v in vals.items()), flush=True)

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
