"""Moving mesh data between Blender and contiguous numpy arrays with ``foreach_get``/``foreach_set``.

Blender 4.x keeps positions in the generic ``position`` attribute and face corners in
``.corner_vert``; 3.x in ``vertices.co`` and ``loops.vertex_index``. Quads and n-gons are triangulated
by Blender's own loop triangles for the computation only: vertex indices are unchanged, so
per-vertex results map straight back onto the original mesh.
"""

import bpy
import numpy as np

MODERN = bpy.app.version >= (4, 0, 0)


def _attribute(mesh, name):
    try:
        return mesh.attributes[name]
    except (KeyError, TypeError):
        return None


def positions(mesh):
    """Vertex positions, (N, 3) float64."""
    n = len(mesh.vertices)
    co = np.empty(3 * n, dtype=np.float32)
    attr = _attribute(mesh, "position") if MODERN else None
    if attr is not None:
        attr.data.foreach_get("vector", co)
    else:
        mesh.vertices.foreach_get("co", co)
    return co.astype(np.float64).reshape(n, 3)


def set_positions(mesh, p):
    """Writes (N, 3) positions back (Blender stores float32)."""
    co = np.ascontiguousarray(p, dtype=np.float32).ravel()
    attr = _attribute(mesh, "position") if MODERN else None
    if attr is not None:
        attr.data.foreach_set("vector", co)
    else:
        mesh.vertices.foreach_set("co", co)
    mesh.update()


def corner_verts(mesh):
    """The vertex of every face corner, (L,) int32."""
    out = np.empty(len(mesh.loops), dtype=np.int32)
    attr = _attribute(mesh, ".corner_vert") if MODERN else None
    if attr is not None:
        attr.data.foreach_get("value", out)
    else:
        mesh.loops.foreach_get("vertex_index", out)
    return out


def triangles(mesh):
    """Blender's triangulation of every face, (F, 3) uint32 in vertex indices."""
    mesh.calc_loop_triangles()
    nt = len(mesh.loop_triangles)
    if MODERN:
        loops = np.empty(3 * nt, dtype=np.int32)
        mesh.loop_triangles.foreach_get("loops", loops)
        tris = corner_verts(mesh)[loops]
    else:
        tris = np.empty(3 * nt, dtype=np.int32)
        mesh.loop_triangles.foreach_get("vertices", tris)
    return tris.astype(np.uint32).reshape(nt, 3)


def selected_vertices(mesh):
    """The vertex selection, (N,) bool (read in Object mode, after leaving Edit mode)."""
    sel = np.zeros(len(mesh.vertices), dtype=bool)
    mesh.vertices.foreach_get("select", sel)
    return sel


def _point_attribute(mesh, name, data_type):
    """The POINT attribute ``name`` of ``data_type``: an existing one is reused, never duplicated;
    one of another type or domain is replaced (``attributes.new`` would add ``name.001``)."""
    attr = mesh.attributes.get(name)
    if attr is not None and (attr.data_type != data_type or attr.domain != "POINT"):
        mesh.attributes.remove(attr)
        attr = None
    if attr is None:
        attr = mesh.attributes.new(name, data_type, "POINT")
    return attr


def set_point_float(mesh, name, values):
    """A float POINT attribute named ``name`` (reused when it exists)."""
    attr = _point_attribute(mesh, name, "FLOAT")
    attr.data.foreach_set("value", np.ascontiguousarray(values, dtype=np.float32))
    return attr


def set_point_bool(mesh, name, values):
    """A boolean POINT attribute (reused when it exists)."""
    attr = _point_attribute(mesh, name, "BOOLEAN")
    attr.data.foreach_set("value", np.ascontiguousarray(values, dtype=bool))
    return attr


def set_point_vector(mesh, name, vectors):
    """A 3D vector POINT attribute from ``(N, 3)`` values (reused when it exists)."""
    attr = _point_attribute(mesh, name, "FLOAT_VECTOR")
    attr.data.foreach_set("vector", np.ascontiguousarray(vectors, dtype=np.float32).ravel())
    return attr


def set_point_color(mesh, name, rgba):
    """A float colour POINT attribute made the active and rendered colour (reused when it exists)."""
    attr = mesh.color_attributes.get(name)
    if attr is not None and (attr.data_type != "FLOAT_COLOR" or attr.domain != "POINT"):
        mesh.color_attributes.remove(attr)
        attr = None
    if attr is None:
        attr = mesh.color_attributes.new(name, "FLOAT_COLOR", "POINT")
    attr.data.foreach_set("color", np.ascontiguousarray(rgba, dtype=np.float32).ravel())
    colors = mesh.color_attributes
    if hasattr(colors, "active_color_name"):  # 3.5+
        colors.active_color_name = name
        colors.default_color_name = name
    else:
        colors.active_color = attr
        index = list(colors).index(attr)
        colors.render_color_index = index
    mesh.update()
    return attr


def append_triangles(mesh, new_positions, new_triangles):
    """Appends vertices and triangle faces to ``mesh`` (the original elements stay as they were)."""
    nv = len(new_positions)
    nt = len(new_triangles)
    v0 = len(mesh.vertices)
    l0 = len(mesh.loops)
    p0 = len(mesh.polygons)
    mesh.vertices.add(nv)
    mesh.loops.add(3 * nt)
    mesh.polygons.add(nt)
    co = positions(mesh)
    co[v0:] = new_positions
    set_positions(mesh, co)
    corners = corner_verts(mesh)
    corners[l0:] = np.asarray(new_triangles, dtype=np.int32).ravel()
    mesh.loops.foreach_set("vertex_index", corners)
    starts = np.empty(len(mesh.polygons), dtype=np.int32)
    mesh.polygons.foreach_get("loop_start", starts)
    starts[p0:] = l0 + 3 * np.arange(nt, dtype=np.int32)
    mesh.polygons.foreach_set("loop_start", starts)
    if not MODERN:
        totals = np.empty(len(mesh.polygons), dtype=np.int32)
        mesh.polygons.foreach_get("loop_total", totals)
        totals[p0:] = 3
        mesh.polygons.foreach_set("loop_total", totals)
    mesh.update(calc_edges=True)
    mesh.validate()
