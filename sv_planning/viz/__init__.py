"""See swept volumes, scenes and planned paths in 3D: pages that open offline.

A page is a meshcat scene in one HTML file, with meshcat's viewer JavaScript inside it:
no server, no network. Robots are drawn with Pinocchio's ``MeshcatVisualizer`` from
their visual meshes (collision geometry where the URDF has none); a swept volume is the
boundary of its occupied cubes, as one mesh. Needs the ``viz`` extra
(``pip install 'sv-planning[viz]'``, which brings meshcat); a PNG needs headless Chromium.

Typical use::

    from sv_planning import load_robot
    from sv_planning.viz import path_page, save_html, save_png, sweep_page

    robot = load_robot("panda")
    page = sweep_page(robot, q1, q2)           # cubes from SweptVolumeLabeler
    save_html(page, "sweep.html")
    save_png(page, "sweep.png")                # headless Chromium
    save_html(path_page(robot, scene, {"SV′": sv_path, "Euclidean": path}), "plan.html")
"""

from .browser import find_chromium, save_png
from .drawing import MESH_DETAIL, RobotDrawing, simplify, visual_model
from .page import Page, VizError, require_meshcat, save_html
from .pages import path_cells, path_page, sweep_page
from .surface import DIRECTIONS, CellsError, boundary_faces, cube_surface

__all__ = [
    "DIRECTIONS",
    "MESH_DETAIL",
    "CellsError",
    "Page",
    "RobotDrawing",
    "VizError",
    "boundary_faces",
    "cube_surface",
    "find_chromium",
    "path_cells",
    "path_page",
    "require_meshcat",
    "save_html",
    "save_png",
    "simplify",
    "sweep_page",
    "visual_model",
]
