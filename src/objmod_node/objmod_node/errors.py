"""The one exception type of ObjMod's plain functions: `name` is what a request replies with."""


class ObjmodError(ValueError):
    def __init__(self, name: str, detail: str):
        super().__init__(f"{name}: {detail}")
        self.name, self.detail = name, detail
