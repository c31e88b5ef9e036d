"""Installs the built zip as a user would (legacy add-on on 3.x, extension on 4.2+), enables it and
checks that everything registered."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bpy  # noqa: E402

from harness import EXTENSIONS, addon, addon_module_name, check, core, install_addon, main, package, test  # noqa: E402

OPERATORS = ("beltrami_curvature", "beltrami_smooth", "beltrami_fair_selection", "beltrami_fill_holes")


@test
def installs_from_zip_and_registers():
    name = install_addon()
    addons = bpy.context.preferences.addons
    check(name in addons, "%s not in preferences.addons after install (have %s)" % (name, list(addons.keys())))
    for op in OPERATORS:
        check(hasattr(bpy.types, "MESH_OT_" + op), "operator class MESH_OT_%s not registered" % op)
        getattr(bpy.ops.mesh, op).get_rna_type()  # raises when the operator is unknown
    check(hasattr(bpy.types, "VIEW3D_PT_beltrami"), "sidebar panel not registered")
    check(hasattr(bpy.types, "VIEW3D_MT_beltrami"), "menu not registered")
    where = os.path.dirname(sys.modules[name].__file__)
    check(where.startswith(os.environ["BLENDER_USER_SCRIPTS" if not EXTENSIONS else "BLENDER_USER_RESOURCES"]),
          "add-on loaded from %s, not from the temporary user folder" % where)
    return "module %s from %s" % (name, where)


@test
def bundled_package_loads():
    glue = core()
    check(glue.available(), "beltrami package unavailable: %s" % glue.unavailable_reason())
    pkg = package()
    addon_dir = os.path.dirname(addon().__file__)
    for module in (pkg, pkg._native):
        where = os.path.abspath(module.__file__)
        if EXTENSIONS:
            # Installed by Blender from the wheel the manifest lists, under the user's extensions.
            check(where.startswith(os.environ["BLENDER_USER_RESOURCES"]) and "site-packages" in where,
                  "%s not from the extension's wheel: %s" % (module.__name__, where))
        else:
            check(where.startswith(os.path.join(addon_dir, "vendor", "beltrami") + os.sep),
                  "%s not the add-on's bundled copy: %s" % (module.__name__, where))
    check(pkg.__version__ == glue.version() and pkg.__version__, "version %r" % pkg.__version__)
    return "beltrami %s from %s" % (pkg.__version__, os.path.dirname(pkg.__file__))


@test
def operators_register_and_undo():
    for op in OPERATORS:
        opts = getattr(bpy.types, "MESH_OT_" + op).bl_options
        check({"REGISTER", "UNDO"} <= set(opts), "%s has bl_options %s" % (op, set(opts)))


@test
def disable_and_enable_again():
    name = addon_module_name()
    bpy.ops.preferences.addon_disable(module=name)
    check(not hasattr(bpy.types, "MESH_OT_beltrami_curvature"), "operator still registered after disable")
    check(name not in bpy.context.preferences.addons, "still enabled after disable")
    bpy.ops.preferences.addon_enable(module=name)
    check(hasattr(bpy.types, "MESH_OT_beltrami_curvature"), "operator missing after re-enable")


@test
def package_errors_are_typed():
    # The compiled module raises the package's own exception classes, also where the add-on's
    # module name (legacy: ``beltrami``) hides the package's.
    pkg = package()
    import numpy as np
    p = np.zeros((3, 3), dtype=np.float64)
    p[1, 0] = p[2, 1] = 1.0
    try:
        pkg.curvature(p, np.array([[0.0, 1.0, 2.4]]))
    except pkg.InvalidInputError as e:
        check(e.argument == "F" and e.face == 0, "argument %r, face %r: %s" % (e.argument, e.face, e))
    else:
        raise AssertionError("a fractional vertex index was accepted")
    try:
        pkg.curvature(p, np.array([[0, 1, 2]]), scheme="no-such-scheme")
    except pkg.InvalidInputError as e:
        check("no-such-scheme" in e.message and e.kind, "error was %s: %s" % (e.kind, e.message))
    else:
        raise AssertionError("an unknown scheme was accepted")
    try:
        pkg.smooth(p, np.array([[0, 1, 2]]), steps=3, progress=lambda step, total: True)
    except pkg.Cancelled as e:
        check(e.kind == "cancelled", "kind %s" % e.kind)
    else:
        raise AssertionError("a progress callback returning True did not cancel")


main(__file__)
