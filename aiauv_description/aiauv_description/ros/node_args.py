"""A node's own command line while a node container builds it (``run_pipeline.sh --compose``).

A node of its own process takes its ROS arguments (namespace, ``--params-file``, ``-p``) from
the process's command line. Built by a container (:mod:`aiauv_description.ros.container`),
several nodes share one process, so each gets its own, as a component container's
``LoadNode`` request gives a component its own: inside :func:`composed`, :func:`node_options`
gives them as the node's ``cli_args`` without the process's global arguments, and
:func:`~aiauv_description.ros.node.declare_parameters` checks those parameter files.
No rclpy import.
"""
from __future__ import annotations

from contextlib import contextmanager
from typing import Any, Dict, Optional, Sequence

#: The ROS arguments of the node being built inside :func:`composed`, else None.
_BUILD_ARGS: Optional[list] = None


@contextmanager
def composed(ros_args: Sequence[str]):
    """Build a node (within this block) with the command line ``ros_args``."""
    global _BUILD_ARGS
    _BUILD_ARGS = list(ros_args)
    try:
        yield
    finally:
        _BUILD_ARGS = None


def build_args() -> Optional[list]:
    """The command line of the node being built inside :func:`composed`, else None."""
    return None if _BUILD_ARGS is None else list(_BUILD_ARGS)


def node_options() -> Dict[str, Any]:
    """Keyword arguments of ``rclpy.node.Node`` for the node being built: its own command
    line inside :func:`composed`, nothing (the process's arguments) otherwise."""
    if _BUILD_ARGS is None:
        return {}
    return {'cli_args': list(_BUILD_ARGS), 'use_global_arguments': False}
