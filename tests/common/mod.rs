//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::Path;
use talus::case::Case;

/// A case from TOML text with `--set` style overrides.
pub fn case(text: &str, overrides: &[&str]) -> Case {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Case::parse(text, "test.toml", Path::new("."), &o).unwrap_or_else(|e| panic!("{e}"))
}

/// A small 2D column of elastic-plastic sand in a tank.
pub const COLUMN_2D: &str = r#"
name = "test"
dimension = 2
[resolution]
dx = 0.005
[time]
end = 0.1
[material]
density = 2000.0
youngs_modulus = 1.0e6
poisson_ratio = 0.3
friction_angle = 30.0
viscosity_alpha = 0.1
[column]
length = 0.05
height = 0.05
[domain]
length = 0.05
"#;

/// The shipped Bui et al. 2008 case.
pub fn bui2008(overrides: &[&str]) -> Case {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Case::load(
        Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/cases/bui2008.toml")),
        &o,
    )
    .unwrap_or_else(|e| panic!("{e}"))
}
