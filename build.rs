//! Compiles the C++ bridges to OpenSubdiv and OpenMesh, and nothing else: without the features
//! `opensubdiv` or `openmesh` this script does no work.
//!
//! Headers and libraries are found under an `OPENSUBDIV_DIR` / `OPENMESH_DIR` prefix when one is set
//! (with `include/` and `lib/` below it), else through pkg-config when it knows the package, else
//! through the compiler's and linker's default search paths (where distribution packages put them).

use std::env;
use std::path::PathBuf;
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let opensubdiv = env::var_os("CARGO_FEATURE_OPENSUBDIV").is_some();
    let openmesh = env::var_os("CARGO_FEATURE_OPENMESH").is_some();
    if opensubdiv {
        bridge(&Bridge {
            source: "cpp/bridges/opensubdiv_bridge.cpp",
            output: "beltrami_osd_bridge",
            pkg_config: "opensubdiv",
            prefix_var: "OPENSUBDIV_DIR",
            probe_header: "opensubdiv/far/topologyRefinerFactory.h",
            libs: &["osdCPU"],
            package_hint: "libosd-dev",
        });
    }
    if openmesh {
        bridge(&Bridge {
            source: "cpp/bridges/openmesh_bridge.cpp",
            output: "beltrami_openmesh_bridge",
            pkg_config: "openmesh",
            prefix_var: "OPENMESH_DIR",
            probe_header: "OpenMesh/Core/IO/MeshIO.hh",
            libs: &["OpenMeshCore"],
            package_hint: "libopenmesh-dev",
        });
    }
}

struct Bridge {
    source: &'static str,
    output: &'static str,
    pkg_config: &'static str,
    prefix_var: &'static str,
    probe_header: &'static str,
    libs: &'static [&'static str],
    package_hint: &'static str,
}

/// Include and library directories for one dependency: the prefix variable, else pkg-config, else
/// none (the toolchain's defaults).
fn locate(b: &Bridge) -> (Vec<PathBuf>, Vec<PathBuf>) {
    println!("cargo:rerun-if-env-changed={}", b.prefix_var);
    println!("cargo:rerun-if-env-changed=PKG_CONFIG_PATH");
    if let Some(prefix) = env::var_os(b.prefix_var) {
        let prefix = PathBuf::from(prefix);
        return (vec![prefix.join("include")], vec![prefix.join("lib")]);
    }
    let pkg = |flag: &str, strip: &str| -> Option<Vec<PathBuf>> {
        let out = Command::new("pkg-config")
            .args([flag, b.pkg_config])
            .output()
            .ok()?;
        if !out.status.success() {
            return None;
        }
        let text = String::from_utf8(out.stdout).ok()?;
        Some(
            text.split_whitespace()
                .filter_map(|t| t.strip_prefix(strip))
                .map(PathBuf::from)
                .collect(),
        )
    };
    match (pkg("--cflags-only-I", "-I"), pkg("--libs-only-L", "-L")) {
        (Some(inc), Some(lib)) => (inc, lib),
        _ => (Vec::new(), Vec::new()),
    }
}

fn bridge(b: &Bridge) {
    println!("cargo:rerun-if-changed={}", b.source);
    let (includes, lib_dirs) = locate(b);
    let mut build = cc::Build::new();
    build
        .cpp(true)
        .std("c++17")
        .file(b.source)
        .includes(&includes)
        .warnings(false);
    probe(&build, b);
    build.compile(b.output);
    for dir in &lib_dirs {
        println!("cargo:rustc-link-search=native={}", dir.display());
    }
    for lib in b.libs {
        println!("cargo:rustc-link-lib={lib}");
    }
}

/// Preprocesses one header of the dependency so a missing package fails with advice instead of a
/// page of compiler errors.
fn probe(build: &cc::Build, b: &Bridge) {
    let out_dir = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let probe = out_dir.join(format!("{}_probe.cpp", b.output));
    std::fs::write(&probe, format!("#include <{}>\n", b.probe_header))
        .expect("OUT_DIR is writable");
    let mut cmd = build.get_compiler().to_command();
    cmd.arg("-E")
        .arg(&probe)
        .arg("-o")
        .arg(out_dir.join("probe.i"));
    let ok = cmd.output().map(|o| o.status.success()).unwrap_or(false);
    if !ok {
        panic!(
            "cannot find <{}>: install {} (or set {} to its install prefix)",
            b.probe_header, b.package_hint, b.prefix_var
        );
    }
}
