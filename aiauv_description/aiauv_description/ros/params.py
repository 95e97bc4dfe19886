"""Reading ROS 2 parameter files without rclpy (the cores' loaders and the nodes share them)."""
from __future__ import annotations

from pathlib import Path
from typing import Any, Dict, Union

import yaml


def read_section(path: Union[str, Path], node_name: str) -> Dict[str, Any]:
    """``ros__parameters`` of the section of ``node_name`` in a ROS 2 parameter file.

    Tried in order: ``node_name``, any key ending in ``/node_name`` (``/aiauv/ekf``,
    ``/**/ekf``), then the wildcard ``/**``.

    Raises
    ------
    ValueError
        No such section (the message names the file and the node).
    """
    with open(path, 'r', encoding='utf-8') as fh:
        data = yaml.safe_load(fh) or {}
    if isinstance(data, dict):
        keys = [k for k in data if isinstance(k, str) and
                (k == node_name or k.endswith('/' + node_name))] + ['/**']
        for key in keys:
            sec = data.get(key)
            if isinstance(sec, dict) and isinstance(sec.get('ros__parameters'), dict):
                return dict(sec['ros__parameters'])
    raise ValueError(f"{path}: no '{node_name}: ros__parameters:' section")
