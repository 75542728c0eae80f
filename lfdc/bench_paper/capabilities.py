"""Which parts of the paper's pipeline this build has (other branches add some of them).

The harness asks rather than assumes, so a row runs as soon as its part lands and says
"cannot run yet" with the reason until then.
"""

from __future__ import annotations

import importlib.util
import inspect


def learn_command_available() -> bool:
    """Whether ``lfdc learn`` (contact-skill learning) is in this build."""
    from lfdc.cli import app

    names = {c.name or (c.callback.__name__ if c.callback else "") for c in app.registered_commands}
    names |= {g.name or "" for g in app.registered_groups}
    return "learn" in names or importlib.util.find_spec("lfdc.cli.learn_commands") is not None


def eval_sensing_available() -> bool:
    """Whether ``lfdc eval`` (:func:`lfdc.runtime.evaluate.evaluate`) takes a sensing mode."""
    from lfdc.runtime.evaluate import evaluate

    return "sensing" in inspect.signature(evaluate).parameters


LEARN_MISSING = (
    "`lfdc learn` is not in this build (contact skills are learned on another branch, "
    "not merged yet)"
)
TRANSPORT_SKILL_MISSING = (
    "colour sorting runs the stored transport skill, which `lfdc learn` makes; "
    "`lfdc learn` is not in this build"
)
BASELINE_CONTACT_MISSING = (
    "the naive-SAC baseline (lfdc/runtime/baseline) covers the behaviour tasks only; "
    "a contact-task env for it is not written yet"
)
