"""Message definitions as rosbag2 writes them in MCAP schemas (encoding `ros2msg`): the type's
.msg text, then each dependency once, depth first, after a line of 80 '=' and `MSG: pkg/Type`.

A service event type `pkg/srv/T_Event` has no .msg file: its text is built from T.srv the way
rosidl defines it (`service_msgs/ServiceEventInfo info`, `T_Request[<=1] request`,
`T_Response[<=1] response`), with `pkg/T_Request` and `pkg/T_Response` from the .srv halves.
"""
from __future__ import annotations

import os
import re

from ament_index_python.packages import get_package_share_directory

SEPARATOR = "=" * 80
FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
              "int32", "uint32", "int64", "uint64", "string", "wstring"}


def _read(pkg: str, kind: str, name: str) -> str:
    with open(os.path.join(get_package_share_directory(pkg), kind, f"{name}.{kind}")) as f:
        return f.read()


def _srv_halves(pkg: str, srv: str) -> tuple[str, str]:
    text = _read(pkg, "srv", srv)
    cut = re.search(r"^---\s*$", text, flags=re.M)
    request, response = (text[:cut.start()], text[cut.end():]) if cut else (text, "")
    return request.strip("\n") + "\n", response.strip("\n") + "\n"


def _text(type_name: str) -> str:
    """The own text of 'pkg/Type', 'pkg/msg/Type', or a service's Request/Response/Event."""
    parts = type_name.split("/")
    pkg, name = parts[0], parts[-1]
    kind = parts[1] if len(parts) == 3 else "msg"
    for suffix in ("_Event", "_Request", "_Response"):
        if name.endswith(suffix) and (kind == "srv" or not os.path.exists(
                os.path.join(get_package_share_directory(pkg), "msg", f"{name}.msg"))):
            srv = name[: -len(suffix)]
            if suffix == "_Event":
                return (f"service_msgs/ServiceEventInfo info\n{pkg}/{srv}_Request[<=1] request\n"
                        f"{pkg}/{srv}_Response[<=1] response\n")
            request, response = _srv_halves(pkg, srv)
            return request if suffix == "_Request" else response
    return _read(pkg, "msg", name)


def dependencies(text: str, pkg: str) -> list[str]:
    found = set()
    for t in FIELD_TYPE.findall(text):
        if t in PRIMITIVES:
            continue
        found.add(t if "/" in t else f"{pkg}/{t}")
    return sorted(found)


def full_text(type_name: str) -> str:
    """The whole definition of a type, e.g. 'imap_interfaces/msg/Objects'."""
    seen = set()

    def append(name: str) -> str:
        out = _text(name)
        for dep in dependencies(out, name.split("/")[0]):
            if dep not in seen:
                seen.add(dep)
                out += f"\n{SEPARATOR}\nMSG: {dep}\n" + append(dep)
        return out

    return append(type_name)
