"""Renders the add-on's curvature colours headless with Workbench into a PNG (scripts/render-screenshot):
Suzanne, subdivided twice, coloured by the signed mean curvature (Xu's fitting operator)."""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bpy  # noqa: E402

from harness import activate, addon, fresh_scene  # noqa: E402

out = os.path.abspath(sys.argv[sys.argv.index("--") + 1])
fresh_scene()
for extra in list(bpy.data.cameras) + list(bpy.data.lights):
    (bpy.data.cameras if isinstance(extra, bpy.types.Camera) else bpy.data.lights).remove(extra)
bpy.ops.mesh.primitive_monkey_add(size=2.0)
obj = activate(bpy.context.active_object)
mod = obj.modifiers.new("Subdivision", "SUBSURF")
mod.levels = 2
bpy.ops.object.modifier_apply(modifier=mod.name)
bpy.ops.object.shade_smooth()
obj.rotation_euler = (0.0, 0.0, math.radians(20.0))
addon()
bpy.ops.mesh.beltrami_curvature(scheme=os.environ.get("BELTRAMI_SCHEME", "fitting"), percentile=85.0)

scene = bpy.context.scene
cam_data = bpy.data.cameras.new("Camera")
cam = bpy.data.objects.new("Camera", cam_data)
scene.collection.objects.link(cam)
cam.location = (1.3, -6.6, 0.5)
cam.rotation_euler = (math.radians(87), 0.0, math.radians(11))
cam_data.lens = 55
scene.camera = cam
engine = "BLENDER_WORKBENCH"
scene.render.engine = engine
shading = scene.display.shading
shading.light = "STUDIO"
shading.color_type = "VERTEX"
shading.show_specular_highlight = False
scene.view_settings.view_transform = "Standard"
scene.render.resolution_x = 960
scene.render.resolution_y = 720
scene.render.resolution_percentage = 100
scene.render.film_transparent = False
world = scene.world or bpy.data.worlds.new("World")
scene.world = world
world.color = (0.92, 0.92, 0.92)
scene.render.image_settings.file_format = "PNG"
scene.render.filepath = out
bpy.ops.render.render(write_still=True)
print("wrote", out)
