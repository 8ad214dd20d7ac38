"""The command line's inference rules: a model's own, changed by the flags of its
:class:`~jaxcontact.InferenceRules` fields, or the paper's with ``--paper-rules`` (refused beside any flag it
sets)."""

from __future__ import annotations

from . import UsageError

__all__ = ["rule_flags", "rules_of", "model_job"]


def rule_flags(args) -> dict | None:
    """The rules the flags of ``args`` set, checked before anything loads: ``{field: value}``, or None for
    ``--paper-rules``."""
    from ..core.rules import PAPER_RULES, InferenceRules

    flags = InferenceRules.flags()
    given = {name: getattr(args, name) for name in flags if getattr(args, name, None) is not None}
    if getattr(args, "paper_rules", False):
        if given:
            raise UsageError(f"--paper-rules sets {', '.join(flags[n] for n in given)} itself (the paper's rules: "
                             f"{PAPER_RULES}); give one or the other")
        return None
    try:
        InferenceRules(**given)
    except ValueError as e:  # the field's message, with the flag's name for the field's
        msg = str(e)
        name = next((n for n in flags if msg.startswith(n + " ")), None)
        raise UsageError(flags[name] + msg[len(name):] if name else msg) from None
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
