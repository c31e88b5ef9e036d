"""Installs the built zip as a user would (legacy add-on on 3.x, extension on 4.2+), enables it and
checks that everything registered."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bpy  # noqa: E402

from harness import EXTENSIONS, addon_module_name, check, install_addon, main, native, test  # noqa: E402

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
def bundled_native_core_loads():
    nat = native()
    check("BELTRAMI_LIBRARY" not in os.environ, "BELTRAMI_LIBRARY must not be set for this test")
    check(nat.available(), "native core unavailable: %s" % nat.unavailable_reason())
    path = nat.library_path()
    check(os.sep + "lib" + os.sep in path and path.startswith(os.path.dirname(nat.__file__)),
          "library not the bundled one: %s" % path)
    missing = nat.missing_functions()
    check(not missing, "the library lacks %s" % missing)
    return "core %s" % nat.version()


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
def native_rejects_wrong_dtype_before_c():
    nat = native()
    import numpy as np
    p = np.zeros((3, 3), dtype=np.float64)
    p[1, 0] = p[2, 1] = 1.0
    lib = nat.load()
    try:
        lib.mesh_new(p.astype(np.float32).ravel(), 9, np.array([0, 1, 2], dtype=np.uint32), 3, None)
    except Exception as e:  # ctypes.ArgumentError from the ndpointer check
        check("argument 1" in str(e), "unexpected error text: %s" % e)
    else:
        raise AssertionError("a float32 array was passed to C")
    try:
        nat.curvature(p, np.array([[0, 1, 2]]), scheme="no-such-scheme")
    except nat.BeltramiError as e:
        check(e.status == "invalid option" and "no-such-scheme" in e.message, "error was %s: %s" % (e.status, e.message))
    else:
        raise AssertionError("an unknown scheme was accepted")


main(__file__)
