//! The layout is the pipeline, in every crate of the workspace (the library `src/`, the command
//! line `cli/src/`, the lab `analysis/src/`, the Python module `python/src/`): each crate's top-level modules sit on floors and a
//! module uses only modules on floors below its own; inside a folder the files import each other
//! without a circle; the library spawns no process and reads nothing of the checkout; no file
//! passes 600 lines and no function 120 lines without a reason written at its top; and the
//! README's module map lists exactly the files. Reads the checkout's own sources, nothing else.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The library's floors (`src/lib.rs`'s table): a module may use modules on lower numbers only.
const LIBRARY: &[(&str, u32)] = &[
    ("error", 0),
    ("numeric", 1),
    ("geometry", 1),
    ("bands", 1),
    ("progress", 1),
    ("budget", 1),
    ("io", 2),
    ("metrics", 2),
    ("psf", 3),
    ("chart", 3),
    ("transfer", 4),
    ("spectrum", 5),
    ("sfr", 5),
    ("check", 6),
    ("convolve", 7),
    ("scene", 8),
    ("render", 9),
    ("blur", 10),
    ("pipeline", 11),
];

/// The command line's library (`cli/src/lib.rs`): charts first, pages on them, the demo last.
const CLI: &[(&str, u32)] = &[
    ("calibration", 0),
    ("plot", 0),
    ("run_folder", 1),
    ("validate", 1),
    ("rendered_target", 1),
    ("rendered_expected", 2),
    ("rendered", 3),
    ("rendered_curtain", 4),
    ("rendered_page", 5),
    ("demo", 6),
];

/// The lab (`analysis/src/lib.rs`): baselines and oracles, then the measurements, then the
/// pages, then the index that runs them.
const LAB: &[(&str, u32)] = &[
    ("stats", 0),
    ("accumulate", 0),
    ("closed_form", 0),
    ("vector_blur", 0),
    ("bench", 0),
    ("peers_data", 1),
    ("planner_grid", 1),
    ("speed_measure", 1),
    ("sfr_peers", 1),
    ("sfr_real", 2),
    ("roofline", 2),
    ("convolution", 2),
    ("speed_vs_error", 2),
    ("shading_cost", 3),
    ("report", 4),
];

/// The Python module (`python/src/lib.rs`): how a call runs, arrays across the boundary, then
/// the entry points.
const PYTHON: &[(&str, u32)] = &[
    ("calls", 0),
    ("arrays", 1),
    ("models", 2),
    ("measure", 2),
    ("scenes", 2),
];

/// Each crate: its source folder, relative to the checkout, and its floors.
const CRATES: &[(&str, &[(&str, u32)])] = &[
    ("src", LIBRARY),
    ("cli/src", CLI),
    ("analysis/src", LAB),
    ("python/src", PYTHON),
];

fn checkout() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

struct Source {
    /// The crate's source folder (`src`, `cli/src`, `analysis/src`, `python/src`).
    krate: &'static str,
    /// Top-level module (`bin/NAME` for a program of the crate).
    top: String,
    /// File stem inside its folder (`mod` for a folder's root or a top-level file).
    stem: String,
    path: PathBuf,
    text: String,
}

/// Every `.rs` file of every crate, the crates' roots (`lib.rs`) left out.
fn sources() -> Vec<Source> {
    let mut out = vec![];
    for (krate, _) in CRATES {
        let root = checkout().join(krate);
        let mut stack = vec![root.clone()];
        while let Some(dir) = stack.pop() {
            for e in std::fs::read_dir(&dir).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                    continue;
                }
                if p.extension().is_none_or(|x| x != "rs") || p == root.join("lib.rs") {
                    continue;
                }
                let rel = p.strip_prefix(&root).unwrap();
                let parts: Vec<String> = rel
                    .iter()
                    .map(|s| s.to_string_lossy().trim_end_matches(".rs").to_string())
                    .collect();
                let (top, stem) = match parts.as_slice() {
                    [file] => (file.clone(), "mod".to_string()),
                    [bin, file] if bin == "bin" => (format!("bin/{file}"), "mod".to_string()),
                    [bin, program, file] if bin == "bin" => (
                        format!("bin/{program}"),
                        if file == "main" { "mod".into() } else { file.clone() },
                    ),
                    [folder, file] => (folder.clone(), file.clone()),
                    _ => panic!("{} is nested deeper than one folder", p.display()),
                };
                out.push(Source {
                    krate,
                    top,
                    stem,
                    text: std::fs::read_to_string(&p).unwrap(),
                    path: p,
                });
            }
        }
    }
    out.sort_by(|a, b| a.path.cmp(&b.path));
    out
}

/// Code lines: comments dropped (doc links are not imports).
fn code(text: &str) -> impl Iterator<Item = &str> {
    text.lines().filter(|l| !l.trim_start().starts_with("//"))
}

/// Identifiers following `prefix` in `line`: `prefix name` and, for `prefix{a::b, c}`, `a` and `c`.
fn after(line: &str, prefix: &str) -> Vec<String> {
    let ident = |s: &str| -> String { s.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect() };
    let mut out = vec![];
    let mut rest = line;
    while let Some(i) = rest.find(prefix) {
        let boundary = i == 0 || !rest[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_');
        rest = &rest[i + prefix.len()..];
        if !boundary {
            continue;
        }
        if let Some(group) = rest.strip_prefix('{') {
            let inner = &group[..group.find('}').unwrap_or(group.len())];
            out.extend(inner.split(',').map(|p| ident(p.trim())).filter(|s| !s.is_empty()));
        } else {
            let name = ident(rest);
            if !name.is_empty() {
                out.push(name);
            }
        }
    }
    out
}

/// The floor of `module` in `floors`; a crate's programs (`bin/…`) stand above every floor.
fn floor(floors: &[(&str, u32)], module: &str) -> u32 {
    if module.starts_with("bin/") {
        return u32::MAX;
    }
    floors
        .iter()
        .find(|f| f.0 == module)
        .unwrap_or_else(|| panic!("module `{module}` has no floor in tests/architecture.rs (and its lib.rs)"))
        .1
}

#[test]
fn every_module_uses_only_the_floors_below_it() {
    let mut wrong = vec![];
    let all = sources();
    // `#[macro_export]` macros live at the crate root (`crate::outln!`): each counts as a use
    // of the module that defines it.
    let macros: BTreeMap<String, String> = all
        .iter()
        .flat_map(|s| {
            code(&s.text)
                .filter_map(|l| l.trim_start().strip_prefix("macro_rules! "))
                .map(|m| (m.trim_end_matches([' ', '{']).to_string(), s.top.clone()))
                .collect::<Vec<_>>()
        })
        .collect();
    for s in all.iter().filter(|s| !s.top.starts_with("bin/")) {
        let floors = CRATES.iter().find(|c| c.0 == s.krate).unwrap().1;
        for line in code(&s.text) {
            // A top-level file's `super::` is the crate root.
            let mut used = after(line, "crate::");
            if s.stem == "mod" && !s.path.ends_with("mod.rs") {
                used.extend(after(line, "super::"));
            }
            for used in used {
                let used = macros.get(&used).cloned().unwrap_or(used);
                if used == s.top || used == "Error" || used == "Result" {
                    continue;
                }
                if floor(floors, &used) >= floor(floors, &s.top) {
                    wrong.push(format!(
                        "{} uses `{used}` (floor {} ≥ {})",
                        s.path.display(),
                        floor(floors, &used),
                        floor(floors, &s.top)
                    ));
                }
            }
        }
    }
    assert!(wrong.is_empty(), "imports against the pipeline:\n{}", wrong.join("\n"));
}

#[test]
fn the_library_spawns_nothing_and_reads_nothing_of_the_checkout() {
    let mut wrong = vec![];
    for s in sources().iter().filter(|s| s.krate == "src") {
        for (i, line) in code(&s.text).enumerate() {
            for word in [
                "std::process::Command",
                "process::Command",
                "CARGO_MANIFEST_DIR",
                "env!(\"CARGO",
            ] {
                if line.contains(word) {
                    wrong.push(format!("{}:{}: `{word}`", s.path.display(), i + 1));
                }
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "the library must not spawn processes or read the checkout:\n{}",
        wrong.join("\n")
    );
}

/// Within each folder: the files each file uses (`super::x`, `crate::folder::x`, and for the
/// folder's root its own `x::` paths); an item of the root (`super::Item`) counts as the root.
fn folder_edges() -> BTreeMap<String, BTreeMap<String, BTreeSet<String>>> {
    let all = sources();
    let mut folders: BTreeMap<String, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
    for s in &all {
        let siblings: BTreeSet<String> = all
            .iter()
            .filter(|o| o.top == s.top && o.krate == s.krate)
            .map(|o| o.stem.clone())
            .collect();
        if siblings.len() == 1 {
            continue;
        }
        let mut uses = BTreeSet::new();
        for line in code(&s.text) {
            let t = line.trim_start();
            let declaration = t.starts_with("mod ") || t.starts_with("pub mod ") || t.starts_with("pub use ");
            let mut names = if s.top.starts_with("bin/") {
                after(line, "crate::")
            } else {
                after(line, &format!("crate::{}::", s.top))
            };
            if s.stem != "mod" {
                names.extend(after(line, "super::"));
            } else if !declaration {
                for sib in &siblings {
                    if !after(line, &format!("{sib}::")).is_empty() && sib != "mod" {
                        names.push(sib.clone());
                    }
                }
            }
            for n in names {
                let target = if siblings.contains(&n) { n } else { "mod".to_string() };
                if target != s.stem {
                    uses.insert(target);
                }
            }
        }
        folders
            .entry(format!("{}/{}", s.krate, s.top))
            .or_default()
            .insert(s.stem.clone(), uses);
    }
    folders
}

#[test]
fn no_folder_has_an_import_circle() {
    let mut circles = vec![];
    for (folder, edges) in folder_edges() {
        // Depth-first search for a back edge.
        fn visit(
            n: &str,
            edges: &BTreeMap<String, BTreeSet<String>>,
            state: &mut BTreeMap<String, u8>,
            path: &mut Vec<String>,
            found: &mut Vec<String>,
        ) {
            state.insert(n.to_string(), 1);
            path.push(n.to_string());
            for m in edges.get(n).into_iter().flatten() {
                match state.get(m.as_str()).copied().unwrap_or(0) {
                    0 => visit(m, edges, state, path, found),
                    1 => {
                        let start = path.iter().position(|p| p == m).unwrap();
                        found.push(format!("{} → {m}", path[start..].join(" → ")));
                    }
                    _ => {}
                }
            }
            path.pop();
            state.insert(n.to_string(), 2);
        }
        let mut state = BTreeMap::new();
        let mut found = vec![];
        for n in edges.keys() {
            if state.get(n.as_str()).copied().unwrap_or(0) == 0 {
                visit(n, &edges, &mut state, &mut vec![], &mut found);
            }
        }
        circles.extend(found.into_iter().map(|c| format!("{folder}/: {c}")));
    }
    assert!(circles.is_empty(), "import circles:\n{}", circles.join("\n"));
}

/// Why a long file or function is long, if its file says so at its top.
fn excused(text: &str) -> bool {
    text.lines()
        .take(12)
        .any(|l| l.contains("Long file:") || l.contains("Long function:"))
}

#[test]
fn files_and_functions_stay_small() {
    let mut big = vec![];
    let root = checkout();
    let mut files: Vec<PathBuf> = sources().into_iter().map(|s| s.path).collect();
    for dir in ["tests", "cli/tests", "analysis/tests", "benches"] {
        for e in std::fs::read_dir(root.join(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "rs") {
                files.push(p);
            }
        }
    }
    for p in files {
        let text = std::fs::read_to_string(&p).unwrap();
        if excused(&text) {
            continue;
        }
        let lines: Vec<&str> = text.lines().collect();
        if lines.len() > 600 {
            big.push(format!("{}: {} lines", p.display(), lines.len()));
        }
        // rustfmt puts a function's closing brace at its own indentation.
        for (i, l) in lines.iter().enumerate() {
            let t = l.trim_start();
            let indent = &l[..l.len() - t.len()];
            let is_fn = ["fn ", "pub fn ", "pub(crate) fn ", "pub(super) fn "]
                .iter()
                .any(|k| t.starts_with(k))
                && !t.ends_with(';');
            if !is_fn {
                continue;
            }
            let close = format!("{indent}}}");
            if let Some(len) = lines[i + 1..].iter().position(|m| *m == close) {
                if len + 2 > 120 {
                    big.push(format!("{}:{}: `{}` has {} lines", p.display(), i + 1, t, len + 2));
                }
            }
        }
    }
    assert!(big.is_empty(), "too long:\n{}", big.join("\n"));
}

#[test]
fn the_readme_module_map_matches_the_tree() {
    let root = checkout();
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let map = readme
        .split("## Layout")
        .nth(1)
        .and_then(|s| s.split("```").nth(1))
        .expect("README has a `## Layout` section with a code block");
    let listed: BTreeSet<String> = map
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .filter(|w| w.ends_with(".rs"))
        .map(str::to_string)
        .collect();
    let mut actual: BTreeSet<String> = sources()
        .iter()
        .map(|s| s.path.strip_prefix(root).unwrap().display().to_string())
        .collect();
    for (krate, _) in CRATES {
        actual.insert(format!("{krate}/lib.rs"));
    }
    let missing: Vec<&String> = actual.difference(&listed).collect();
    let stale: Vec<&String> = listed.difference(&actual).collect();
    assert!(
        missing.is_empty() && stale.is_empty(),
        "README module map: not listed {missing:?}, listed but absent {stale:?}"
    );
}

#[test]
fn every_theory_citation_points_into_docs_theory() {
    let root = checkout();
    let theory = std::fs::read_to_string(root.join("docs/THEORY.md")).unwrap();
    let headings: BTreeSet<String> = theory
        .lines()
        .filter(|l| l.starts_with('#'))
        .filter_map(|l| l.split_whitespace().find(|w| w.starts_with('§')))
        .map(|w| w.trim_start_matches('§').to_string())
        .collect();
    let mut files: Vec<PathBuf> = sources().into_iter().map(|s| s.path).collect();
    files.push(root.join("README.md"));
    for dir in ["tests", "cli/tests", "analysis/tests", "analysis", "benches"] {
        for e in std::fs::read_dir(root.join(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.is_file() {
                files.push(p);
            }
        }
    }
    let mut bad = vec![];
    for p in files.into_iter().filter(|p| !p.ends_with("architecture.rs")) {
        let text = std::fs::read_to_string(&p).unwrap();
        // Citations may wrap: `THEORY` at a line's end and `§n` on the next doc line.
        let flat = text.replace("\n//! ", " ").replace("\n/// ", " ");
        for (i, _) in flat.match_indices('§') {
            let before = &flat[..i];
            let section: String = flat[i + '§'.len_utf8()..]
                .chars()
                .take_while(|c| c.is_ascii_digit() || *c == '.')
                .collect();
            let section = section.trim_end_matches('.').to_string();
            // A run such as "§2.3 and §4" or "§2–§4" cites THEORY once, at its start.
            let cited_theory =
                before.rsplit("THEORY").next().is_some_and(|gap| gap.len() < 40) || before.ends_with('–');
            if !cited_theory {
                bad.push(format!("{}: `§{section}` does not cite THEORY", p.display()));
            } else if !headings.contains(&section) {
                bad.push(format!(
                    "{}: THEORY §{section} has no heading in docs/THEORY.md",
                    p.display()
                ));
            }
        }
        if text.contains("NOTES") {
            bad.push(format!("{}: cites NOTES, a file outside the repository", p.display()));
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}
