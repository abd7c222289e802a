"""A `Component` rendered as GenoM3 `.gen` text (`imap list --gen MODULE` prints it).

The text is derived from the declaration the kit runs, so it cannot drift from it: ports with
their types, parameters, clients, tasks with their periods, and each request with its inputs and
outputs, task, codels, interrupts and throws.
"""
from __future__ import annotations

import textwrap

from .declaration import STOP_TIMEOUT, Activity, Component, qualified

KIT_FIELDS = ("success", "exception", "detail")  # every reply's status fields
WIDTH = 100


def _type(cls) -> str:
    return f"{cls.__module__.split('.')[0]}::{cls.__name__}"


def _exception(module: str, name: str) -> str:
    """A thrown exception as the module's own (bare) name, or another's full name."""
    full = qualified(module, name)
    return full.split("::", 1)[1] if full.startswith(module + "::") else full


def _period(seconds: float) -> str:
    return "aperiodic" if seconds <= 0 else f"period: {seconds * 1e3:g} ms"


def _signature(service) -> str:
    """name(in a, in b, out c): non-breaking spaces keep 'in a' on one line when wrapped."""
    ins = [f"in\xa0{f}" for f in service.type.Request.get_fields_and_field_types()]
    outs = [f"out\xa0{f}" for f in service.type.Response.get_fields_and_field_types() if f not in KIT_FIELDS]
    return f"{service.name}({', '.join(ins + outs)})"


def _request(component: Component, service) -> list[str]:
    attrs = []
    if isinstance(service, Activity):
        attrs.append(f"task: {service.task}")
        attrs.append("codels " + ", ".join(service.codels))
        if service.interrupts:
            attrs.append("interrupts " + ", ".join(service.interrupts))
        if service.queues:
            attrs.append("waits behind " + ", ".join(service.queues))
        if service.stop_timeout != STOP_TIMEOUT:
            attrs.append(f"stop within {service.stop_timeout:g} s")
    if service.validate:
        attrs.append(f"validate {service.validate.__name__}")
    if service.throws:
        attrs.append("throws " + ", ".join(_exception(component.name, t) for t in service.throws))
    kind = "activity" if isinstance(service, Activity) else "function"
    head = f"  {kind} {_signature(service)}" + (f" {{  -- {_type(service.type)}" if attrs else
                                                f";  -- {_type(service.type)}")
    lines = textwrap.wrap(head, width=WIDTH, subsequent_indent="      ", break_long_words=False)
    lines += textwrap.wrap("; ".join(attrs) + ";", width=WIDTH, initial_indent="    ",
                           subsequent_indent="      ", break_long_words=False) if attrs else []
    return [line.replace("\xa0", " ") for line in lines] + (["  };"] if attrs else [])


def render_gen(component: Component) -> str:
    """The `.gen` text of `component`: what it offers and needs, as GenoM3 writes it."""
    out = [f"component {component.name} {{"]
    out += [f"  port in  {_type(i.type)} {i.name} <- {i.topic};" for i in component.inputs]
    out += [f"  port out {_type(p.type)} {p.name};" for p in component.posters]
    out += [f"  parameter {k} = {v!r};" for k, v in component.parameters.items()]
    out += [f"  uses {_type(c.type)} {c.name} -> {c.service};" for c in component.clients]
    for t in component.tasks:
        period = _period(t.period)
        if t.period_parameter:
            period = f"period: parameter {t.period_parameter} (default {t.period * 1e3:g} ms)"
        codel = f"; permanent codel {t.permanent.__name__}" if t.permanent else ""
        out.append(f"  task {t.name} {{ {period}{codel} }};")
    for s in component.services:
        out += _request(component, s)
    out.append("  -- built-in: function abort_activity(in id); function kill(out stopped); "
               "port out genom_state;")
    out.append("};")
    return "\n".join(out)
