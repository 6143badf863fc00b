"""Where the real data the tests read sits: ``data/`` at the repository root (see data/README.md).

A plain module rather than conftest constants: ``tests/api/conftest.py`` shadows the name
``conftest`` on sys.path, so test modules import these paths from here.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["DATA", "FARSITE", "MOVINGAI", "REPO", "TURTLEBOT"]

REPO = Path(__file__).resolve().parent.parent
DATA = REPO / "data"
MOVINGAI = DATA / "movingai"
FARSITE = DATA / "farsite"
TURTLEBOT = DATA / "ros" / "turtlebot3_world" / "map.yaml"
