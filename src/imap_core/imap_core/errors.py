"""One exception type for the plain functions of every module: `name` is the exception a request
replies with (`<module>::<name>`, or `genom::bad_input`), `detail` says why. A node turns it into
its reply in one place (the kit's GenomError carries the same two fields)."""
from __future__ import annotations


class NamedError(ValueError):
    def __init__(self, name: str, detail: str = ""):
        super().__init__(f"{name}: {detail}" if detail else name)
        self.name, self.detail = name, detail

