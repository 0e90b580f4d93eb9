"""Every public class, function, method and property of the wheel has a runtime docstring
(what `help()` and a notebook's `?` show), not only the type stubs."""

import inspect

from pbd import dmp, dualarm, learn, log, quat


def public_members():
    for module in (dmp, dualarm, learn, log, quat):
        for name in dir(module):
            obj = getattr(module, name)
            if name.startswith("_") or inspect.ismodule(obj) or not callable(obj):
                continue
            yield f"{module.__name__}.{name}", obj
            if inspect.isclass(obj):
                for attr, value in vars(obj).items():
                    if not attr.startswith("_"):
                        yield f"{module.__name__}.{name}.{attr}", value


def test_every_public_member_has_a_docstring():
    members = dict(public_members())
    assert len(members) > 200  # the walk found the wheel's members
    missing = [name for name, obj in members.items() if not (getattr(obj, "__doc__", None) or "").strip()]
    assert not missing, f"{len(missing)} public members without a docstring: {missing}"
