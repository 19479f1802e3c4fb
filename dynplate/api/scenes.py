"""What a command's ``scene`` argument may be: a Scene, or the path of a scene file with ``--set``
overrides, and the tolerance a command asks of it."""

from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from dynplate.core.scene import Scene, load_scene, with_tolerance
from dynplate.core.validation import check_tolerance

SceneLike = Scene | str | Path


def as_scene(scene: SceneLike, overrides: Sequence[str] = (), tolerance: float | None = None) -> Scene:
    """``scene`` itself, or the file it names read with ``overrides`` ("section.key=value"); with
    ``tolerance`` as its ``numerics.tolerance``."""
    if not isinstance(scene, Scene):
        scene = load_scene(scene, tuple(overrides))
    elif overrides:
        raise TypeError("overrides apply to a scene file; edit a Scene with dataclasses.replace")
    return with_tolerance(scene, None if tolerance is None else check_tolerance("tolerance", tolerance))


def with_sensitivities(scene: Scene, sensitivities: bool | None) -> Scene:
    """``scene`` with ``numerics.sensitivities`` set to ``sensitivities`` (None: as the scene has it)."""
    if sensitivities is None or sensitivities == scene.numerics.sensitivities:
        return scene
    return replace(scene, numerics=replace(scene.numerics, sensitivities=bool(sensitivities)))


def scene_name(scene: SceneLike) -> str:
    """A short name for progress bars: the file's name, or the scene's shape."""
    return Path(scene).name if not isinstance(scene, Scene) else scene.platelet.shape
