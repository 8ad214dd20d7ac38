"""The command line's inference rules: a model's own, changed by ``--drift-gain``, ``--mode`` and the dial
flags, or the paper's with ``--paper-rules`` (refused beside any flag it sets)."""

from __future__ import annotations

from . import UsageError

__all__ = ["rule_flags", "rules_of", "model_job"]

_FLAGS = (("drift_gain", "--drift-gain"), ("trajectory_dial", "--trajectory-dial"), ("contact_dial", "--contact-dial"),
          ("style_dial", "--style-dial"), ("mode", "--mode"))


def rule_flags(args) -> dict | None:
    """The rules the flags of ``args`` set, checked before anything loads: ``{field: value}``, or None for
    ``--paper-rules``."""
    from ..core.rules import InferenceRules

    given = {name: getattr(args, name) for name, _ in _FLAGS if getattr(args, name, None) is not None}
    if getattr(args, "paper_rules", False):
        if given:
            flags = ", ".join(flag for name, flag in _FLAGS if name in given)
            raise UsageError(f"--paper-rules sets {flags} itself (the paper's rules: drift gain 0, the code dials, "
                             "velocity reconstruction); give one or the other")
        return None
    try:
        InferenceRules(**given)
    except ValueError as e:  # the field's message, with the flag's name for the field's
        msg = str(e)
        flag = next(((n, f) for n, f in _FLAGS if msg.startswith(n + " ")), None)
        raise UsageError(flag[1] + msg[len(flag[0]):] if flag else msg) from None
    return given


def rules_of(args, model):
    """The :class:`~jaxcontact.core.rules.InferenceRules` a command runs ``model`` by: the model's own with
    the flags' changes, or the paper's."""
    from ..core.rules import InferenceRules
    from ..pipeline import model_rules

    given = rule_flags(args)
    return InferenceRules.paper() if given is None else model_rules(model).replace(**given)


def model_job(args, load, output: bool = True):
    """What a command that runs a model does before its one call: the rule flags, the output path (with
    ``output``) and the skeleton map and units checked before anything loads, then the model from
    ``--checkpoint`` by ``load`` and its rules. Returns ``(model, rules, skeleton keywords)`` (the keywords
    for the ``*_motion`` functions)."""
    from . import check_output
    from .skeleton import skeleton_kw

    rule_flags(args)
    if output:
        check_output(args.output)
    skel = skeleton_kw(args)
    model = load(args.checkpoint)
    return model, rules_of(args, model), skel
