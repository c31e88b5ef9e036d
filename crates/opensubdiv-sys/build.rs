//! Compiles the cxx bridge to OpenSubdiv and links its CPU library. Where OpenSubdiv is: under the
//! prefix in `OPENSUBDIV_DIR` when it is set (`include/` and `lib/` below it), else where
//! pkg-config's `opensubdiv` says, else in the toolchain's default search paths (Debian's package
//! ships no .pc file and puts it there). The include directory is passed on to dependents as
//! `DEP_OSDCPU_INCLUDE`.

use std::env;
use std::path::PathBuf;
use std::process::Command;

const PKG_CONFIG_NAME: &str = "opensubdiv";
const PREFIX_VAR: &str = "OPENSUBDIV_DIR";
const PROBE_HEADER: &str = "opensubdiv/far/topologyRefinerFactory.h";
const LIBS: &[&str] = &["osdCPU"];
const DEBIAN_PACKAGE: &str = "libosd-dev";
const SOURCES: &[&str] = &["src/opensubdiv_bridge.cpp"];
const HEADERS: &[&str] = &["include/opensubdiv_bridge.h"];

/// Where the library was found; empty lists mean the toolchain's defaults.
struct Found {
    includes: Vec<PathBuf>,
    lib_dirs: Vec<PathBuf>,
    libs: Vec<String>,
}

fn locate() -> Found {
    println!("cargo:rerun-if-env-changed={PREFIX_VAR}");
    if let Some(prefix) = env::var_os(PREFIX_VAR) {
        let prefix = PathBuf::from(prefix);
        return Found {
            includes: vec![prefix.join("include")],
            lib_dirs: vec![prefix.join("lib")],
            libs: LIBS.iter().map(|s| s.to_string()).collect(),
        };
    }
    // Link directives are printed after the bridge's own archive, which needs the library.
    match pkg_config::Config::new()
        .cargo_metadata(false)
        .env_metadata(true)
        .probe(PKG_CONFIG_NAME)
    {
        Ok(lib) => Found {
            includes: lib.include_paths,
            lib_dirs: lib.link_paths,
            libs: lib.libs,
        },
        Err(_) => Found {
            includes: Vec::new(),
            lib_dirs: Vec::new(),
            libs: LIBS.iter().map(|s| s.to_string()).collect(),
        },
    }
}

/// Preprocesses one header of the library so that a missing package fails with advice instead of
/// a page of compiler errors; returns the include directory the compiler found it in.
fn probe(mut compiler: Command) -> PathBuf {
    let out_dir = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let source = out_dir.join("probe.cpp");
    std::fs::write(&source, format!("#include <{PROBE_HEADER}>\n")).expect("OUT_DIR is writable");
    let output = compiler.arg("-M").arg(&source).output();
    let dependencies = match output {
        Ok(out) if out.status.success() => String::from_utf8_lossy(&out.stdout).into_owned(),
        other => {
            let detail = match other {
                Ok(out) => String::from_utf8_lossy(&out.stderr).into_owned(),
                Err(e) => format!("cannot run the compiler: {e}"),
            };
            eprintln!(
                "error: cannot find <{PROBE_HEADER}> with {}.\n\
                 Install OpenSubdiv's headers and library (on Debian and Ubuntu: `apt-get install \
                 {DEBIAN_PACKAGE}`), or set {PREFIX_VAR} to its install prefix (with include/ and \
                 lib/ below it), or PKG_CONFIG_PATH to a directory holding {PKG_CONFIG_NAME}.pc.\n\
                 The compiler said:\n{detail}",
                compiler.get_program().to_string_lossy()
            );
            std::process::exit(1);
        }
    };
    dependencies
        .split_whitespace()
        .find_map(|path| path.strip_suffix(PROBE_HEADER))
        .map(|dir| PathBuf::from(dir.trim_end_matches('/')))
        .expect("the dependency list names the probed header")
}

fn main() {
    let found = locate();
    let mut build = cxx_build::bridge("src/lib.rs");
    build.files(SOURCES).includes(&found.includes).std("c++17");
    let include = probe(build.get_compiler().to_command());
    build.compile("opensubdiv_sys_bridge");
    for dir in &found.lib_dirs {
        println!("cargo:rustc-link-search=native={}", dir.display());
    }
    for lib in &found.libs {
        println!("cargo:rustc-link-lib={lib}");
    }
    println!("cargo:include={}", include.display());
    for file in SOURCES.iter().chain(HEADERS) {
        println!("cargo:rerun-if-changed={file}");
    }
}
