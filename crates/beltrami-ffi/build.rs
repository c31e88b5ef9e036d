//! Gives the shared library a versioned SONAME, as cargo-c does: `libbeltrami.so.MAJOR.MINOR`
//! while the major version is 0 (every minor release may break the ABI), `libbeltrami.so.MAJOR`
//! after. Programs linked against it then record that name, and an incompatible release installed
//! beside it cannot be picked up by mistake.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let elf = matches!(
        os.as_str(),
        "linux"
            | "android"
            | "freebsd"
            | "netbsd"
            | "openbsd"
            | "dragonfly"
            | "illumos"
            | "solaris"
    );
    if !elf {
        return;
    }
    let major = std::env::var("CARGO_PKG_VERSION_MAJOR").expect("cargo sets the version");
    let minor = std::env::var("CARGO_PKG_VERSION_MINOR").expect("cargo sets the version");
    let soversion = if major == "0" {
        format!("{major}.{minor}")
    } else {
        major
    };
    println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,libbeltrami.so.{soversion}");
}
