"""The sidebar panel, the menus, and registration."""

import bpy

from . import core, operators


class VIEW3D_PT_beltrami(bpy.types.Panel):
    bl_label = "Beltrami"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Beltrami"

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        return obj is not None and obj.type == "MESH"

    def draw(self, context):
        layout = self.layout
        if not core.available():
            layout.label(text=core.unavailable_reason() or "beltrami package unavailable", icon="ERROR")
            return
        col = layout.column(align=True)
        col.operator(operators.MESH_OT_beltrami_curvature.bl_idname, icon="COLOR")
        col.operator(operators.MESH_OT_beltrami_smooth.bl_idname, icon="MOD_SMOOTH")
        col.operator(operators.MESH_OT_beltrami_fair_selection.bl_idname, icon="SMOOTHCURVE")
        col.operator(operators.MESH_OT_beltrami_fill_holes.bl_idname, icon="MOD_REMESH")
        layout.label(text="core " + core.version())


class VIEW3D_MT_beltrami(bpy.types.Menu):
    bl_label = "Beltrami"
    bl_idname = "VIEW3D_MT_beltrami"

    def draw(self, context):
        for cls in operators.CLASSES:
            self.layout.operator(cls.bl_idname)


def _menu(self, context):
    self.layout.separator()
    self.layout.menu(VIEW3D_MT_beltrami.bl_idname)


CLASSES = operators.CLASSES + (VIEW3D_PT_beltrami, VIEW3D_MT_beltrami)
MENUS = ("VIEW3D_MT_edit_mesh", "VIEW3D_MT_object")


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    for name in MENUS:
        getattr(bpy.types, name).append(_menu)


def unregister():
    for name in MENUS:
        getattr(bpy.types, name).remove(_menu)
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
