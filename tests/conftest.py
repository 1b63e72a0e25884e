import warnings
from pathlib import Path

import pytest

warnings.filterwarnings("ignore", message=".*package dir.*", category=UserWarning)

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


@pytest.fixture(scope="session")
def living_room_path() -> Path:
    return EXAMPLES / "scenes" / "living_room.yaml"


def loadable_robots() -> list[str]:
    """Bundled robots (all of them: a bundled robot that fails to load fails the test)."""
    from taskmatrix.robot.model import bundled_robots

    return bundled_robots()
