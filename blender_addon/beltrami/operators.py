"""The add-on's operators: curvature attributes, smoothing flows, fairing a selection, filling holes.

Each works in Object mode (the whole mesh) and Edit mode (only the selected vertices move; the rest are
pinned). The mesh is written only when the core succeeded, so an error leaves it as it was.
"""

import threading

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty
import numpy as np

from . import colormap, core, meshdata
from .option_docs import DOCS

MEAN = "mean_curvature"
GAUSSIAN = "gaussian_curvature"
VALID = "curvature_valid"
COLOR = "mean_curvature_color"
KAPPA_MAX = "principal_curvature_max"
KAPPA_MIN = "principal_curvature_min"
DIRECTION_MAX = "principal_direction_max"
DIRECTION_MIN = "principal_direction_min"
PRINCIPAL_VALID = "principal_valid"

_SCHEME_ITEMS = [
    ("jet", "Jet", "Cazals–Pouget weighted quartic osculating jet on the two-ring; converges on any connectivity"),
    ("meyer", "Meyer (Δ⁴)", "Mixed Voronoi cotangent operator; converges at valence 6 under Theorem 2.1"),
    ("fitting", "Quadratic fitting (Δᶠ)", "Xu's fitting operator on the one-ring; convergent"),
    ("fitting-2ring", "Fitting, 2-ring", "Δᶠ on the two-ring; convergent at valence 3 and 4 too"),
    ("direct", "Direct (Δᴰ)", "Xu's direct discretization of the Gauss formula"),
    ("averaged-gradient", "Averaged gradient (Δᴬ)", "Indirect operator on the averaged gradient"),
    ("loop-gradient", "Loop gradient (Δᴸ)", "Indirect operator on the Loop limit gradient"),
    ("auto", "Auto", "Per vertex, an operator whose convergence conditions hold there"),
    ("desbrun", "Desbrun (Δ³)", "Cotangent weights over the one-ring area / 3"),
    ("mayer", "Mayer (Δ²)", "Mayer's discretization"),
    ("polthier", "Polthier", "Unnormalised cotangent weights"),
    ("umbrella-cot", "Umbrella, cotangent", "Normalised cotangent umbrella (Δ¹ family)"),
    ("umbrella-edge", "Umbrella, edge length", "Umbrella with weights |p_i - p_j|^alpha (Δ¹ family)"),
    ("umbrella-area", "Umbrella, area", "Umbrella with area weights (Δ¹ family)"),
    ("umbrella-uniform", "Umbrella, uniform", "Taubin's uniform umbrella (Δ¹ family)"),
]

# Tooltips are the core's own descriptions (option_docs.py, generated from the Rust docs).
_FLOW_ITEMS = [
    ("mcf", "Mean curvature", DOCS["Flow::MeanCurvature"]),
    ("amcf", "Averaged mean curvature", DOCS["Flow::AveragedMeanCurvature"]),
    ("sdf", "Surface diffusion", DOCS["Flow::SurfaceDiffusion"]),
    ("willmore", "Willmore", DOCS["Flow::Willmore"]),
]
_FAIR_FLOW_ITEMS = [_FLOW_ITEMS[2], _FLOW_ITEMS[3]]
# Hole filling's default, as the command line's and the library's: the fair surface solved directly.
_FILL_FLOW_ITEMS = [
    ("steady", "Steady state", "Solve the fair surface directly (Δᵏx = 0 for the continuity), no time step"),
] + _FAIR_FLOW_ITEMS
# The add-on chooses its own step for 0 (_auto_dt) before the core sees it.
_FAIR_DT = DOCS["FairOptions::dt"].split(";")[0] + ". 0: automatic, scaled to the mesh size"
_CONTINUITY_ITEMS = [
    ("g1", "G¹", DOCS["Continuity::G1"] + " The ring outside the region stays fixed too"),
    ("g0", "G⁰", DOCS["Continuity::G0"] + " Only the region's border stays fixed"),
]


def _scheme_prop(default="meyer"):
    return EnumProperty(name="Scheme", items=_SCHEME_ITEMS, default=default)


def _alpha_prop():
    return FloatProperty(name="Alpha", default=-1.0, description="Exponent of the edge-length umbrella")


class _ModeGuard:
    """Leaves Edit mode for the duration (mesh data is only current in Object mode) and returns."""

    def __init__(self, obj):
        self.obj = obj
        self.was_edit = obj.mode == "EDIT"

    def __enter__(self):
        if self.was_edit:
            bpy.ops.object.mode_set(mode="OBJECT")
        return self

    def __exit__(self, *exc):
        if self.was_edit:
            bpy.ops.object.mode_set(mode="EDIT")


def _poll_mesh(context):
    obj = context.active_object
    return obj is not None and obj.type == "MESH" and obj.mode in {"OBJECT", "EDIT"}


def _error_text(e):
    kind = getattr(e, "kind", None)
    if kind:
        return "beltrami: %s (%s)" % (e.message, kind.replace("_", " "))
    return "beltrami: %s" % e


def _show_colors(context):
    screen = getattr(context, "screen", None)
    if screen is None:
        return
    for area in screen.areas:
        if area.type == "VIEW_3D":
            for space in area.spaces:
                if space.type == "VIEW_3D" and space.shading.type == "SOLID":
                    space.shading.color_type = "VERTEX"
            area.tag_redraw()


def _principal(package, mesh):
    """``(k_max, k_min, d_max, d_min, valid)`` of the osculating jet; zeros where it is undefined."""
    d_max, d_min, k_max, k_min = package.principal_curvatures(mesh)
    # The package's directions are unit where the jet is defined and zero elsewhere, so they tell
    # the valid vertices without a second fit for ``vertex_status(scheme="jet")``.
    valid = np.linalg.norm(d_max, axis=1) > 0.5
    column = valid[:, None]
    return (np.where(valid, k_max, 0.0), np.where(valid, k_min, 0.0),
            np.where(column, d_max, 0.0), np.where(column, d_min, 0.0), valid)


def _write_principal(mesh, principal):
    k_max, k_min, d_max, d_min, valid = principal
    meshdata.set_point_float(mesh, KAPPA_MAX, k_max)
    meshdata.set_point_float(mesh, KAPPA_MIN, k_min)
    meshdata.set_point_vector(mesh, DIRECTION_MAX, d_max)
    meshdata.set_point_vector(mesh, DIRECTION_MIN, d_min)
    meshdata.set_point_bool(mesh, PRINCIPAL_VALID, valid)


class MESH_OT_beltrami_curvature(bpy.types.Operator):
    """Mean and Gaussian curvature as vertex attributes, a diverging colour map of H, and the
    principal curvatures and directions of the osculating jet"""

    bl_idname = "mesh.beltrami_curvature"
    bl_label = "Curvature"
    bl_options = {"REGISTER", "UNDO"}

    scheme: _scheme_prop("jet")
    alpha: _alpha_prop()
    principal: BoolProperty(
        name="Principal curvatures",
        default=True,
        description="Also write κ_max ≥ κ_min and their unit directions from the osculating jet "
        "(principal_curvature_max/min, principal_direction_max/min, principal_valid), whatever the scheme",
    )
    percentile: FloatProperty(
        name="Clip percentile",
        default=95.0,
        min=50.0,
        max=100.0,
        description="Colours saturate at this percentile of |H| over the valid vertices",
    )

    @classmethod
    def poll(cls, context):
        return _poll_mesh(context)

    def execute(self, context):
        obj = context.active_object
        with _ModeGuard(obj):
            mesh = obj.data
            try:
                package = core.load()
                m = package.Mesh(meshdata.positions(mesh), meshdata.triangles(mesh))
                c = package.curvature(m, scheme=self.scheme, alpha=self.alpha)
                principal = _principal(package, m) if self.principal else None
            except core.expected_errors() as e:
                self.report({"ERROR"}, _error_text(e))
                return {"CANCELLED"}
            meshdata.set_point_float(mesh, MEAN, c.mean)
            meshdata.set_point_float(mesh, GAUSSIAN, c.gaussian)
            meshdata.set_point_bool(mesh, VALID, c.valid)
            limit = colormap.robust_limit(c.mean, c.valid, self.percentile)
            meshdata.set_point_color(mesh, COLOR, colormap.diverging(c.mean, c.valid, limit))
            if principal is not None:
                _write_principal(mesh, principal)
        _show_colors(context)
        invalid = int((~c.valid).sum())
        message = "beltrami: H in [%.4g, %.4g], colours clipped at ±%.4g; %d invalid vertices" % (
            c.mean[c.valid].min() if c.valid.any() else 0.0,
            c.mean[c.valid].max() if c.valid.any() else 0.0, limit, invalid)
        if principal is not None:
            message += "; %d without principal curvatures" % int((~principal[4]).sum())
        findings = core.summarize_defects(m.defects)
        if findings:
            # Defects are handled per vertex, not refused: say what was found.
            self.report({"WARNING"}, "%s; mesh defects: %s" % (message, findings))
        else:
            self.report({"INFO"}, message)
        return {"FINISHED"}


#: Flow jobs running on worker threads (modal operators); the panel and tests can look at them.
RUNNING = set()


class _FlowJob:
    """One call into the core on a worker thread; the progress callback only records and asks
    whether to stop, so Blender's data is touched on the main thread alone."""

    def __init__(self, fn):
        self.fn = fn
        self.step = 0
        self.total = 0
        self.cancel = False
        self.result = None
        self.error = None
        self.thread = threading.Thread(target=self._run, daemon=True)

    def progress(self, step, total):
        self.step, self.total = step, total
        return self.cancel  # true stops the core (beltrami.Cancelled)

    def _run(self):
        try:
            self.result = self.fn(self.progress)
        except BaseException as e:
            self.error = e


class _FlowOperator:
    """Shared by the smoothing and fairing operators: synchronous ``execute`` (scripts, redo panel,
    background), and a modal ``invoke`` that runs the core on a thread with progress in the status
    bar and Esc to cancel."""

    _timer = None
    _job = None

    def prepare(self, context, mesh, p, t):
        """Returns a function ``progress -> new positions``, or a string to report as an error."""
        raise NotImplementedError

    def _start(self, context):
        obj = context.active_object
        self._obj = obj  # the object the result belongs to, whatever becomes active meanwhile
        self._guard = _ModeGuard(obj)
        self._guard.__enter__()
        mesh = obj.data
        try:
            p = meshdata.positions(mesh)
            t = meshdata.triangles(mesh)
            run = self.prepare(context, mesh, p, t)
        except core.expected_errors() as e:
            run = _error_text(e)
        if isinstance(run, str):
            self._guard.__exit__()
            self.report({"ERROR"}, run)
            return None
        return run

    def _finish(self, context, result, error):
        try:
            if core.available() and isinstance(error, core.load().Cancelled):
                self.report({"WARNING"}, "beltrami: cancelled; the mesh is unchanged")
                return {"CANCELLED"}
            if error is not None:
                if not isinstance(error, core.expected_errors()):
                    raise error
                self.report({"ERROR"}, _error_text(error))
                return {"CANCELLED"}
            self.apply(self._obj.data, result)
            return {"FINISHED"}
        finally:
            self._guard.__exit__()

    def apply(self, mesh, result):
        meshdata.set_positions(mesh, result)

    def execute(self, context):
        run = self._start(context)
        if run is None:
            return {"CANCELLED"}
        wm = context.window_manager
        state = {"began": False}

        def progress(step, total):
            if not state["began"]:
                wm.progress_begin(0, max(total, 1))
                state["began"] = True
            wm.progress_update(step)
            return False  # go on

        result, error = None, None
        try:
            result = run(progress)
        except BaseException as e:
            error = e
        finally:
            if state["began"]:
                wm.progress_end()
        return self._finish(context, result, error)

    def invoke(self, context, event):
        if bpy.app.background or context.window is None:
            return self.execute(context)
        run = self._start(context)
        if run is None:
            return {"CANCELLED"}
        self._job = _FlowJob(run)
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.modal_handler_add(self)
        RUNNING.add(self._job)
        self._job.thread.start()
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        job = self._job
        if event.type == "ESC":
            job.cancel = True
        if event.type == "TIMER":
            if job.thread.is_alive():
                text = "beltrami: step %d of %d (Esc to cancel)" % (job.step, job.total or 0)
                context.workspace.status_text_set(text)
                return {"RUNNING_MODAL"}
            context.window_manager.event_timer_remove(self._timer)
            context.workspace.status_text_set(None)
            RUNNING.discard(job)
            return self._finish(context, job.result, job.error)
        return {"RUNNING_MODAL"}


_FOURTH_ORDER = ("sdf", "willmore")


def _auto_dt(dt, flow, positions, fairing=False):
    """``dt`` when positive, else a time step scaled to the mesh: flows have units of length² (MCF)
    or length⁴ (surface diffusion, Willmore) per time, so the step follows the size ``s`` (half the
    bounding box diagonal over √3: 1 for the unit sphere). Smoothing takes gentle steps; fairing
    steps large enough to reach the fair surface in about 20 semi-implicit steps."""
    if dt > 0.0:
        return dt
    extent = positions.max(axis=0) - positions.min(axis=0) if len(positions) else np.ones(3)
    s = max(float(np.linalg.norm(extent)) / (2.0 * 3.0**0.5), 1e-12)
    if flow in _FOURTH_ORDER:
        return (1e-2 if fairing else 1e-5) * s**4
    return 1e-3 * s**2


def _steps_or_default(steps, default=20):
    return steps if steps > 0 else default


class MESH_OT_beltrami_smooth(_FlowOperator, bpy.types.Operator):
    """Smooth by a geometric flow (in Edit mode only the selected vertices move)"""

    bl_idname = "mesh.beltrami_smooth"
    bl_label = "Smooth"
    bl_options = {"REGISTER", "UNDO"}

    flow: EnumProperty(name="Flow", items=_FLOW_ITEMS, default="mcf")
    scheme: _scheme_prop()
    alpha: _alpha_prop()
    steps: IntProperty(name="Steps", default=10, min=1, soft_max=1000, description=DOCS["FlowOptions::steps"])
    dt: FloatProperty(
        name="Time step",
        default=0.0,
        min=0.0,
        precision=6,
        description=DOCS["FlowOptions::dt"] + " 0: automatic, scaled to the mesh size",
    )
    implicit: BoolProperty(name="Semi-implicit", default=True, description=DOCS["Stepping::SemiImplicit"])
    adaptive: BoolProperty(name="Adaptive", default=False, description=DOCS["FlowOptions::adaptive"])
    preserve_volume: BoolProperty(name="Preserve volume", default=False, description=DOCS["FlowOptions::preserve_volume"])

    @classmethod
    def poll(cls, context):
        return _poll_mesh(context)

    def prepare(self, context, mesh, p, t):
        fixed = None
        if self._guard.was_edit:
            sel = meshdata.selected_vertices(mesh)
            if not sel.any():
                return "beltrami: nothing selected"
            fixed = ~sel
        opts = dict(
            flow=self.flow,
            scheme=self.scheme,
            alpha=self.alpha,
            steps=self.steps,
            dt=_auto_dt(self.dt, self.flow, p),
            implicit=self.implicit,
            adaptive=self.adaptive,
            preserve_volume=self.preserve_volume,
            fixed=fixed,
        )
        smooth = core.load().smooth
        return lambda progress: smooth(p, t, progress=progress, **opts)


class MESH_OT_beltrami_fair_selection(_FlowOperator, bpy.types.Operator):
    """Fair the selected vertices with G¹ (or G⁰) continuity at the selection's border"""

    bl_idname = "mesh.beltrami_fair_selection"
    bl_label = "Fair Selection"
    bl_options = {"REGISTER", "UNDO"}

    flow: EnumProperty(name="Flow", items=_FAIR_FLOW_ITEMS, default="sdf")
    continuity: EnumProperty(name="Continuity", items=_CONTINUITY_ITEMS, default="g1")
    scheme: _scheme_prop()
    alpha: _alpha_prop()
    steps: IntProperty(name="Steps", default=20, min=1, soft_max=500, description=DOCS["FairOptions::steps"])
    dt: FloatProperty(name="Time step", default=0.0, min=0.0, precision=6, description=_FAIR_DT)

    @classmethod
    def poll(cls, context):
        return _poll_mesh(context)

    def prepare(self, context, mesh, p, t):
        region = meshdata.selected_vertices(mesh)
        if not region.any():
            return "beltrami: select the vertices to fair"
        opts = dict(
            flow=self.flow,
            continuity=self.continuity,
            scheme=self.scheme,
            alpha=self.alpha,
            steps=_steps_or_default(self.steps),
            dt=_auto_dt(self.dt, self.flow, p, fairing=True),
        )
        fair_region = core.load().fair_region
        return lambda progress: fair_region(p, t, region, progress=progress, **opts)


class MESH_OT_beltrami_fill_holes(bpy.types.Operator):
    """Fill the holes of the mesh with fair patches (as the command line's `fair`)"""

    bl_idname = "mesh.beltrami_fill_holes"
    bl_label = "Fill Holes"
    bl_options = {"REGISTER", "UNDO"}

    flow: EnumProperty(name="Flow", items=_FILL_FLOW_ITEMS, default="steady")
    continuity: EnumProperty(name="Continuity", items=_CONTINUITY_ITEMS, default="g1")
    scheme: _scheme_prop()
    steps: IntProperty(name="Steps", default=20, min=1, soft_max=500, description=DOCS["FairOptions::steps"])
    dt: FloatProperty(name="Time step", default=0.0, min=0.0, precision=6, description=_FAIR_DT)
    holes: StringProperty(
        name="Holes",
        default="",
        description="Fill only these holes: boundary loop indices, comma-separated (empty: every hole)",
    )
    max_hole_vertices: IntProperty(
        name="Max hole vertices",
        default=0,
        min=0,
        description="Leave open the holes with more vertices than this (0: no limit)",
    )

    @classmethod
    def poll(cls, context):
        return _poll_mesh(context)

    def _selection(self):
        """The loop indices asked for, None for all; ValueError naming the bad entry."""
        words = [w.strip() for w in self.holes.replace(";", ",").split(",") if w.strip()]
        if not words:
            return None
        picked = []
        for w in words:
            if not w.isdigit():
                raise ValueError("holes: %r is not a loop index (use e.g. 0,3)" % w)
            picked.append(int(w))
        return picked

    def execute(self, context):
        obj = context.active_object
        try:
            selection = self._selection()
        except ValueError as e:
            self.report({"ERROR"}, "beltrami: %s" % e)
            return {"CANCELLED"}
        with _ModeGuard(obj):
            mesh = obj.data
            try:
                p = meshdata.positions(mesh)
                t = meshdata.triangles(mesh)
                flow = None if self.flow == "steady" else self.flow
                new_p, new_t, reports = core.load().fill_holes_report(
                    p,
                    t,
                    holes=selection,
                    flow=flow,
                    continuity=self.continuity,
                    scheme=self.scheme,
                    steps=_steps_or_default(self.steps),
                    dt=None if flow is None else _auto_dt(self.dt, flow, p, fairing=True),
                    max_hole_vertices=self.max_hole_vertices,
                )
            except core.expected_errors() as e:
                self.report({"ERROR"}, _error_text(e))
                return {"CANCELLED"}
            n, f = len(p), len(t)
            if len(new_p) < n or len(new_t) < f:
                self.report({"ERROR"}, "beltrami: the filled mesh lost elements")
                return {"CANCELLED"}
            # Originals keep index and position; keep Blender's own faces (quads stay quads) and
            # append the patch triangles, i.e. those that use a new vertex or close a hole.
            old = {tuple(sorted(tri)) for tri in t.tolist()}
            patch = np.array(
                [tri for tri in new_t.tolist() if tuple(sorted(tri)) not in old], dtype=np.int64
            ).reshape(-1, 3)
            meshdata.set_positions(mesh, np.vstack([new_p[:n]]))
            meshdata.append_triangles(mesh, new_p[n:], patch)
        self._report_holes(reports, len(new_p) - n, len(patch))
        return {"FINISHED"}

    def _report_holes(self, reports, vertices, triangles):
        """One line per hole that was not filled or whose patch has a note, then the summary."""
        counts = {"filled": 0, "skipped": 0, "failed": 0}
        for r in reports:
            counts[r.outcome] = counts.get(r.outcome, 0) + 1
            if r.outcome != "filled":
                self.report({"WARNING"}, "beltrami: hole %d (%d vertices) %s: %s" % (r.hole, r.vertices, r.outcome, r.message))
            elif r.message:
                self.report({"INFO"}, "beltrami: hole %d: %s" % (r.hole, r.message))
        self.report(
            {"INFO"},
            "beltrami: %d holes filled, %d skipped, %d not filled; %d vertices and %d triangles added"
            % (counts["filled"], counts["skipped"], counts["failed"], vertices, triangles),
        )


CLASSES = (
    MESH_OT_beltrami_curvature,
    MESH_OT_beltrami_smooth,
    MESH_OT_beltrami_fair_selection,
    MESH_OT_beltrami_fill_holes,
)
