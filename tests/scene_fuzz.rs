//! Built-in scene files with one number replaced by an extreme value, through both stages at a
//! small size: each is either refused as bad input, naming a field, or renders to finite pixels
//! and a finite summary (never a panic or a non-finite output), each within seconds.

use blurlab::scene::{Scene, BUILTIN};
use proptest::prelude::*;
use std::path::Path;

#[path = "../analysis/src/bin/fuzz/leaves.rs"]
mod leaves;

use leaves::{leaf_mut, numeric_leaves};

/// The leaf at `path` (every path comes from `numeric_leaves` of the same tree).
fn leaf<'a>(v: &'a mut toml::Value, path: &[String]) -> &'a mut toml::Value {
    leaf_mut(v, path).expect("a path numeric_leaves found")
}

fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => (-3.0f64..3.0).prop_map(|e| 10f64.powf(e)),
        3 => (-99.0f64..99.0).prop_map(|e| 10f64.powf(e)),
        2 => (-3.0f64..3.0).prop_map(|e| -(10f64.powf(e))),
        1 => Just(0.0),
        1 => Just(-1.0),
        1 => Just(1e-320),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 800,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5CE7E),
        ..ProptestConfig::default()
    })]

    #[test]
    fn every_mutated_scene_renders_finitely_or_is_refused(scene in 0..BUILTIN.len(), pick in any::<prop::sample::Index>(), value in wild(), integer in any::<bool>()) {
        let (name, _, src) = BUILTIN[scene];
        let mut tree: toml::Value = toml::from_str(src).unwrap();
        let mut leaves = vec![];
        numeric_leaves(&tree, &mut vec![], &mut leaves);
        let path = pick.get(&leaves).clone();
        let old = leaf(&mut tree, &path).clone();
        *leaf(&mut tree, &path) = if integer && old.is_integer() && value.abs() < 9e18 {
            toml::Value::Integer(value as i64)
        } else {
            toml::Value::Float(value)
        };
        let text = toml::to_string(&tree).unwrap();
        let label = format!("{name}: {} = {value:e}", path.join("."));
        let (tx, rx) = std::sync::mpsc::channel();
        let text2 = text.clone();
        std::thread::spawn(move || {
            let result = Scene::parse(&text2, Path::new("m.toml")).and_then(|mut s| {
                s.camera.width = s.camera.width.min(24);
                s.camera.height = s.camera.height.min(18);
                s.camera.samples = s.camera.samples.min(2);
                let p = blurlab::pipeline::stages(&s, &blurlab::blur::Settings::default())?;
                let r = blurlab::render::Renderer::new(&s).render_reference(2, 1)?;
                Ok((p, r))
            });
            let _ = tx.send(result);
        });
        match rx.recv_timeout(std::time::Duration::from_secs(20)) {
            Ok(Ok((p, r))) => {
                let finite = |a: &ndarray::Array2<f64>| a.iter().all(|v| v.is_finite());
                prop_assert!(p.merged.rgb.iter().all(finite) && finite(&p.merged.time), "{label}: non-finite stage-2 output");
                prop_assert!(r.iter().all(finite), "{label}: non-finite reference");
                prop_assert!(p.reports.iter().all(|l| l.variance.is_finite() && l.travel.is_finite()), "{label}: non-finite report");
            }
            Ok(Err(e)) => prop_assert!(e.is_input_error(), "{label}: {e}"),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => prop_assert!(false, "{label}: ran past 20 s"),
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => prop_assert!(false, "{label}: panicked"),
        }
    }
}
