//! Output sets under contention: concurrent runs into one folder, and a full disk. Each must
//! leave one run's whole set, or nothing of its own and the older set as it was.

mod common;

use common::{files, temp_dir};
use std::process::Stdio;

fn words(v: &[&str]) -> Vec<String> {
    v.iter().map(|a| a.to_string()).collect()
}

/// Starts every command line in `dir` at once and asserts that each succeeds.
fn all_succeed_at_once(dir: &std::path::Path, lines: &[Vec<String>], round: usize) {
    let children: Vec<_> = lines
        .iter()
        .map(|args| {
            common::blurlab_command()
                .args(args)
                .current_dir(dir)
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for child in children {
        let o = child.wait_with_output().unwrap();
        assert!(
            o.status.success(),
            "round {round}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

/// Concurrent runs writing one output set into one folder (six `psf` at once, two different
/// kernels, ten rounds): every run succeeds, no temporary is left, and the folder always holds
/// one run's whole set — the `.npy` and the sidecar that describes it. Before, a run removed the
/// temporaries of another that was still writing (its rename then failed: 24 of 30 runs in one
/// trial) and two runs' renames could interleave (a `.npy` beside the other kernel's sidecar).
#[test]
fn concurrent_runs_into_one_folder_leave_one_whole_set() {
    let dir = temp_dir("concurrent");
    for round in 0..10 {
        let lines: Vec<Vec<String>> = (0..6)
            .map(|i| {
                let radius = if i % 2 == 0 { "200" } else { "150" };
                words(&["psf", &format!("disc:radius={radius}"), "--out", "p.npy"])
            })
            .collect();
        all_succeed_at_once(&dir, &lines, round);
        assert_eq!(files(&dir), ["p.json", "p.npy"], "round {round}");
        let sidecar: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("p.json")).unwrap()).unwrap();
        let side = sidecar["shape"][0].as_u64().unwrap();
        let header = String::from_utf8_lossy(&std::fs::read(dir.join("p.npy")).unwrap()[..128]).to_string();
        assert!(
            header.contains(&format!("({side}, {side})")),
            "round {round}: sidecar {side}, npy {header}"
        );
    }
}

/// Three renders of different sizes into one folder that does not exist yet, at once (ten
/// rounds): every run succeeds, and the folder is one run's whole set — both pictures the size
/// its summary gives. Before, the runs that found the folder absent staged a new one and then
/// could not rename it onto the first's ("Directory not empty": 20 of 20 rounds had a failure).
#[test]
fn concurrent_renders_into_a_new_folder_leave_one_whole_set() {
    let dir = temp_dir("concurrent-render");
    let disc = blurlab::scene::BUILTIN.iter().find(|s| s.0 == "disc").unwrap().2;
    let sizes = [(24, 16), (40, 24), (56, 40)];
    for (k, (w, h)) in sizes.iter().enumerate() {
        let scene = disc.replacen("width = 160", &format!("width = {w}"), 1).replacen(
            "height = 120",
            &format!("height = {h}"),
            1,
        );
        std::fs::write(dir.join(format!("s{k}.toml")), scene).unwrap();
    }
    let png_size = |path: &std::path::Path| {
        let b = std::fs::read(path).unwrap();
        let be = |at: usize| u32::from_be_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]]) as u64;
        (be(16), be(20))
    };
    for round in 0..10 {
        let _ = std::fs::remove_dir_all(dir.join("o"));
        let lines: Vec<Vec<String>> = (0..sizes.len())
            .map(|k| words(&["render", &format!("s{k}.toml"), "--out", "o"]))
            .collect();
        all_succeed_at_once(&dir, &lines, round);
        let summary: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("o/summary.json")).unwrap()).unwrap();
        let size = (summary["width"].as_u64().unwrap(), summary["height"].as_u64().unwrap());
        for name in ["instantaneous.png", "blurred.png"] {
            assert_eq!(png_size(&dir.join("o").join(name)), size, "round {round}: {name}");
        }
        let hidden: Vec<String> = files(&dir)
            .into_iter()
            .filter(|f| f.starts_with('.') || f.contains("/."))
            .collect();
        assert!(hidden.is_empty(), "round {round}: left {hidden:?}");
    }
}

/// A full disk, made by a file-size limit (`ulimit -f`, with `SIGXFSZ` ignored so a write past
/// it fails with `EFBIG` as one on a full disk fails with `ENOSPC`): the run fails with one
/// `error:` line naming the file, writes nothing of its set, and leaves an older set as it was.
#[test]
fn a_full_disk_leaves_nothing_of_the_set_and_the_older_set_whole() {
    let dir = temp_dir("full-disk");
    let program = common::blurlab_command().get_program().to_owned();
    std::fs::create_dir_all(dir.join("o")).unwrap();
    let older = [
        ("o/summary.json", &b"{\"older\": true}\n"[..]),
        ("o/blurred.png", &b"older picture"[..]),
    ];
    for (name, bytes) in older {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    let before = files(&dir);
    for (args, file) in [
        (&["render", "disc", "--out", "o"][..], "o/"),
        (&["psf", "disc:radius=200", "--out", "p.npy"], "p.npy"),
        (&["mtf", "uniform:length=9", "--out", "m.png", "--csv", "m.csv"], "m."),
    ] {
        let o = std::process::Command::new("bash")
            .arg("-c")
            .arg("trap '' XFSZ; ulimit -f 16; exec \"$0\" \"$@\"")
            .arg(&program)
            .args(args)
            .current_dir(&dir)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error: ")).collect();
        assert!(
            lines.len() == 1 && lines[0].contains(file) && lines[0].contains("File too large"),
            "{args:?}: {err}"
        );
        assert_eq!(files(&dir), before, "{args:?}");
        for (name, bytes) in older {
            assert_eq!(std::fs::read(dir.join(name)).unwrap(), bytes, "{args:?}: {name}");
        }
    }
}
