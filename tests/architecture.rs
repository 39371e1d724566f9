//! The layout is the pipeline: every top-level module sits on a floor and uses only modules on
//! floors above it; inside a folder the files import each other without a circle; no file passes
//! 600 lines and no function 120 lines without a reason written at its top; and the README's
//! module map lists exactly the files under `src/`. Reads the checkout's own sources, nothing else.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The floors of `src/lib.rs`'s table: a module may use modules on lower numbers only.
const FLOORS: &[(&str, u32)] = &[
    ("error", 0),
    ("numeric", 1),
    ("geometry", 1),
    ("metrics", 1),
    ("progress", 1),
    ("stats", 1),
    ("budget", 1),
    ("io", 2),
    ("plot", 3),
    ("psf", 4),
    ("transfer", 5),
    ("spectrum", 6),
    ("sfr", 6),
    ("convolve", 7),
    ("scene", 8),
    ("render", 9),
    ("blur", 10),
    ("pipeline", 11),
    ("report", 12),
];

struct Source {
    /// Top-level module.
    top: String,
    /// File stem inside its folder (`mod` for a folder's root or a top-level file).
    stem: String,
    path: PathBuf,
    text: String,
}

fn sources() -> Vec<Source> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut out = vec![];
    let mut stack = vec![root.clone()];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                if p.file_name().unwrap() != "bin" {
                    stack.push(p);
                }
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
                [folder, file] => (folder.clone(), file.clone()),
                _ => panic!("{} is nested deeper than one folder", p.display()),
            };
            out.push(Source {
                top,
                stem,
                text: std::fs::read_to_string(&p).unwrap(),
                path: p,
            });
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

fn floor(module: &str) -> u32 {
    FLOORS
        .iter()
        .find(|f| f.0 == module)
        .unwrap_or_else(|| panic!("module `{module}` has no floor in tests/architecture.rs (and lib.rs)"))
        .1
}

#[test]
fn every_module_uses_only_the_floors_above_it() {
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
    for s in &all {
        for line in code(&s.text) {
            for used in after(line, "crate::") {
                let used = macros.get(&used).cloned().unwrap_or(used);
                if used == s.top || used == "Error" || used == "Result" {
                    continue;
                }
                if floor(&used) >= floor(&s.top) {
                    wrong.push(format!(
                        "{} uses `{used}` (floor {} ≥ {})",
                        s.path.display(),
                        floor(&used),
                        floor(&s.top)
                    ));
                }
            }
        }
    }
    assert!(wrong.is_empty(), "imports against the pipeline:\n{}", wrong.join("\n"));
}

/// Within each folder: the files each file uses (`super::x`, `crate::folder::x`, and for the
/// folder's root its own `x::` paths); an item of the root (`super::Item`) counts as the root.
fn folder_edges() -> BTreeMap<String, BTreeMap<String, BTreeSet<String>>> {
    let all = sources();
    let mut folders: BTreeMap<String, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
    for s in &all {
        let siblings: BTreeSet<String> = all.iter().filter(|o| o.top == s.top).map(|o| o.stem.clone()).collect();
        if siblings.len() == 1 {
            continue;
        }
        let mut uses = BTreeSet::new();
        for line in code(&s.text) {
            let t = line.trim_start();
            let declaration = t.starts_with("mod ") || t.starts_with("pub mod ") || t.starts_with("pub use ");
            let mut names = after(line, &format!("crate::{}::", s.top));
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
        folders.entry(s.top.clone()).or_default().insert(s.stem.clone(), uses);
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
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<PathBuf> = sources().into_iter().map(|s| s.path).collect();
    for dir in ["src/bin/blurlab", "tests", "analysis", "benches"] {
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
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let map = readme
        .split("## Layout")
        .nth(1)
        .and_then(|s| s.split("```").nth(1))
        .expect("README has a `## Layout` section with a code block");
    let listed: BTreeSet<String> = map
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .filter(|w| w.starts_with("src/") && w.ends_with(".rs"))
        .map(str::to_string)
        .collect();
    let mut actual: BTreeSet<String> = sources()
        .iter()
        .map(|s| s.path.strip_prefix(root).unwrap().display().to_string())
        .collect();
    actual.insert("src/lib.rs".into());
    for e in std::fs::read_dir(root.join("src/bin/blurlab")).unwrap() {
        actual.insert(e.unwrap().path().strip_prefix(root).unwrap().display().to_string());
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
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let theory = std::fs::read_to_string(root.join("docs/THEORY.md")).unwrap();
    let headings: BTreeSet<String> = theory
        .lines()
        .filter(|l| l.starts_with('#'))
        .filter_map(|l| l.split_whitespace().find(|w| w.starts_with('§')))
        .map(|w| w.trim_start_matches('§').to_string())
        .collect();
    let mut files: Vec<PathBuf> = sources().into_iter().map(|s| s.path).collect();
    files.push(root.join("README.md"));
    for dir in ["src/bin/blurlab", "tests", "analysis"] {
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
