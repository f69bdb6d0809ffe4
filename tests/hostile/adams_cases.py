"""Real Adams runs of ../shared/adams as robot configurations for the hostile tests.

The SCARA mapping is the one of ``tests/test_adams_map.py`` (derived there from
scara.adm), written out as a YAML file so that the tests can drive the CLI.
"""

from __future__ import annotations

from pathlib import Path

import yaml
from real_adams import SCARA_CM, SCARA_IP, SCARA_MASS, SCARA_REULER, scara_dict  # noqa: F401

ROOT = Path(__file__).resolve().parents[2]
ADAMS = ROOT.parent / "shared" / "adams"
PAPER_CONFIG = ROOT / "configs" / "paper_robot.yaml"
PAPER_ADAMS_CONFIG = ROOT / "configs" / "paper_robot_adams.yaml"


def write_config(raw: dict, path: Path) -> Path:
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path
