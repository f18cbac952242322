"""Scene model: objects with poses and geometry, as in eq. (1) of the paper (S = (O, P, R))."""

from sceneman_cli.scene.model import Scene, SceneObject, load_scene, scene_from_data

__all__ = ["Scene", "SceneObject", "load_scene", "scene_from_data"]
