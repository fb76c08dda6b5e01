//! Ctrl-C during a warm-started sweep's shared nominal run (the one that takes the snapshot):
//! the run stops at its next step and the sweep ends with the interruption's message and
//! status, as it does during the runs, instead of running on until the signal's grace is over.

mod laws_support;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn ctrl_c_stops_the_warm_start_run() {
    let dir = std::env::temp_dir().join(format!("fsmc-sweep-interrupt-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let fmus = laws_support::shipped_fmu("FSMC_Heading")
        .parent()
        .unwrap()
        .to_path_buf();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // studies/remus_warm.toml with a shared trim of 1e5 s (1e7 steps: minutes), so that the
    // signal arrives while the snapshot's run is going on.
    let text = std::fs::read_to_string(root.join("studies/remus_warm.toml"))
        .unwrap()
        .replace("\"../target/fmu/", &format!("\"{}/", fmus.display()))
        .replace("samples = 200", "samples = 4")
        .replace("stop = 40.0", "stop = 200000.0")
        .replace("until = 20.0", "until = 100000.0")
        .replace("from = 20.0", "from = 100000.0");
    assert!(text.contains("until = 100000.0"), "{text}");
    let study = dir.join("study.toml");
    std::fs::write(&study, text).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_fsmc"))
        .args(["sweep", study.to_str().unwrap(), "--no-progress", "--out"])
        .arg(dir.join("out"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Loaded and into the nominal run (a runaway one is ended below, not waited for).
    std::thread::sleep(Duration::from_millis(1500));
    assert!(child.try_wait().unwrap().is_none(), "the sweep ended early");
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let started = Instant::now();
    while child.try_wait().unwrap().is_none() && started.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(20));
    }
    if child.try_wait().unwrap().is_none() {
        child.kill().unwrap();
        panic!("the sweep did not end within 60 s of SIGINT");
    }
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    // 128 + SIGINT, the reason, and no forced exit after the grace.
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    assert!(
        stderr.contains("interrupted while taking the warm start's snapshot: 0 of 4 runs done")
            && stderr.contains("the same command resumes the study"),
        "{stderr}"
    );
    assert!(!stderr.contains("did not stop within"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}
