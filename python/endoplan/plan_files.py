"""Plan files from Python: ``load_plan(path)`` reads one (a TOML plan document written by
``endoplan --write-plan`` or by hand, or a ``--json`` document of the CLI) into ``plan``'s
keywords, and ``plan(plan=path, **overrides)`` runs it as ``endoplan --plan path`` does."""

import inspect
import re
import warnings

from . import _endoplan

_SWEEP_ONLY = {p["python"] for p in _endoplan.parameters() if p["python"] and p["scope"] == "sweep"}


def load_plan(path):
    """The plan in the file ``path`` as a dict of ``plan``'s (and ``sweep``'s) keywords; keys the
    file leaves out keep their defaults. A bad file raises ``ValueError`` naming the key."""
    return _endoplan.load_plan(str(path))


def with_plan_file(native):
    """``native`` (``plan`` or ``sweep``) taking ``plan=FILE`` too: the file's values, with the
    keywords given beside it over them (as flags beside ``endoplan --plan FILE``)."""

    def call(*args, plan=None, **kwargs):
        if plan is None:
            return native(*args, **kwargs)
        values = load_plan(plan)
        if getattr(native, "__name__", "") == "plan":
            values = {k: v for k, v in values.items() if k not in _SWEEP_ONLY}
        with warnings.catch_warnings():
            # A file holds every setting: only the keywords given here are warned of when they
            # change nothing (as the CLI notes only flags, not a plan file's values).
            for key in values.keys() - kwargs.keys():
                warnings.filterwarnings("ignore", message=re.escape(f"{key}="), category=UserWarning)
            return native(*args, **{**values, **kwargs})

    signature = inspect.signature(native)
    extra = inspect.Parameter("plan", inspect.Parameter.KEYWORD_ONLY, default=None)
    try:
        call.__signature__ = signature.replace(parameters=[*signature.parameters.values(), extra])
    except ValueError:
        call.__signature__ = signature
    call.__doc__ = native.__doc__
    call.__name__ = getattr(native, "__name__", "plan")
    call.__module__ = native.__module__
    return call
