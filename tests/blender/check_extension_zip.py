"""Checks the extension zip written by blender_addon/build outside Blender:
`python3 check_extension_zip.py EXTENSION_ZIP LEGACY_ZIP [BLENDER_EXT_CLI]`.

The layout is the one `blender --command extension build` writes (manifest and modules at the top,
the wheel under wheels/), the manifest's fields are those the add-on declares, and every wheel the
manifest lists is in the zip and holds the ``beltrami`` package for the manifest's platform. The
legacy zip carries the same package unpacked. With BLENDER_EXT_CLI (Blender's own
``bl_pkg/cli/blender_ext.py``), Blender's validator checks the zip too. Results go to
BELTRAMI_TEST_RESULTS like the Blender scripts'."""

import json
import os
import subprocess
import sys
import tomllib
import traceback
import zipfile

extension_zip, legacy_zip = sys.argv[1:3]
blender_ext_cli = sys.argv[3] if len(sys.argv) > 3 else None
TESTS = []

# Blender's platform names and the wheel platform tags they take.
WHEEL_TAGS = {"linux-x64": "x86_64", "linux-arm64": "aarch64", "macos-arm64": "arm64",
              "macos-x64": "x86_64", "windows-x64": "win_amd64"}


def test(fn):
    TESTS.append(fn)
    return fn


def check(cond, message):
    if not cond:
        raise AssertionError(message)


class Skip(Exception):
    pass


def manifest():
    with zipfile.ZipFile(extension_zip) as z:
        return tomllib.loads(z.read("blender_manifest.toml").decode("utf-8"))


@test
def layout_is_blenders():
    with zipfile.ZipFile(extension_zip) as z:
        names = z.namelist()
    for required in ("blender_manifest.toml", "__init__.py", "core.py", "operators.py"):
        check(required in names, "%s missing at the top of the zip (have %s)" % (required, names[:8]))
    check(not any(n.startswith(("vendor/", "lib/")) or "__pycache__" in n or n.endswith(".pyc") for n in names),
          "build leftovers or a second copy of the bindings: %s"
          % [n for n in names if n.startswith(("vendor/", "lib/")) or n.endswith(".pyc")])
    check("native.py" not in names, "the old ctypes layer is still shipped")
    return "%d files" % len(names)


@test
def manifest_fields():
    m = manifest()
    for key, want in (("schema_version", "1.0.0"), ("id", "beltrami"), ("type", "add-on"),
                      ("license", ["SPDX:GPL-3.0-or-later"]), ("copyright", ["2026 The beltrami developers"]),
                      ("blender_version_min", "4.2.0")):
        check(m.get(key) == want, "%s = %r, want %r" % (key, m.get(key), want))
    for key in ("version", "name", "tagline", "maintainer"):
        check(isinstance(m.get(key), str) and m[key], "%s missing" % key)
    check(len(m["tagline"]) <= 64 and not m["tagline"].endswith((".", "!", "?")),
          "tagline %r: at most 64 characters, no closing punctuation" % m["tagline"])
    # No public address yet: a website is left out rather than made up.
    check("website" not in m, "website %r" % m.get("website"))
    check(m.get("platforms") and all(p in WHEEL_TAGS for p in m["platforms"]), "platforms %r" % m.get("platforms"))
    return "version %s, %s" % (m["version"], m["platforms"])


@test
def wheels_are_in_the_zip_for_the_platform():
    m = manifest()
    wheels = m.get("wheels", [])
    check(len(wheels) == 1, "wheels %r" % wheels)
    with zipfile.ZipFile(extension_zip) as z:
        names = set(z.namelist())
        for entry in wheels:
            check(entry.startswith("./wheels/") and entry.endswith(".whl"), "wheel entry %r" % entry)
            arc = entry[2:]
            check(arc in names, "%s listed but not in the zip" % entry)
            # name-version-python-abi-platform.whl
            parts = os.path.basename(arc)[:-4].split("-")
            check(parts[0] == "beltrami" and len(parts) == 5, "wheel name %s" % arc)
            check(parts[3] == "abi3" and parts[2] == "cp310", "not an abi3 wheel for CPython 3.10+: %s" % arc)
            check(all(WHEEL_TAGS[p] in parts[4] for p in m["platforms"]), "%s is not for %s" % (arc, m["platforms"]))
            import io
            with zipfile.ZipFile(io.BytesIO(z.read(arc))) as w:
                inner = w.namelist()
            check("beltrami/__init__.py" in inner and any(n.startswith("beltrami/_native") for n in inner),
                  "the wheel lacks the package: %s" % inner)
    return os.path.basename(wheels[0])


@test
def legacy_zip_bundles_the_same_package():
    m = manifest()
    with zipfile.ZipFile(extension_zip) as z:
        wheel = z.read(m["wheels"][0][2:])
    import io
    with zipfile.ZipFile(io.BytesIO(wheel)) as w, zipfile.ZipFile(legacy_zip) as legacy:
        names = set(legacy.namelist())
        check("beltrami/__init__.py" in names and "blender_manifest.toml" not in names, "legacy layout")
        package = [n for n in w.namelist() if n.startswith("beltrami/")]
        for n in package:
            check(legacy.read("beltrami/vendor/" + n) == w.read(n), "beltrami/vendor/%s differs from the wheel's" % n)
    return "%d files of the wheel's package" % len(package)


@test
def blenders_validator_accepts_it():
    if not blender_ext_cli:
        raise Skip("no Blender extension command line (bl_pkg/cli/blender_ext.py) to run")
    r = subprocess.run([sys.executable, blender_ext_cli, "validate", extension_zip], capture_output=True, text=True)
    check(r.returncode == 0, "blender_ext.py validate: %s %s" % (r.stdout.strip(), r.stderr.strip()))
    return r.stdout.strip().splitlines()[-1] if r.stdout.strip() else "valid"


failed = 0
for fn in TESTS:
    try:
        detail, outcome = fn(), "passed"
    except Skip as e:
        detail, outcome = str(e), "skipped"
    except Exception as e:
        detail, outcome = "%s: %s" % (type(e).__name__, e), "failed"
        traceback.print_exc()
    failed += outcome == "failed"
    name = "check_extension_zip::" + fn.__name__
    word = {"passed": "PASS", "failed": "FAIL", "skipped": "SKIP"}[outcome]
    print("[blender none] %s %s%s" % (word, name, ": %s" % detail if detail else ""))
    if os.environ.get("BELTRAMI_TEST_RESULTS"):
        with open(os.environ["BELTRAMI_TEST_RESULTS"], "a") as f:
            f.write(json.dumps({"name": name, "outcome": outcome, "detail": detail, "blender": "none"}) + "\n")
sys.exit(1 if failed else 0)
