//! Faults during a bake, with the real binary: a kill while writing, a read-only output
//! folder, a full disk, an input edited mid-bake, one output path named twice. Each must
//! end with a clear message, the old output intact and a lock that never vouches for a
//! file that is not on disk.
//!
//! The bake here is the demo in `targets: frames` mode: 420 morph targets, an 11 MB .glb,
//! so writing (and its fsync) takes long enough to be caught in the act.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::util::{facebake, private_demo, s};
use crate::util::{note, temp_dir};

const GLB: &str = "demo_head.glb";
const LOCK: &str = "demo_head.lock";

/// A private demo (fixtures copied, so they can be edited) baking every frame.
fn big_demo(dir: &Path) -> PathBuf {
    let recipe = private_demo(dir);
    edit(&recipe, "targets: keyshapes", "targets: frames");
    // A big file is what these tests need, not the rotation-aware step on each of its 420
    // frames: in a debug build that step made each bake several seconds slower.
    edit(
        &recipe,
        "constraint_weight: 5.0",
        "rotations: 0\n  constraint_weight: 5.0",
    );
    recipe
}

fn edit(file: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(file).unwrap();
    assert!(text.contains(from), "`{from}` not in {}", file.display());
    std::fs::write(file, text.replacen(from, to, 1)).unwrap();
}

fn bake_ok(recipe: &Path, out: &Path) -> Vec<u8> {
    let (code, _, err) = facebake(&["bake", s(recipe), "--out", s(out), "-q", "--force"]);
    assert_eq!(code, 0, "{err}");
    std::fs::read(out.join(GLB)).unwrap()
}

fn spawn_bake(recipe: &Path, out: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_facebake"))
        .args(["bake", s(recipe), "--out", s(out), "-q", "--force"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Temporary files (`.<name>.tmp-<pid>`) in `dir`.
fn temps(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|rd| {
            rd.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.contains(".tmp-"))
                .collect()
        })
        .unwrap_or_default()
}

/// Waits (polling every 0.2 ms) until `child` has a temporary output file in `out`, or
/// has exited. True if the file was seen while the child still ran.
fn wait_for_temp(child: &mut Child, out: &Path) -> bool {
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(120) {
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        if temps(out)
            .iter()
            .any(|n| n.starts_with(&format!(".{GLB}.tmp-")))
        {
            return true;
        }
        std::thread::sleep(Duration::from_micros(200));
    }
    panic!("the bake neither wrote nor finished in 120 s");
}

/// The invariants after any interruption: the .glb is one of the allowed complete files,
/// and a lock on disk lists only outputs that are there with its hashes.
fn assert_consistent(out: &Path, allowed: &[&[u8]], when: &str) {
    let glb = std::fs::read(out.join(GLB)).unwrap_or_else(|e| panic!("{when}: no .glb: {e}"));
    assert!(
        allowed.contains(&glb.as_slice()),
        "{when}: the .glb ({} bytes) is neither the old nor the new complete file",
        glb.len()
    );
    gltf::Gltf::from_slice(&glb).unwrap_or_else(|e| panic!("{when}: .glb does not load: {e}"));
    if let Ok(text) = std::fs::read_to_string(out.join(LOCK)) {
        let lock: serde_json::Value = serde_json::from_str(&text)
            .unwrap_or_else(|e| panic!("{when}: the lock is not whole JSON: {e}"));
        for o in lock["outputs"].as_array().unwrap() {
            let path = out.join(o["path"].as_str().unwrap());
            let on_disk = facebake::pipeline::manifest::hash_file(&path).unwrap_or_else(|_| {
                panic!("{when}: the lock lists {} which is gone", path.display())
            });
            assert_eq!(
                on_disk,
                o["sha256"].as_str().unwrap(),
                "{when}: the lock vouches for a {} that is not on disk",
                path.display()
            );
        }
    }
}

#[test]
fn kill_9_while_writing_leaves_the_old_or_the_new_file_never_a_broken_one() {
    let dir = temp_dir("fault-kill");
    let recipe = big_demo(&dir);
    let (out, reference) = (dir.join("out"), dir.join("ref"));
    let old = bake_ok(&recipe, &out);
    edit(&recipe, "constraint_weight: 5.0", "constraint_weight: 6.0");
    let t0 = Instant::now();
    let new = bake_ok(&recipe, &reference);
    let full = t0.elapsed();
    assert_ne!(old, new, "the edit must change the output");
    let allowed: [&[u8]; 2] = [&old, &new];

    // 1. Killed the moment the new .glb's temporary file appears (retried if the bake
    //    outran the poll): the old file must be exactly there.
    let mut caught = false;
    for attempt in 0..5 {
        let mut child = spawn_bake(&recipe, &out);
        let seen = wait_for_temp(&mut child, &out);
        child.kill().unwrap(); // SIGKILL
        let status = child.wait().unwrap();
        if seen && status.code().is_none() {
            caught = true;
            assert_eq!(
                std::fs::read(out.join(GLB)).unwrap(),
                old,
                "killed while writing: the old file was not kept"
            );
            assert!(
                !temps(&out).is_empty(),
                "a kill -9 cannot clean up after itself"
            );
        }
        assert_consistent(&out, &allowed, &format!("kill on write, attempt {attempt}"));
        if caught {
            break;
        }
    }
    assert!(caught, "no kill landed while the output was being written");

    // 2. Killed at delays spread over a whole bake.
    for tenth in [2, 4, 6, 8, 9, 10, 11, 13] {
        let mut child = spawn_bake(&recipe, &out);
        std::thread::sleep(full * tenth / 10);
        child.kill().unwrap();
        let status = child.wait().unwrap();
        let when = format!("kill at {tenth}/10 of a bake ({status})");
        assert_consistent(&out, &allowed, &when);
        let (code, _, _) = facebake(&["verify", s(&recipe), "--out", s(&out)]);
        assert!(code == 0 || code == 1, "{when}: verify exit {code}");
    }

    // 3. The next bake finishes the job and sweeps the dead processes' temporary files.
    let (code, _, err) = facebake(&["bake", s(&recipe), "--out", s(&out), "-q"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(std::fs::read(out.join(GLB)).unwrap(), new);
    assert_eq!(facebake(&["verify", s(&recipe), "--out", s(&out)]).0, 0);
    assert_eq!(temps(&out), Vec::<String>::new());
}

/// A bake killed while writing leaves `.<name>.tmp-<pid>` files. A later bake that finds
/// the outputs up to date (the killed one was redoing a finished job) writes nothing, and
/// must still sweep them: a dead process's files go, a live process's stay.
#[test]
fn an_up_to_date_bake_sweeps_a_killed_bake_s_temporary_files() {
    let dir = temp_dir("fault-sweep");
    let recipe = private_demo(&dir);
    let out = dir.join("out");
    let (code, _, err) = facebake(&["bake", s(&recipe), "--out", s(&out), "-q"]);
    assert_eq!(code, 0, "{err}");
    let glb = std::fs::read(out.join(GLB)).unwrap();
    let mut dead = Command::new("true").spawn().unwrap();
    let dead_pid = dead.id();
    dead.wait().unwrap();
    let alive = std::process::id();
    let left = [
        format!(".{GLB}.tmp-{dead_pid}"),
        format!(".{LOCK}.tmp-{dead_pid}"),
    ];
    let kept = format!(".{GLB}.tmp-{alive}");
    for name in left.iter().chain([&kept]) {
        std::fs::write(out.join(name), b"partial").unwrap();
    }
    let (code, stdout, err) = facebake(&["bake", s(&recipe), "--out", s(&out)]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("up to date"), "{stdout}");
    assert_eq!(std::fs::read(out.join(GLB)).unwrap(), glb);
    assert_eq!(
        temps(&out),
        vec![kept.clone()],
        "the dead bake's files go, the live one's stay"
    );
    std::fs::remove_file(out.join(kept)).unwrap();
}

/// The effective user id (`id -u`).
fn euid() -> u32 {
    let out = Command::new("id").arg("-u").output().unwrap();
    String::from_utf8_lossy(&out.stdout).trim().parse().unwrap()
}

#[test]
fn read_only_output_folder_fails_clearly_and_keeps_the_old_file() {
    use std::os::unix::fs::PermissionsExt;
    use std::os::unix::process::CommandExt;
    let dir = temp_dir("fault-readonly");
    let recipe = big_demo(&dir);
    let out = dir.join("out");
    let old = bake_ok(&recipe, &out);
    let old_lock = std::fs::read(out.join(LOCK)).unwrap();
    edit(&recipe, "constraint_weight: 5.0", "constraint_weight: 6.0");
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o555)).unwrap();
    // root ignores the mode bits: then the bake runs as `nobody` (uid 65534), for whom
    // the kernel enforces them. The probe proves the folder really refuses a new file.
    let as_user = |cmd: &mut Command| -> std::process::Output {
        if euid() == 0 {
            cmd.uid(65534).gid(65534);
        }
        cmd.output().unwrap()
    };
    let probe = as_user(Command::new("touch").arg(out.join("probe")));
    assert!(
        !probe.status.success(),
        "the folder is writable after chmod 555: the test would prove nothing"
    );
    let res = as_user(Command::new(env!("CARGO_BIN_EXE_facebake")).args([
        "bake",
        s(&recipe),
        "--out",
        s(&out),
        "--force",
    ]));
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o755)).unwrap();
    let err = String::from_utf8_lossy(&res.stderr);
    assert_eq!(res.status.code(), Some(1), "{err}");
    assert!(
        err.contains(GLB) && err.contains("cannot write") && err.contains("not writable"),
        "{err}"
    );
    assert_eq!(std::fs::read(out.join(GLB)).unwrap(), old);
    assert_eq!(std::fs::read(out.join(LOCK)).unwrap(), old_lock);
    assert_eq!(temps(&out), Vec::<String>::new());

    // An output folder whose parent is a file: no folder can be made there.
    std::fs::write(dir.join("a_file"), b"x").unwrap();
    let bad = dir.join("a_file/out");
    let (code, _, err) = facebake(&["bake", s(&recipe), "--out", s(&bad)]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("a_file/out") && err.contains("is a file, not a folder"),
        "{err}"
    );
}

#[test]
fn full_disk_fails_clearly_and_keeps_the_old_file_without_leftovers() {
    let dir = temp_dir("fault-full");
    let recipe = big_demo(&dir);
    let out = dir.join("out");
    let old = bake_ok(&recipe, &out);
    let old_lock = std::fs::read(out.join(LOCK)).unwrap();
    edit(&recipe, "constraint_weight: 5.0", "constraint_weight: 6.0");
    // A 1 MiB file-size limit (bash counts KiB) with SIGXFSZ ignored: writes past it
    // fail with EFBIG, the way a full disk fails with ENOSPC.
    let res = Command::new("bash")
        .args([
            "-c",
            "trap '' XFSZ; ulimit -f 1024; exec \"$0\" \"$@\"",
            env!("CARGO_BIN_EXE_facebake"),
            "bake",
            s(&recipe),
            "--out",
            s(&out),
            "--force",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&res.stderr);
    assert_eq!(res.status.code(), Some(1), "{err}");
    assert!(
        err.contains(GLB) && err.contains("the disk is full"),
        "{err}"
    );
    assert_eq!(std::fs::read(out.join(GLB)).unwrap(), old);
    assert_eq!(std::fs::read(out.join(LOCK)).unwrap(), old_lock);
    assert_eq!(
        temps(&out),
        Vec::<String>::new(),
        "a partial temporary file was left"
    );
    // The old output still verifies against the inputs it was made from.
    edit(&recipe, "constraint_weight: 6.0", "constraint_weight: 5.0");
    assert_eq!(facebake(&["verify", s(&recipe), "--out", s(&out)]).0, 0);
}

#[test]
fn input_edited_during_the_bake_is_named_and_never_locked() {
    let dir = temp_dir("fault-edit");
    let recipe = big_demo(&dir);
    let out = dir.join("out");
    bake_ok(&recipe, &out);
    edit(&recipe, "constraint_weight: 5.0", "constraint_weight: 6.0");
    let trc = dir.join("fixtures/demo_expressions.trc");
    let original = std::fs::read(&trc).unwrap();
    let mut edited = original.clone();
    edited.extend_from_slice(b"\n");
    let edited_hash = facebake::core::hash::hash_bytes(&edited);
    let mut caught = false;
    for attempt in 0..5 {
        std::fs::write(&trc, &original).unwrap();
        let before = (
            std::fs::read(out.join(GLB)).unwrap(),
            std::fs::read(out.join(LOCK)).unwrap(),
        );
        let mut child = spawn_bake(&recipe, &out);
        // The bake has read every input once it writes: edit the capture now.
        let writing = wait_for_temp(&mut child, &out);
        std::fs::write(&trc, &edited).unwrap();
        let res = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&res.stderr);
        let lock = std::fs::read_to_string(out.join(LOCK)).unwrap();
        assert!(
            !lock.contains(&edited_hash),
            "attempt {attempt}: the lock claims the edited capture the bake never read"
        );
        if res.status.code() == Some(1) {
            assert!(writing, "{err}");
            caught = true;
            assert!(
                err.contains("demo_expressions.trc: changed while the bake")
                    && err.contains("nothing was written for `demo_head`"),
                "{err}"
            );
            assert_eq!(std::fs::read(out.join(GLB)).unwrap(), before.0);
            assert_eq!(std::fs::read(out.join(LOCK)).unwrap(), before.1);
            assert_eq!(temps(&out), Vec::<String>::new());
            break;
        }
        assert_eq!(res.status.code(), Some(0), "{err}");
        note(&format!(
            "input_edited_during_the_bake: attempt {attempt} edited after the bake's last check; retrying"
        ));
    }
    assert!(
        caught,
        "no edit landed between the bake's read and its commit"
    );
    // The lock on disk names the edited input as stale, and a new bake takes it in.
    let (code, stdout, _) = facebake(&["verify", s(&recipe), "--out", s(&out)]);
    assert_eq!(code, 1);
    assert!(stdout.contains("stale demo_head"), "{stdout}");
    assert_eq!(facebake(&["bake", s(&recipe), "--out", s(&out), "-q"]).0, 0);
    assert!(
        std::fs::read_to_string(out.join(LOCK))
            .unwrap()
            .contains(&edited_hash)
    );
}

#[test]
fn one_output_path_named_twice_is_exit_2_before_any_work() {
    let dir = temp_dir("fault-twice");
    let recipe = private_demo(&dir);
    let text = std::fs::read_to_string(&recipe).unwrap();
    let start = text.find("  - name: demo_head").unwrap();
    let end = text.find("\nexpressions:").unwrap();
    let block = &text[start..end];
    // `Demo_Head.glb` and `demo_head.glb` are one file on macOS and Windows.
    let twice = text.replace(
        block,
        &format!("{block}{}", block.replace("demo_head\n", "Demo_Head\n")),
    );
    std::fs::write(&recipe, twice).unwrap();
    let out = dir.join("out");
    let bake = ["bake", s(&recipe), "--out", s(&out)];
    for args in [&bake[..], &["check", s(&recipe)]] {
        let (code, _, err) = facebake(args);
        let cmd = args[0];
        assert_eq!(code, 2, "{cmd}: {err}");
        assert!(
            err.contains("characters[1].name")
                && err.contains("also written by characters[0]")
                && err.contains("Demo_Head.glb"),
            "{cmd}: {err}"
        );
    }
    assert!(!out.exists(), "work was done before the error");

    // An output that would overwrite the bake's own input mesh.
    std::fs::write(&recipe, &text).unwrap();
    let mesh = dir.join("fixtures").join(GLB);
    let mesh_bytes = std::fs::read(&mesh).unwrap();
    let (code, _, err) = facebake(&["bake", s(&recipe), "--out", s(&dir.join("fixtures"))]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("would overwrite the input"), "{err}");
    assert_eq!(std::fs::read(&mesh).unwrap(), mesh_bytes);
}
