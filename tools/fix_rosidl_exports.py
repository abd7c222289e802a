"""Rewrite the manylinux build paths that the ros-jazzy wheels leak into rosidl cmake exports.

ENVIRONMENT.md: about 20 `share/*/cmake/*__rosidl_generator_pyExport.cmake` files name
`/opt/python/cpXY-cpXY/include/pythonX.Y` and `.../site-packages/numpy/_core/include`; rosidl's
generate step then fails with "includes non-existent path". Point them at this venv instead.
Idempotent: a fixed file has nothing left to rewrite.
"""
import pathlib
import re
import sys
import sysconfig

import numpy

PY_INCLUDE = re.compile(r"/opt/python/cp\d+-cp\d+/include/python3\.\d+")
NP_INCLUDE = re.compile(r"/opt/python/cp\d+-cp\d+/lib/python3\.\d+/site-packages/numpy/_core/include")


def main(venv: str) -> None:
    fixed = 0
    for path in pathlib.Path(venv, "share").glob("*/cmake/*Export*.cmake"):
        text = path.read_text()
        new = NP_INCLUDE.sub(numpy.get_include(), text)
        new = PY_INCLUDE.sub(sysconfig.get_paths()["include"], new)
        if new != text:
            path.write_text(new)
            fixed += 1
    if fixed:
        print(f"setup: fixed build paths in {fixed} rosidl export files")


if __name__ == "__main__":
    main(sys.argv[1])
