//! Every numeric leaf of a TOML tree, by its path of keys and array indices, and the leaf at a
//! path: what the fuzzing harness (`analysis/src/bin/fuzz/`) and the suite's scene fuzz test
//! (`tests/scene_fuzz.rs`, through `#[path]`) mutate scene files with.

/// Every numeric leaf of `v`, as key/index paths (`#i` for an index), appended to `out`.
pub fn numeric_leaves(v: &toml::Value, path: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match v {
        toml::Value::Integer(_) | toml::Value::Float(_) => out.push(path.clone()),
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                path.push(format!("#{i}"));
                numeric_leaves(x, path, out);
                path.pop();
            }
        }
        toml::Value::Table(t) => {
            for (k, x) in t {
                path.push(k.clone());
                numeric_leaves(x, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

/// The leaf at `path`, if the tree has one there.
pub fn leaf_mut<'a>(v: &'a mut toml::Value, path: &[String]) -> Option<&'a mut toml::Value> {
    let mut v = v;
    for k in path {
        v = match k.strip_prefix('#') {
            Some(i) => v.as_array_mut()?.get_mut(i.parse::<usize>().ok()?)?,
            None => v.as_table_mut()?.get_mut(k)?,
        };
    }
    Some(v)
}
