"""beltrami for Blender: convergent discrete Laplace–Beltrami operators, curvature and fairing flows.

The package is both a legacy add-on (``bl_info``, Blender 3.4+) and a 4.2+ extension
(``blender_manifest.toml``). Only relative imports are used, so it works under either module name.
The computations are the ``beltrami`` Python package's, reached through ``core.py`` (the wheel on
4.2+, a bundled copy in the legacy zip). Importing this needs no Blender; the Blender parts are
imported by :func:`register`.
"""

bl_info = {
    "name": "Beltrami",
    "author": "beltrami contributors",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > Beltrami; Mesh and Object menus",
    "description": "Curvature, smoothing flows and fairing by convergent discrete Laplace-Beltrami operators",
    "category": "Mesh",
}


def register():
    from . import ui

    ui.register()


def unregister():
    from . import ui

    ui.unregister()
