"""Control through the hip (main paper §4): contact editing without a reference motion (Eq. 6, solved with
Optimistix through f_δ's smooth probability), speed scaling, hip replacement, and contact patterns.

Two departures from the paper's Eq. 6, both optional: the solve searches smooth hip changes (``smoothing``,
0 = the paper's per-frame ĥ) from a start already in the pattern's gait phase (``start="shift"``;
``"input"`` = the paper's ĥ = h). Measured on held-out walks in ``experiments/results/control/``.
"""

from .edit import (PAUSE_KEEP, PAUSE_RAMP, RESULT_NAMES, SOLVERS, STARTS, EditReport, decode_along, decode_along_jit,
                   edit_contacts, edit_hip, eq6_loss, paused_hip, replace_hip, scale_speed, shifted_start)
from .patterns import (add_steps, check_pattern, load_pattern, pause_frames, remove_steps, runs, shift_timing,
                       stance_share, switch_legs)

__all__ = ["PAUSE_KEEP", "PAUSE_RAMP", "RESULT_NAMES", "SOLVERS", "STARTS", "EditReport", "add_steps", "check_pattern", "decode_along", "decode_along_jit", "edit_contacts", "edit_hip",
           "eq6_loss", "load_pattern", "pause_frames", "paused_hip", "remove_steps", "replace_hip", "runs", "scale_speed", "shift_timing",
           "shifted_start", "stance_share", "switch_legs"]
