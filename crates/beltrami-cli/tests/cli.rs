//! The `beltrami` program as a user runs it: outputs written all or nothing, a closed pipe, options
//! and output paths checked before any work.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use beltrami::{io, shapes};

const BIN: &str = env!("CARGO_BIN_EXE_beltrami");

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("cli")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A small closed mesh written as OFF into `dir`.
fn sphere_file(dir: &Path) -> PathBuf {
    let path = dir.join("sphere.off");
    io::write(&path, &shapes::icosphere(1.0, 2)).unwrap();
    path
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// The names in `dir` other than `keep`.
fn others(dir: &Path, keep: &[&str]) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !keep.contains(&n.as_str()))
        .collect()
}

#[cfg(target_os = "linux")]
#[test]
fn a_failing_write_leaves_the_old_file_and_no_temporary() {
    use std::os::unix::process::CommandExt;
    let dir = scratch("failing-write");
    let input = sphere_file(&dir);
    let input = input.to_str().unwrap();
    // Each command's output would be far larger than the 2 KiB the child may write: the disk is
    // "full" halfway through the file.
    let cases: [(&str, Vec<&str>); 4] = [
        (
            "out.off",
            vec!["smooth", input, "-o", "OUT", "--steps", "1"],
        ),
        ("out.csv", vec!["curvature", input, "--csv", "OUT"]),
        ("out.ply", vec!["curvature", input, "-o", "OUT"]),
        ("out.png", vec!["curvature", input, "--png", "OUT"]),
    ];
    for (name, args) in cases {
        let target = dir.join(name);
        std::fs::write(&target, b"the previous contents").unwrap();
        let args: Vec<&str> = args
            .iter()
            .map(|&a| {
                if a == "OUT" {
                    target.to_str().unwrap()
                } else {
                    a
                }
            })
            .collect();
        let mut command = Command::new(BIN);
        command.args(&args);
        // SAFETY: only async-signal-safe calls between fork and exec. SIGXFSZ ignored makes the
        // over-limit write fail with EFBIG instead of killing the child.
        unsafe {
            command.pre_exec(|| {
                libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
                let limit = libc::rlimit {
                    rlim_cur: 2048,
                    rlim_max: 2048,
                };
                if libc::setrlimit(libc::RLIMIT_FSIZE, &limit) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
        let output = command.output().unwrap();
        assert!(!output.status.success(), "{args:?} succeeded");
        assert!(stderr(&output).contains("error"), "{}", stderr(&output));
        assert_eq!(
            std::fs::read(&target).unwrap(),
            b"the previous contents",
            "{args:?} damaged the old file"
        );
        assert_eq!(
            others(&dir, &["sphere.off", name]),
            Vec::<String>::new(),
            "{args:?}"
        );
        std::fs::remove_file(&target).unwrap();
    }
}

#[test]
fn an_output_path_that_is_a_directory_is_refused_and_left_alone() {
    let dir = scratch("directory-output");
    let input = sphere_file(&dir);
    let target = dir.join("taken.off");
    std::fs::create_dir(&target).unwrap();
    std::fs::write(target.join("inside"), b"kept").unwrap();
    let output = run(&[
        "smooth",
        input.to_str().unwrap(),
        "-o",
        target.to_str().unwrap(),
    ]);
    assert!(!output.status.success());
    assert!(stderr(&output).contains("directory"), "{}", stderr(&output));
    assert_eq!(std::fs::read(target.join("inside")).unwrap(), b"kept");
    assert_eq!(
        others(&dir, &["sphere.off", "taken.off"]),
        Vec::<String>::new()
    );
}

/// Runs the program with its stdout on a pipe whose reading end is already closed, so the first
/// line it prints meets a broken pipe.
#[cfg(target_os = "linux")]
fn run_into_closed_pipe(args: &[&str]) -> Output {
    use std::os::fd::FromRawFd;
    let mut fds = [0; 2];
    // SAFETY: pipe writes two new descriptors into the array; each is owned exactly once below.
    assert_eq!(unsafe { libc::pipe(fds.as_mut_ptr()) }, 0);
    // SAFETY: fds[0] and fds[1] are open descriptors nobody else owns.
    let (reader, writer) = unsafe {
        (
            std::fs::File::from_raw_fd(fds[0]),
            std::fs::File::from_raw_fd(fds[1]),
        )
    };
    drop(reader);
    Command::new(BIN)
        .args(args)
        .stdout(Stdio::from(writer))
        .stderr(Stdio::piped())
        .output()
        .unwrap()
}

#[cfg(target_os = "linux")]
#[test]
fn a_closed_pipe_ends_every_command_quietly() {
    use std::os::unix::process::ExitStatusExt;
    let dir = scratch("closed-pipe");
    let input = sphere_file(&dir);
    let input = input.to_str().unwrap();
    let out = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let (smoothed, filled, csv, png) = (
        out("smoothed.off"),
        out("filled.off"),
        out("h.csv"),
        out("h.png"),
    );
    let cases: Vec<Vec<&str>> = vec![
        vec!["info", input],
        vec!["info"],
        vec!["curvature", input, "--csv", &csv, "--png", &png],
        vec!["curvature"],
        vec![
            "convergence",
            "--domain",
            "c",
            "--functions",
            "F1",
            "--schemes",
            "meyer",
        ],
        vec!["smooth", input, "-o", &smoothed, "--steps", "1"],
        vec!["fair", input, "-o", &filled],
    ];
    for args in cases {
        let output = run_into_closed_pipe(&args);
        let status = output.status;
        let quiet =
            matches!(status.code(), Some(0 | 141)) || status.signal() == Some(libc::SIGPIPE);
        assert!(quiet, "{args:?}: {status:?}, {}", stderr(&output));
        let text = stderr(&output);
        assert!(!text.contains("panicked"), "{args:?}: {text}");
        assert!(!text.contains("Broken pipe"), "{args:?}: {text}");
    }
    // The work went on: the files were written although nobody read the summary.
    for path in [&smoothed, &filled, &csv, &png] {
        assert!(Path::new(path).is_file(), "{path} missing");
    }
}

/// Runs a command on a mesh path that does not exist: an error about anything but the missing
/// mesh shows that it was found before the mesh was read, that is before any work.
fn refused_before_work(args: &[&str], expected: &str) {
    let output = run(args);
    assert!(!output.status.success(), "{args:?} succeeded");
    let text = stderr(&output);
    assert!(
        text.contains(expected),
        "{args:?}: expected {expected:?} in {text}"
    );
    assert!(
        !text.contains("no-such-mesh"),
        "{args:?} read the mesh first: {text}"
    );
}

#[test]
fn numeric_options_are_checked_before_any_work() {
    let dir = scratch("options");
    let out = dir.join("x.off");
    let out = out.to_str().unwrap();
    let mesh = "no-such-mesh.off";
    for (args, flag) in [
        (vec!["smooth", mesh, "-o", out, "--dt=-1"], "--dt"),
        (vec!["smooth", mesh, "-o", out, "--dt", "NaN"], "--dt"),
        (vec!["smooth", mesh, "-o", out, "--dt", "inf"], "--dt"),
        (vec!["smooth", mesh, "-o", out, "--dt", "0"], "--dt"),
        (vec!["smooth", mesh, "-o", out, "--steps", "0"], "--steps"),
        (vec!["smooth", mesh, "-o", out, "--alpha", "NaN"], "--alpha"),
        (vec!["fair", mesh, "-o", out, "--dt=-1"], "--dt"),
        (vec!["fair", mesh, "-o", out, "--dt", "NaN"], "--dt"),
        (vec!["curvature", mesh, "--alpha", "inf"], "--alpha"),
        (vec!["convergence", "--noise=-0.1"], "--noise"),
        (vec!["convergence", "--noise", "NaN"], "--noise"),
    ] {
        refused_before_work(&args, flag);
    }
}

#[test]
fn output_paths_are_checked_before_any_work() {
    let dir = scratch("paths");
    let in_dir = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let missing = dir.join("no-such-directory").join("x.off");
    let missing = missing.to_str().unwrap();
    let mesh = "no-such-mesh.off";
    let (xyz, jpg, csv_missing) = (
        in_dir("x.xyz"),
        in_dir("x.jpg"),
        dir.join("none").join("h.csv").to_str().unwrap().to_string(),
    );
    for (args, expected) in [
        (vec!["smooth", mesh, "-o", &xyz], "x.xyz"),
        (vec!["smooth", mesh, "-o", missing], "no-such-directory"),
        (vec!["fair", mesh, "-o", &xyz], "x.xyz"),
        (vec!["curvature", mesh, "--png", &jpg], "x.jpg"),
        (vec!["curvature", mesh, "--csv", &csv_missing], "none"),
        (vec!["convergence", "--plot", &jpg], "x.jpg"),
    ] {
        refused_before_work(&args, expected);
    }
}

#[test]
fn curvature_output_is_written_in_the_format_its_extension_names() {
    let dir = scratch("curvature-formats");
    let input = sphere_file(&dir);
    let mesh = io::read(&input).unwrap();
    for name in ["c.obj", "c.off", "c.ply", "c.OBJ"] {
        let path = dir.join(name);
        let output = run(&[
            "curvature",
            input.to_str().unwrap(),
            "-o",
            path.to_str().unwrap(),
        ]);
        assert!(output.status.success(), "{name}: {}", stderr(&output));
        assert_eq!(io::read(&path).unwrap(), mesh, "{name}");
    }
    let text = std::fs::read_to_string(dir.join("c.off")).unwrap();
    assert!(
        text.starts_with("COFF\n"),
        "the OFF output carries the colours"
    );
    let values = io::read_ply_with_properties(std::fs::File::open(dir.join("c.ply")).unwrap());
    assert!(values.unwrap().scalar("mean_curvature").is_some());
    // STL has nowhere to put the curvature: refused before the mesh is read.
    let stl = dir.join("c.stl");
    refused_before_work(
        &["curvature", "no-such-mesh.off", "-o", stl.to_str().unwrap()],
        "STL",
    );
    assert!(!stl.exists());
}
