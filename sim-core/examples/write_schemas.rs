//! Writes the JSON Schemas of scenario and sweep files to `schemas/scenario.schema.json` and
//! `schemas/sweep.schema.json` (run from the workspace root: `cargo run -p sim-core --features
//! schema --example write_schemas`); `tests/schemas.rs` checks that the files still equal them.
#![expect(
    clippy::disallowed_methods,
    clippy::disallowed_macros,
    reason = "a tool that writes files and reports them, outside the pure library"
)]

use sim_core::scenario::schema;

fn main() -> std::io::Result<()> {
    std::fs::create_dir_all("schemas")?;
    for (path, value) in [
        ("schemas/scenario.schema.json", schema::scenario_schema()),
        ("schemas/sweep.schema.json", schema::sweep_schema()),
    ] {
        std::fs::write(path, schema::schema_text(&value))?;
        println!("wrote {path}");
    }
    Ok(())
}
