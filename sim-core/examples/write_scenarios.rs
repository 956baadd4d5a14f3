//! Writes every preset of `sim_core::scenario::presets` to `scenarios/NAME.json` (run from the
//! workspace root: `cargo run -p sim-core --example write_scenarios`); the tests check that the
//! files still equal the presets.
#![expect(
    clippy::disallowed_methods,
    clippy::disallowed_macros,
    reason = "a tool that writes files and reports them, outside the pure library"
)]

use sim_core::scenario::presets;

fn main() -> std::io::Result<()> {
    std::fs::create_dir_all("scenarios")?;
    for name in presets::names() {
        let Some(scenario) = presets::get(name) else {
            continue;
        };
        let path = format!("scenarios/{name}.json");
        std::fs::write(&path, scenario.to_json_pretty())?;
        println!("wrote {path}");
    }
    Ok(())
}
