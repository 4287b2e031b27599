import sys
from pathlib import Path

# the stand-in material lives next to the tests (no __init__.py under tests/)
sys.path.insert(0, str(Path(__file__).parent))
