"""Errors the pipeline reports to users.

Every error a user can fix (a bad scene, bad input, a damaged artefact) is a
:class:`PipelineError`; the CLI prints its message and exits with status 2, no
traceback. Anything else is a bug and keeps its traceback.
"""

from __future__ import annotations


class PipelineError(Exception):
    """An error with a message meant for the user of the CLI or the library."""


class SceneError(PipelineError, ValueError):
    """A scene file that does not parse or does not validate.

    ``problems`` holds one ``(field_path, value, message)`` triple per problem.
    """

    def __init__(self, source: str, problems: list[tuple[str, object, str]]):
        self.source = source
        self.problems = problems
        lines = [f"{source}: invalid scene"]
        for path, value, message in problems:
            shown = "" if value is _MISSING else f" = {value!r}"
            lines.append(f"  {path or '<top>'}{shown}: {message}")
        super().__init__("\n".join(lines))


class CorruptArtefact(PipelineError):
    """A cached artefact whose files do not match the checksums in its meta.json."""


class StageFailed(PipelineError):
    """A stage raised a ValueError on its input: the scene asked for something impossible."""


class _Missing:
    def __repr__(self) -> str:
        return "<missing>"


_MISSING = _Missing()
MISSING = _MISSING
