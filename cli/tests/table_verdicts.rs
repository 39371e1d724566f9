//! Every table's verdict keeps every limit the table prints: a row says "pass" exactly when each
//! of its gaps is within the bound printed beside it, and a figure with a limit that does not
//! enter the verdict is labelled as information.

mod common;

/// The cells of each data row of the first Markdown table in `page` under a header row holding
/// `first_header`.
fn rows(page: &str, first_header: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut lines = page
        .lines()
        .skip_while(|l| !l.starts_with(&format!("| {first_header}")));
    let cells = |l: &str| -> Vec<String> {
        l.trim()
            .trim_matches('|')
            .split(" | ")
            .map(|c| c.trim().to_string())
            .collect()
    };
    let header = cells(lines.next().expect("the table's header"));
    let data = lines.skip(1).take_while(|l| l.starts_with('|')).map(cells).collect();
    (header, data)
}

/// The number a cell starts with.
fn number(cell: &str) -> f64 {
    let text: String = cell
        .trim()
        .chars()
        .take_while(|c| c.is_ascii_digit() || "+-.eE".contains(*c))
        .collect();
    text.parse()
        .unwrap_or_else(|_| panic!("`{cell}` does not start with a number"))
}

#[test]
fn the_validation_table_passes_a_case_exactly_when_every_gap_is_within_its_bound() {
    let dir = common::temp_dir("verdict-validation");
    let (code, err) = common::run_in(&dir, &["validate", "--out", "v"]);
    assert_eq!(code, 0, "{err}");
    let page = std::fs::read_to_string(dir.join("v/validation.md")).unwrap();
    // The weights' limit is printed in the page's preamble.
    let limit: f64 = number(page.split("(must be ≤ ").nth(1).expect("the weights' limit"));
    let (header, data) = rows(&page, "case");
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h.starts_with(name))
            .unwrap_or_else(|| panic!("{name}: {header:?}"))
    };
    let (gap, bound, alias, weights, result) = (
        col("max gap"),
        col("bound"),
        col("alias route"),
        col("weights gap"),
        col("result"),
    );
    assert!(data.len() >= 16, "{} rows", data.len());
    for row in &data {
        let mut keeps = number(&row[gap]) <= number(&row[bound]);
        if row[alias] != "—" {
            let (g, b) = row[alias].split_once(" / ").unwrap();
            keeps &= number(g) <= number(b);
        }
        if row[weights] != "—" {
            keeps &= number(&row[weights]) <= limit;
        }
        assert_eq!(row[result] == "pass", keeps, "{row:?}");
    }
}

#[test]
fn the_rendered_mtf_table_passes_a_target_exactly_when_both_gaps_are_within_their_bounds() {
    let dir = common::temp_dir("verdict-rendered");
    let (code, err) = common::run_in(
        &dir,
        &[
            "validate",
            "--rendered",
            "--target",
            "edge-accel",
            "--target",
            "edge-uniform",
            "--time-samples",
            "16",
            "--out",
            "r",
        ],
    );
    assert!(code == 0 || code == 1, "{err}");
    let page = std::fs::read_to_string(dir.join("r/rendered-mtf.md")).unwrap();
    let (header, data) = rows(&page, "target");
    let result = header.iter().position(|h| h == "result").unwrap();
    assert_eq!(data.len(), 2, "{data:?}");
    for row in &data {
        // Each "(÷ bound)" column's ratio, and each printed limit outside them is information.
        let mut keeps = true;
        for (h, cell) in header.iter().zip(row) {
            if h.contains("(÷ bound)") {
                let ratio: f64 = cell.split('(').nth(1).unwrap().trim_end_matches(')').parse().unwrap();
                keeps &= ratio <= 1.0;
            } else if cell.contains("limit") {
                assert!(h.contains("(information)"), "`{h}` prints a limit outside the verdict");
            }
        }
        assert_eq!(row[result] == "pass", keeps, "{row:?}");
    }
}
