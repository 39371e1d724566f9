//! What every family of generated cases draws on: the seeded generator, the valid files the
//! cases start from, a case's shape, and motion specs with wild numbers. Its own module so that
//! `cases` and `soup` both use it and neither uses the other.

/// A deterministic generator (SplitMix64). Written out here because the program needs only
/// uniform bits from a seed, reproducible across versions; that is ten lines, not a dependency.
pub struct Rng(u64);

impl Rng {
    /// The generator for case `index` of the run seeded `seed`.
    pub fn for_case(seed: u64, index: u64) -> Rng {
        let mut r = Rng(seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        r.next();
        r
    }

    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `0..n` (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }

    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }

    /// Picks an index by weight.
    pub fn weighted(&mut self, weights: &[u32]) -> usize {
        let total: u32 = weights.iter().sum();
        let mut x = self.below(total as usize) as u32;
        for (i, w) in weights.iter().enumerate() {
            if x < *w {
                return i;
            }
            x -= w;
        }
        weights.len() - 1
    }

    /// A number from anywhere in f64's range, mostly ordinary, signs and specials included.
    pub fn wild(&mut self) -> f64 {
        match self.weighted(&[10, 2, 3, 1, 1, 1, 1, 1]) {
            0 => 10f64.powf(self.unit() * 6.0 - 3.0),
            1 => 10f64.powf(self.unit() * 600.0 - 300.0),
            2 => -(10f64.powf(self.unit() * 6.0 - 3.0)),
            3 => 0.0,
            4 => f64::NAN,
            5 => f64::INFINITY,
            6 => 1e-320,
            _ => (self.below(20) as f64) - 5.0,
        }
    }

    /// [`Rng::wild`] as TOML/CLI text (`nan`, `inf`, `-inf` as TOML spells them).
    pub fn wild_text(&mut self) -> String {
        number_text(self.wild())
    }
}

pub fn number_text(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{x:e}")
    }
}

/// Valid files the cases start from (made once per run by the binary under test).
pub struct Assets {
    /// A 48 px test chart, 8-bit PNG.
    pub png8: Vec<u8>,
    /// The same chart, 16-bit PNG.
    pub png16: Vec<u8>,
    /// The same chart, OpenEXR.
    pub exr: Vec<u8>,
    /// A 768 px chart, 16-bit PNG: large enough for the memory budget to matter.
    pub large: Vec<u8>,
}

/// A random motion spec with wild numbers.
pub fn motion(r: &mut Rng) -> String {
    let w = |r: &mut Rng| r.wild_text();
    match r.below(9) {
        0 => "still".into(),
        1 => format!("uniform:length={},angle={}", w(r), w(r)),
        2 => format!("uniform:vector=[{},{}]", w(r), w(r)),
        3 => format!("accel:length={},velocity={},angle={}", w(r), w(r), w(r)),
        4 => format!("harmonic:amplitude={},period={},phase={}", w(r), w(r), w(r)),
        5 => format!("arc:radius={},sweep={},start={}", w(r), w(r), w(r)),
        6 | 7 => {
            let kind = if r.chance(0.5) { "keyframes" } else { "spline" };
            let n = 1 + r.below(5);
            let points: Vec<String> = (0..n)
                .map(|i| {
                    let t = if r.chance(0.8) {
                        number_text(i as f64 / n as f64)
                    } else {
                        w(r)
                    };
                    format!("[{t},{},{}]", w(r), w(r))
                })
                .collect();
            format!("{kind}:points=[{}]", points.join(","))
        }
        _ => format!(
            "sum:paths=[{{kind=\"uniform\",length={}}},{{kind=\"harmonic\",amplitude={},period={}}}]",
            w(r),
            w(r),
            w(r)
        ),
    }
}

/// A case's arguments and the files it needs in its folder.
pub type Built = (Vec<String>, Vec<(String, Vec<u8>)>);

/// An input file with these bytes is made a named pipe instead (nothing ever writes to it).
pub const FIFO: &[u8] = b"\0blurlab-fuzz: a named pipe\0";

/// An input file with these bytes is made an empty folder instead.
pub const FOLDER: &[u8] = b"\0blurlab-fuzz: a folder\0";
