"""genom: a GenoM-like module kit on rclpy (declaration in `declaration`, runtime in `module`)."""
from .declaration import (ETHER, Activity, BadInput, Client, Component, Control, GenomError, Input,
                          Pause, Poster, Task)

__all__ = ["ETHER", "Activity", "BadInput", "Client", "Component", "Control", "GenomError", "Input", "Pause",
           "Poster", "Task", "main"]


def main(component: Component, args=None) -> None:
    """Console-script entry of a module: run one instance until Ctrl-C or `kill`."""
    import rclpy

    from .module import Module, spin

    rclpy.init(args=args)
    try:
        spin([Module(component)])
    finally:
        rclpy.try_shutdown()
