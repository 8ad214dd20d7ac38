"""Control through the hip (main paper §4): contact editing without a reference motion (Eq. 6, solved with
Optimistix through f_δ's smooth probability), speed scaling, hip replacement, and contact patterns.

In progress: the solve reaches f_δ's targets, but the manifold's decoding along the edited hip does not yet
step that way (``experiments/results/control/first-look/``); λ and σ are not chosen on validation clips yet
and the paper's Table 5 experiment is not written.
"""

from .edit import RESULT_NAMES, SOLVERS, EditReport, decode_along, decode_along_jit, edit_contacts, edit_hip, eq6_loss, replace_hip, scale_speed
from .patterns import add_steps, check_pattern, load_pattern, runs, switch_legs

__all__ = ["RESULT_NAMES", "SOLVERS", "EditReport", "add_steps", "check_pattern", "decode_along", "decode_along_jit", "edit_contacts", "edit_hip",
           "eq6_loss", "load_pattern", "replace_hip", "runs", "scale_speed", "switch_legs"]
