"""The modal path of Smooth in a real Blender window (run under a virtual X server with
``--enable-event-simulate``; scripts/test-blender does so when xvfb-run exists): a long run started
with INVOKE_DEFAULT reports progress and is cancelled by a simulated Esc with the mesh unchanged; a
short one finishes and moves the mesh."""

import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bpy  # noqa: E402
import numpy as np  # noqa: E402

import harness  # noqa: E402

results = []
state = {}


def record(name, ok, detail=""):
    results.append({"name": "interactive_modal::" + name, "outcome": "passed" if ok else "failed",
                    "detail": detail, "blender": "blender %d.%d.%d" % bpy.app.version[:3]})
    print("[blender %d.%d.%d] %s interactive_modal::%s%s" % (bpy.app.version[:3] + (
        "PASS" if ok else "FAIL", name, ": " + detail if detail else "")), flush=True)


def view3d_override():
    win = bpy.context.window_manager.windows[0]
    area = next(a for a in win.screen.areas if a.type == "VIEW_3D")
    region = next(r for r in area.regions if r.type == "WINDOW")
    return dict(window=win, screen=win.screen, area=area, region=region)


def finish():
    path = os.environ.get("BELTRAMI_TEST_RESULTS")
    if path:
        with open(path, "a") as f:
            for r in results:
                f.write(json.dumps(r) + "\n")
    sys.stdout.flush()
    os._exit(0 if all(r["outcome"] == "passed" for r in results) else 1)


def start_long():
    try:
        harness.addon()
        obj = harness.ico_sphere(1.0, 6)
        p = harness.positions(obj)
        harness.set_positions(obj, p * (1.0 + 0.01 * np.random.default_rng(3).standard_normal(len(p)))[:, None])
        state["obj"], state["p0"] = obj, harness.positions(obj)
        with bpy.context.temp_override(**view3d_override()):
            r = bpy.ops.mesh.beltrami_smooth("INVOKE_DEFAULT", flow="mcf", steps=100000, dt=1e-6)
        record("invoke_runs_modal", r == {"RUNNING_MODAL"}, "returned %s" % r)
        state["t0"] = time.time()
        bpy.app.timers.register(press_esc, first_interval=2.0)
    except Exception as e:
        record("invoke_runs_modal", False, "%s: %s" % (type(e).__name__, e))
        finish()


def operators_module():
    from importlib import import_module
    return import_module(harness.addon().__name__ + ".operators")


def press_esc():
    jobs = list(operators_module().RUNNING)
    record("progress_is_reported", len(jobs) == 1 and jobs[0].step > 0 and jobs[0].total == 100000,
           "jobs %d, step %s of %s" % (len(jobs), jobs[0].step if jobs else "-", jobs[0].total if jobs else "-"))
    bpy.context.window_manager.windows[0].event_simulate(type="ESC", value="PRESS")
    bpy.context.window_manager.windows[0].event_simulate(type="ESC", value="RELEASE")
    state["esc_at"] = time.time()
    bpy.app.timers.register(wait_for_cancel, first_interval=0.1)


# The cancel takes effect at the job's next step and the modal's next timer tick: fast on an idle
# machine, much slower on a loaded one. Poll for the job's end instead of waiting a fixed time.
CANCEL_DEADLINE = 120.0


def wait_for_cancel():
    if operators_module().RUNNING and time.time() - state["esc_at"] < CANCEL_DEADLINE:
        return 0.1
    after_esc()
    return None


def after_esc():
    unchanged = (harness.positions(state["obj"]) == state["p0"]).all()
    ended = not operators_module().RUNNING
    record("esc_cancels_and_leaves_mesh", bool(unchanged) and ended,
           "mesh %s, job %s after %.1f s" % ("unchanged" if unchanged else "changed",
                                              "ended" if ended else "still running",
                                              time.time() - state["esc_at"]))
    with bpy.context.temp_override(**view3d_override()):
        r = bpy.ops.mesh.beltrami_smooth("INVOKE_DEFAULT", flow="mcf", steps=3, dt=1e-3)
    state["r2"], state["short_at"] = r, time.time()
    bpy.app.timers.register(wait_for_short, first_interval=0.1)


def wait_for_short():
    if operators_module().RUNNING and time.time() - state["short_at"] < CANCEL_DEADLINE:
        return 0.1
    # The modal writes the mesh in the same call that ends the job.
    after_short()
    return None


def after_short():
    moved = not (harness.positions(state["obj"]) == state["p0"]).all()
    record("short_run_finishes_and_writes", moved and state["r2"] == {"RUNNING_MODAL"},
           "invoke returned %s, mesh %s" % (state["r2"], "moved" if moved else "unchanged"))
    finish()


bpy.app.timers.register(start_long, first_interval=1.0)
