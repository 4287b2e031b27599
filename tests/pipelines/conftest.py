import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
import stages_for_tests  # noqa: E402,F401  (registers the t_* stages)

HERE = Path(__file__).parent


@pytest.fixture
def cache(tmp_path):
    from pipelines import Cache

    return Cache(tmp_path / "cache")
