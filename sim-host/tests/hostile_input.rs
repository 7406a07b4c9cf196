//! Hostile and careless input to the std binaries (`sim-host`, `controller-node`): floods,
//! garbage, huge values, full and closed outputs, interrupted and failing runs. Each case
//! asserts the exit code, the message, that nothing panicked, the memory bound, and that
//! the results folder is whole or marked incomplete (docs/PROTOCOL.md §hardening lists
//! the rules; `sim-host --help` the exit codes).
//!
//! Linux only (reads `/proc/PID/status`, uses `/dev/zero`, `/dev/full`, `kill`).

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const SIM_HOST: &str = env!("CARGO_BIN_EXE_sim-host");
const NODE: &str = env!("CARGO_BIN_EXE_controller-node");

/// The memory bound the host and the node hold under a flood (docs/PROTOCOL.md).
const RSS_BOUND_KB: u64 = 64 * 1024;

type R = Result<(), String>;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hostile-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    let _ = std::fs::create_dir_all(&d);
    d
}

/// Peak resident set (kB) of a running process, from `/proc`.
fn peak_rss_kb(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

struct Finished {
    code: Option<i32>,
    stderr: String,
    stdout: String,
    peak_kb: u64,
    wall: Duration,
}

/// Waits for `child` up to `limit`, sampling its peak RSS; kills it at the limit
/// (`code` is then `None`).
fn watch(mut child: Child, limit: Duration) -> Result<Finished, String> {
    let start = Instant::now();
    let pid = child.id();
    let mut peak = 0;
    let mut err_pipe = child.stderr.take();
    let mut out_pipe = child.stdout.take();
    // Drain the pipes in threads so a chatty child never blocks on them.
    let err_t = std::thread::spawn(move || {
        let mut s = String::new();
        if let Some(p) = err_pipe.as_mut() {
            let _ = p.read_to_string(&mut s);
        }
        s
    });
    let out_t = std::thread::spawn(move || {
        let mut s = String::new();
        if let Some(p) = out_pipe.as_mut() {
            let _ = p.read_to_string(&mut s);
        }
        s
    });
    let code = loop {
        if let Some(kb) = peak_rss_kb(pid) {
            peak = peak.max(kb);
        }
        match child.try_wait().map_err(|e| e.to_string())? {
            Some(status) => break status.code(),
            None if start.elapsed() > limit => {
                let _ = child.kill();
                let _ = child.wait();
                break None;
            }
            None => std::thread::sleep(Duration::from_millis(50)),
        }
    };
    Ok(Finished {
        code,
        stderr: err_t.join().unwrap_or_default(),
        stdout: out_t.join().unwrap_or_default(),
        peak_kb: peak,
        wall: start.elapsed(),
    })
}

fn sim_host(args: &[&str], cwd: &Path) -> Command {
    let mut c = Command::new(SIM_HOST);
    c.args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

fn run(args: &[&str], cwd: &Path, limit_s: u64) -> Result<Finished, String> {
    let child = sim_host(args, cwd).spawn().map_err(|e| e.to_string())?;
    watch(child, Duration::from_secs(limit_s))
}

fn no_panic(f: &Finished) -> R {
    if f.stderr.contains("panicked") || f.code == Some(101) {
        return Err(format!("panicked: {}", f.stderr));
    }
    Ok(())
}

fn expect(f: &Finished, code: i32, message: &str) -> R {
    no_panic(f)?;
    if f.code != Some(code) || !f.stderr.contains(message) {
        return Err(format!(
            "expected exit {code} and `{message}`, got {:?}: {}",
            f.code, f.stderr
        ));
    }
    Ok(())
}

fn write_scenario(dir: &Path, edit: impl Fn(String) -> String) -> Result<PathBuf, String> {
    let out = Command::new(SIM_HOST)
        .args(["scenario", "--print-default"])
        .output()
        .map_err(|e| e.to_string())?;
    let text = String::from_utf8(out.stdout).map_err(|e| e.to_string())?;
    let edited = edit(text.clone());
    if edited == text {
        return Err("the scenario edit changed nothing".into());
    }
    let path = dir.join("edited.toml");
    std::fs::write(&path, edited).map_err(|e| e.to_string())?;
    Ok(path)
}

/// Replaces the value of `key = ...` in the TOML section `[section]`.
fn set_key(toml: &str, section: &str, key: &str, value: &str) -> String {
    let mut out = Vec::new();
    let mut current = String::new();
    for line in toml.lines() {
        let t = line.trim();
        if t.starts_with('[') {
            current = t.trim_matches(|c| c == '[' || c == ']').to_owned();
        }
        if current == section && t.starts_with(&format!("{key} =")) {
            out.push(format!("{key} = {value}"));
        } else {
            out.push(line.to_owned());
        }
    }
    out.join("\n") + "\n"
}

#[test]
fn a_flooding_serial_device_is_bounded_in_memory_and_time() -> R {
    let dir = scratch("flood-serial");
    for dev in ["/dev/zero", "/dev/urandom"] {
        let link = format!("serial:{dev}");
        let f = run(
            &[
                "run",
                "--quiet",
                "--link",
                &link,
                "--inject",
                "setup_timeout_ms=3000",
            ],
            &dir,
            60,
        )?;
        expect(&f, 4, "no answer to Hello")?;
        if f.peak_kb > RSS_BOUND_KB || f.wall > Duration::from_secs(30) {
            return Err(format!(
                "{dev}: peak RSS {} kB (bound {RSS_BOUND_KB}), {:?} (setup deadline 3 s)",
                f.peak_kb, f.wall
            ));
        }
        assert!(
            !dir.join("results").exists(),
            "a run that never flew wrote results"
        );
    }
    Ok(())
}

#[test]
fn a_flooded_node_is_bounded_in_memory() -> R {
    for dev in ["/dev/zero", "/dev/urandom"] {
        let input = std::fs::File::open(dev).map_err(|e| e.to_string())?;
        let child = Command::new(NODE)
            .arg("--stdio")
            .stdin(input)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| e.to_string())?;
        let f = watch(child, Duration::from_secs(4))?;
        no_panic(&f)?;
        assert_eq!(f.code, None, "the node stopped serving: {}", f.stderr);
        if f.peak_kb > RSS_BOUND_KB {
            return Err(format!(
                "node on {dev}: peak RSS {} kB over {RSS_BOUND_KB}",
                f.peak_kb
            ));
        }
    }
    let child = Command::new(NODE)
        .args(["--serial", "/dev/zero"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| e.to_string())?;
    let f = watch(child, Duration::from_secs(4))?;
    no_panic(&f)?;
    if f.peak_kb > RSS_BOUND_KB {
        return Err(format!(
            "node --serial /dev/zero: peak RSS {} kB",
            f.peak_kb
        ));
    }
    Ok(())
}

#[test]
fn huge_or_invalid_values_are_refused_with_the_key_named() -> R {
    let dir = scratch("values");
    for (args, message) in [
        (
            vec!["run", "--link", "loopback", "--inject", "retry_ms=1e300"],
            "retry_ms=1e300",
        ),
        (
            vec![
                "run",
                "--link",
                "loopback",
                "--inject",
                "step_timeout_ms=inf",
            ],
            "step_timeout_ms=inf",
        ),
        (
            vec!["run", "--link", "loopback", "--inject", "delay_ms=1e300"],
            "delay_ms=1e300",
        ),
        (vec!["run", "--duration", "1e9"], "at most 1000000"),
        (
            vec![
                "run",
                "--link",
                "loopback",
                "--record-link",
                "results/link.cap",
            ],
            "inside --out",
        ),
        (vec!["run", "--duration", "nan"], "duration"),
        (vec!["drift", "--duration", "1e12"], "duration/dt"),
    ] {
        let f = run(&args, &dir, 30)?;
        expect(&f, 3, message).map_err(|e| format!("{args:?}: {e}"))?;
    }
    for (section, key, value, message) in [
        ("environment", "stiffness", "inf", "environment.stiffness"),
        ("environment", "damping", "inf", "environment.damping"),
        ("environment", "depth", "inf", "environment.depth"),
        ("plant", "substeps", "4000000000", "plant.substeps"),
        ("controller", "dt", "1.0", "dt"),
        ("controller", "dt", "1e-9", "at most 1000000"),
    ] {
        let path = write_scenario(&dir, |t| set_key(&t, section, key, value))?;
        let p = path.to_string_lossy().into_owned();
        let f = run(&["run", "--scenario", &p], &dir, 30)?;
        expect(&f, 3, message).map_err(|e| format!("[{section}] {key} = {value}: {e}"))?;
        let f = run(&["scenario", "--check", &p], &dir, 30)?;
        expect(&f, 3, message)?;
    }
    let f = watch(
        Command::new(NODE)
            .args(["--stdio", "--watchdog-ms", "nan"])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| e.to_string())?,
        Duration::from_secs(10),
    )?;
    no_panic(&f)?;
    if f.code == Some(0) || f.code.is_none() || !f.stderr.contains("--watchdog-ms") {
        return Err(format!(
            "--watchdog-ms nan accepted: {:?} {}",
            f.code, f.stderr
        ));
    }
    Ok(())
}

#[test]
fn full_and_closed_stdout_are_errors_not_panics() -> R {
    let dir = scratch("stdout");
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .map_err(|e| e.to_string())?;
    let child = sim_host(&["scenario", "--print-default"], &dir)
        .stdout(full)
        .spawn()
        .map_err(|e| e.to_string())?;
    let f = watch(child, Duration::from_secs(10))?;
    expect(&f, 5, "stdout")?;
    // A reader that goes away (`| head -1`): the run ends with the output error, its results
    // written whole before the table is printed.
    let mut child = sim_host(&["run", "--quiet", "--duration", "0.3"], &dir)
        .spawn()
        .map_err(|e| e.to_string())?;
    drop(child.stdout.take());
    let f = watch(child, Duration::from_secs(60))?;
    expect(&f, 5, "stdout")?;
    Ok(())
}

fn rows_of(trace: &Path) -> Result<Vec<String>, String> {
    let text = std::fs::read_to_string(trace).map_err(|e| format!("{}: {e}", trace.display()))?;
    if !text.ends_with('\n') {
        return Err(format!("{} cut mid-row", trace.display()));
    }
    Ok(text.lines().map(str::to_owned).collect())
}

fn summary(dir: &Path) -> Result<serde_json::Value, String> {
    let text = std::fs::read_to_string(dir.join("summary.json")).map_err(|e| e.to_string())?;
    serde_json::from_str(&text).map_err(|e| e.to_string())
}

#[test]
fn an_interrupted_run_replaces_the_old_results_and_is_marked_incomplete() -> R {
    let dir = scratch("interrupt");
    let f = run(&["run", "--quiet", "--duration", "0.2"], &dir, 60)?;
    expect(&f, 0, "")?;
    let results = dir.join("results");
    assert!(results.join("COMPLETE").exists());
    // 300 s of flight (the mission, then its hold): long enough to be interrupted on a
    // fast machine too (the 25 s mission flies in 0.2 s on a 2-core AMD EPYC).
    let child = sim_host(&["run", "--quiet", "--duration", "300"], &dir)
        .spawn()
        .map_err(|e| e.to_string())?;
    let pid = child.id();
    // Interrupt once the new run's trace is being written.
    let start = Instant::now();
    let staging = dir.join(format!(".results.partial-{pid}"));
    while !staging.join("trace.csv").exists() && start.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    // Until the swap, a reader sees the previous complete run.
    assert!(results.join("COMPLETE").exists());
    Command::new("kill")
        .args(["-INT", &pid.to_string()])
        .status()
        .map_err(|e| e.to_string())?;
    let f = watch(child, Duration::from_secs(60))?;
    expect(&f, 130, "interrupted")?;
    assert!(
        !results.join("COMPLETE").exists(),
        "old COMPLETE marker mixed in"
    );
    let marker = std::fs::read_to_string(results.join("INCOMPLETE")).map_err(|e| e.to_string())?;
    assert!(marker.contains("interrupted"), "{marker}");
    let s = summary(&results)?;
    assert_eq!(s["run"]["status"], "interrupted");
    let rows = rows_of(&results.join("trace.csv"))?;
    assert_eq!(
        Some(rows.len() as u64 - 1),
        s["run"]["steps_flown"].as_u64(),
        "trace rows and the summary disagree"
    );
    assert!(rows.len() > 2 && rows.len() < 300_002);
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .map_err(|e| e.to_string())?
        .filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "staging folders left: {leftovers:?}");
    Ok(())
}

#[test]
fn a_run_that_fails_mid_flight_writes_its_partial_trace_and_why() -> R {
    let dir = scratch("fail");
    // The link is cut for good at 0.3 s; the host gives up after 100 ms of silence.
    let f = run(
        &[
            "run",
            "--quiet",
            "--duration",
            "1",
            "--link",
            "loopback",
            "--inject",
            "cut_at=0.3,dead_ms=100",
        ],
        &dir,
        60,
    )?;
    expect(&f, 4, "the run failed at t = ")?;
    let results = dir.join("results");
    let s = summary(&results)?;
    assert_eq!(s["run"]["status"], "failed");
    let cause = s["run"]["cause"].as_str().unwrap_or_default();
    assert!(cause.contains("step") && cause.contains("t = "), "{cause}");
    assert!(results.join("INCOMPLETE").exists() && !results.join("COMPLETE").exists());
    let rows = rows_of(&results.join("trace.csv"))?;
    assert_eq!(
        Some(rows.len() as u64 - 1),
        s["run"]["steps_flown"].as_u64()
    );
    Ok(())
}

#[test]
fn compare_into_an_earlier_run_leaves_no_stale_files() -> R {
    let dir = scratch("compare");
    let f = run(&["run", "--quiet", "--duration", "0.2"], &dir, 60)?;
    expect(&f, 0, "")?;
    let f = run(&["compare", "--quiet", "--duration", "0.2"], &dir, 120)?;
    expect(&f, 0, "")?;
    let results = dir.join("results");
    assert!(
        !results.join("trace.csv").exists(),
        "run's trace.csv left beside compare's"
    );
    assert!(!results.join("summary.json").exists());
    for law in ["ppc", "pd"] {
        assert!(results.join(law).join("trace.csv").exists());
    }
    Ok(())
}

#[test]
fn the_output_folder_is_checked_before_the_flight() -> R {
    let dir = scratch("outdir");
    std::fs::write(dir.join("a-file"), "x").map_err(|e| e.to_string())?;
    std::fs::create_dir_all(dir.join("notes")).map_err(|e| e.to_string())?;
    std::fs::write(dir.join("notes").join("thesis.tex"), "precious").map_err(|e| e.to_string())?;
    for (out, message) in [
        ("a-file", "not a folder"),
        ("notes", "not a sim-host results folder"),
        (".", "name a folder"),
    ] {
        let f = run(&["run", "--quiet", "--out", out], &dir, 30)?;
        expect(&f, 5, message)?;
        // Refused at once, not after a 25 s flight.
        assert!(f.stdout.is_empty(), "flew before refusing: {}", f.stdout);
    }
    assert!(dir.join("notes").join("thesis.tex").exists());
    Ok(())
}

#[test]
fn check_exits_1_when_a_claim_fails_and_usage_errors_exit_2() -> R {
    let dir = scratch("check");
    // PD misses the position claim (docs/RESULTS.md).
    let f = run(
        &["run", "--quiet", "--controller", "pd", "--check"],
        &dir,
        300,
    )?;
    expect(&f, 1, "claim")?;
    let f = run(&["run", "--no-such-flag"], &dir, 30)?;
    no_panic(&f)?;
    assert_eq!(f.code, Some(2), "{}", f.stderr);
    let f = run(&["--help"], &dir, 30)?;
    assert_eq!(f.code, Some(0));
    assert!(f.stdout.contains("Exit codes"), "{}", f.stdout);
    Ok(())
}

#[test]
fn pipe_finds_its_node_without_a_second_binary() -> R {
    // `sim-host run --link pipe` runs `sim-host node --stdio`: nothing else to build. The
    // executable is copied alone into an empty folder (as `cargo run -p sim-host` builds
    // only it), so no `controller-node` can be found beside it.
    let dir = scratch("pipe");
    let alone = dir.join("sim-host");
    std::fs::copy(SIM_HOST, &alone).map_err(|e| e.to_string())?;
    let f = Command::new(&alone)
        .args(["run", "--quiet", "--duration", "0.05", "--link", "pipe"])
        .current_dir(&dir)
        .env_remove("CONTROLLER_NODE")
        .output()
        .map_err(|e| e.to_string())?;
    let stderr = String::from_utf8_lossy(&f.stderr);
    assert!(f.status.success(), "{stderr}");
    assert!(
        stderr.contains("controller-node: session started"),
        "{stderr}"
    );
    Ok(())
}

#[test]
fn node_settings_the_node_would_refuse_are_invalid_input() -> R {
    // Uploaded as node keys (PROTOCOL.md §14.1): refused before anything is flown (exit 3),
    // not a setup that fails (exit 4).
    let d = scratch("node-keys");
    for inject in ["max_step_jump=0", "watchdog_ms=20000", "heartbeat_ms=5"] {
        let f = run(
            &[
                "run", "--quiet", "--link", "loopback", "--inject", inject, "--out", "r",
            ],
            &d,
            60,
        )?;
        let key = inject.split('=').next().unwrap_or_default();
        expect(&f, 3, key).map_err(|e| format!("{inject}: {e}"))?;
        if d.join("r").exists() {
            return Err(format!("{inject}: results written"));
        }
    }
    Ok(())
}
