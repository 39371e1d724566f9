//! Generated specs, extreme values included, through the PSF builder in process: every one
//! either builds a PSF of finite non-negative weights summing to 1 or is refused as bad input
//! (never a panic, an I/O-class error or a non-finite weight), each within seconds.

use blurlab::psf::{self, spec::Model, Options};
use proptest::prelude::*;

/// A number from anywhere in f64's range, signs and specials included.
fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => (-3.0f64..3.0).prop_map(|e| 10f64.powf(e)),
        2 => (-300.0f64..300.0).prop_map(|e| 10f64.powf(e)),
        2 => (-3.0f64..3.0).prop_map(|e| -(10f64.powf(e))),
        1 => Just(0.0),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(1e-320),
    ]
}

fn path() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("still".to_string()),
        (wild(), wild()).prop_map(|(l, a)| format!("uniform:length={l:e},angle={a:e}")),
        (wild(), wild()).prop_map(|(l, v)| format!("accel:length={l:e},velocity={v:e}")),
        (wild(), wild(), wild()).prop_map(|(a, p, f)| format!("harmonic:amplitude={a:e},period={p:e},phase={f:e}")),
        (wild(), wild(), wild()).prop_map(|(r, s, t)| format!("arc:radius={r:e},sweep={s:e},start={t:e}")),
        (wild(), wild(), wild()).prop_map(|(t, x, y)| format!("keyframes:points=[[0,0,0],[{t:e},{x:e},{y:e}]]")),
        (wild(), wild()).prop_map(|(x, y)| format!("spline:points=[[0,0,0],[0.5,{x:e},{y:e}],[1,0,0]]")),
    ]
}

fn shutter() -> impl Strategy<Value = Option<String>> {
    prop_oneof![
        Just(None),
        (wild(), wild()).prop_map(|(s, l)| Some(format!("box:start={s:e},length={l:e}"))),
        wild().prop_map(|r| Some(format!("trapezoid:ramp={r:e}"))),
        (wild(), wild(), wild()).prop_map(|(o, c, l)| Some(format!("trapezoid:open={o:e},close={c:e},length={l:e}"))),
        (wild(), wild()).prop_map(|(t, v)| Some(format!("table:points=[[0,0],[{t:e},{v:e}],[1,0]]"))),
        (1u32..200, wild(), wild()).prop_map(|(k, p, o)| Some(format!("multi:count={k},period={p:e},open={o:e}"))),
        (wild(), wild()).prop_map(|(o, c)| Some(format!("between-lens:open={o:e},close={c:e}"))),
    ]
}

fn optics() -> impl Strategy<Value = Option<String>> {
    prop_oneof![
        3 => Just(None),
        1 => wild().prop_map(|r| Some(format!("disc:radius={r:e}"))),
        1 => (wild(), wild()).prop_map(|(d, w)| Some(format!("focal-plane:cutoff={d:e},half-width={w:e}"))),
    ]
}

proptest! {
    // A fixed seed: CI sees the same 3000 cases every run (the regressions file replays the
    // cases earlier runs found first).
    #![proptest_config(ProptestConfig {
        cases: 3000,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x00B1_0E1A_B000),
        ..ProptestConfig::default()
    })]

    #[test]
    fn every_spec_builds_or_is_refused(p in path(), s in shutter(), o in optics()) {
        let specs: Vec<String> = std::iter::once(p).chain(s).chain(o).collect();
        let refs: Vec<&str> = specs.iter().map(String::as_str).collect();
        // On a thread of its own, so a case that runs away fails the test by name instead of
        // hanging it.
        let owned = specs.clone();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let refs: Vec<&str> = owned.iter().map(String::as_str).collect();
            let _ = tx.send(Model::from_specs(&refs).and_then(|m| psf::build(&m, &Options::default())));
        });
        let _ = &refs;
        let result = match rx.recv_timeout(std::time::Duration::from_secs(10)) {
            Ok(r) => r,
            Err(_) => return Err(TestCaseError::fail(format!("{specs:?} ran past 10 s"))),
        };
        match result {
            Ok(psf) => {
                prop_assert!(psf.weights().iter().all(|w| w.is_finite() && *w >= 0.0), "{specs:?}: a weight is not finite");
                prop_assert!((psf.sum() - 1.0).abs() < 1e-9, "{specs:?}: sum {}", psf.sum());
            }
            Err(e) => prop_assert!(e.is_input_error(), "{specs:?}: {e}"),
        }
    }
}
