//! Fuzzing the parsers (issue 12): case files and ESRI ASCII rasters made
//! by random edits of valid ones, and random `--set` overrides with hostile
//! values. Whatever the input, parsing returns a case or a one-line error,
//! never a panic; an accepted case of a size a test can afford builds its
//! scene (or refuses it) without a panic either.
//!
//! CI runs a bounded number of cases (seconds); a campaign sets
//! `PROPTEST_CASES`, e.g. `PROPTEST_CASES=200000 cargo test --release --test fuzz`
//! (docs/usage.md "Reliability" says what the last one found).

mod common;

use proptest::prelude::*;
use std::path::Path;
use talus::case::{Case, Setup};
use talus::scene::Scene;
use talus::space::Real;
use talus::terrain::raster;

/// The cases CI tries per property (a campaign raises it with PROPTEST_CASES).
fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(256);
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Characters an edit may insert: those the formats are made of.
const ALPHABET: &[u8] = b"0123456789.-+eE=[]{}\",# \n\tabcdxyzn_";

/// Applies edits `(position, kind, character)` to `text`: delete, insert or
/// replace a byte (positions wrap around the text).
fn mutate(text: &str, edits: &[(usize, u8, usize)]) -> String {
    let mut bytes = text.as_bytes().to_vec();
    for &(at, kind, c) in edits {
        let c = ALPHABET[c % ALPHABET.len()];
        let at = at % (bytes.len() + 1);
        match kind % 3 {
            0 if at < bytes.len() => {
                bytes.remove(at);
            }
            1 => bytes.insert(at, c),
            _ if at < bytes.len() => bytes[at] = c,
            _ => {}
        }
    }
    String::from_utf8(bytes).expect("an ASCII alphabet keeps UTF-8")
}

/// The texts the edits start from: the shipped Bui case and the small tank
/// and field cases of the tests.
fn seeds() -> Vec<String> {
    vec![
        std::fs::read_to_string(common::root().join("cases/bui2008.toml")).unwrap(),
        common::COLUMN_2D.to_string(),
        common::FIELD_2D.to_string(),
    ]
}

/// Whether building the scene of an accepted case is cheap enough to try
/// here (the scene's own checks refuse what does not fit the machine, but
/// a test cannot afford a large one).
fn small(case: &Case) -> bool {
    let dx = case.resolution.dx;
    match case.setup() {
        Setup::Tank { domain, column } => {
            let h = domain.height.unwrap_or(column.height);
            domain.length / dx * h / dx < 1e5 && case.dimension == 2
        }
        Setup::Field { terrain, release } => {
            let span = |t: &Option<Vec<[Real; 2]>>| {
                t.as_ref().map(|p| {
                    p.iter()
                        .map(|q| q[0].abs().max(q[1].abs()))
                        .fold(0.0, Real::max)
                })
            };
            let terrain = span(&terrain.profile).unwrap_or(Real::INFINITY);
            let release = span(&release.thickness_profile).unwrap_or(Real::INFINITY);
            case.dimension == 2 && terrain / dx < 1e4 && release / dx < 1e4
        }
    }
}

/// Parses `text` (and builds its scene when small): Ok or Err, never a panic.
fn parse_and_build(text: &str, overrides: &[String]) {
    if let Ok(case) = Case::parse(text, "fuzz.toml", Path::new("cases"), overrides)
        && small(&case)
    {
        let _ = Scene::<2>::build(&case);
    }
}

/// Hostile values for overrides.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("1e308".to_string()),
        Just("1e-300".to_string()),
        Just("18446744073709551615".to_string()),
        Just("\"\"".to_string()),
        Just("[]".to_string()),
        Just("[[0.0, 1e300], [1.0, 0.0]]".to_string()),
        Just("{}".to_string()),
        any::<f64>().prop_map(|v| format!("{v:e}")),
        any::<i64>().prop_map(|v| v.to_string()),
        "[a-z./]{0,12}".prop_map(|s| format!("{s:?}")),
    ]
}

/// Keys for overrides: real ones, a few made up.
const KEYS: &[&str] = &[
    "name",
    "dimension",
    "resolution.dx",
    "resolution.h_over_dx",
    "time.end",
    "time.cfl",
    "time.output_interval",
    "time.max_steps",
    "material.density",
    "material.youngs_modulus",
    "material.poisson_ratio",
    "material.friction_angle",
    "material.cohesion",
    "material.dilatancy_angle",
    "material.viscosity_alpha",
    "material.kinematic_viscosity",
    "column.length",
    "column.height",
    "domain.length",
    "domain.height",
    "domain.periodic",
    "boundary.layers",
    "boundary.condition",
    "initial_stress.k0",
    "checkpoint.interval",
    "numerics.slope_angle",
    "numerics.gravity",
    "terrain.profile",
    "release.thickness_profile",
    "output.profile_times",
    "stages",
    "x.y",
];

proptest! {
    #![proptest_config(config())]

    #[test]
    fn edited_case_files_parse_or_are_refused(
        seed in 0usize..3,
        edits in prop::collection::vec((any::<usize>(), any::<u8>(), any::<usize>()), 1..10),
    ) {
        let text = mutate(&seeds()[seed], &edits);
        parse_and_build(&text, &[]);
    }

    #[test]
    fn hostile_overrides_parse_or_are_refused(
        seed in 0usize..3,
        sets in prop::collection::vec((0..KEYS.len(), value()), 1..4),
    ) {
        let overrides: Vec<String> =
            sets.iter().map(|(k, v)| format!("{}={v}", KEYS[*k])).collect();
        parse_and_build(&seeds()[seed], &overrides);
    }

    #[test]
    fn edited_rasters_parse_or_are_refused(
        edits in prop::collection::vec((any::<usize>(), any::<u8>(), any::<usize>()), 1..12),
    ) {
        let grid = "ncols 4\nnrows 3\nxllcorner 1000.5\nyllcorner -20\ncellsize 2.5\n\
                    NODATA_value -9999\n1 2 3 4\n5 -9999 7 8\n9 10 11 12\n";
        if let Ok(r) = raster::parse_ascii(&mutate(grid, &edits)) {
            prop_assert_eq!(r.values.len(), r.ncols * r.nrows);
            prop_assert!(r.cell > 0.0 && r.x0.is_finite() && r.y0.is_finite());
        }
    }
}
