"""Scenes, the stage graph, the artefact cache, executors, studies and the CLI.

The only package that imports both :mod:`foamgeo` and :mod:`solvers`.

Example
-------
>>> from pipelines import load_scene, plan
>>> [p.name for p in plan(load_scene("lattice-report"))]
['lattice', 'randomise', 'morphology']
"""

from .artefact import Artefact
from .cache import Cache
from .errors import CorruptArtefact, PipelineError, SceneError, StageFailed
from .executors import DaskExecutor, LocalExecutor
from .graph import plan
from .registry import Params, stage
from .run import RunResult, grid, run_scene, run_sweep
from .scene import Scene, load_scene, scene_from_dict

__all__ = [
    "Artefact",
    "Cache",
    "CorruptArtefact",
    "DaskExecutor",
    "LocalExecutor",
    "Params",
    "PipelineError",
    "RunResult",
    "Scene",
    "SceneError",
    "StageFailed",
    "grid",
    "load_scene",
    "plan",
    "run_scene",
    "run_sweep",
    "scene_from_dict",
    "stage",
]
