"""Control through the hip (main paper §4): contact editing without a reference motion (Eq. 6, solved with
Optimistix through f_δ's smooth probability), speed scaling, hip replacement, and contact patterns.

The Python API is here; the command line, the Table 5 experiment and the choice of λ and σ by a sweep on
validation clips are not written yet.
"""

from .edit import SOLVERS, EditReport, decode_along, edit_contacts, edit_hip, eq6_loss, replace_hip, scale_speed
from .patterns import add_steps, check_pattern, load_pattern, runs, switch_legs

__all__ = ["SOLVERS", "EditReport", "add_steps", "check_pattern", "decode_along", "edit_contacts", "edit_hip",
           "eq6_loss", "load_pattern", "replace_hip", "runs", "scale_speed", "switch_legs"]
