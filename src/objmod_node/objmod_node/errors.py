"""The one exception type of ObjMod's plain functions: `name` (objmod::...) is what a request
replies with (imap_core's NamedError)."""
from imap_core.errors import NamedError


class ObjmodError(NamedError):
    pass
