"""Runs one Blender test script under the ``bpy`` module (Blender as a Python module), where there is
no ``blender -b --python``: ``python run_bpy.py test_curvature.py``."""

import os
import runpy
import sys

import bpy  # noqa: F401  (first, so the scripts see a running Blender)

script = os.path.abspath(sys.argv[1])
sys.argv = [script] + sys.argv[2:]
sys.path.insert(0, os.path.dirname(script))
runpy.run_path(script, run_name="__main__")
