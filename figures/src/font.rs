//! The embedded `DejaVu Sans` font: registration with plotters (layout) and a font database for
//! resvg (rasterising), so no system font is ever consulted.

use crate::error::FigureError;
use crate::style::FONT_FAMILY;
use plotters::style::FontStyle;
use resvg::usvg::fontdb;
use std::sync::{Arc, OnceLock};

/// `DejaVu Sans` Book (`assets/DejaVuSans.ttf`, licence in `assets/LICENSE-DejaVu.txt`).
pub(crate) const REGULAR: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
/// `DejaVu Sans` Bold (`assets/DejaVuSans-Bold.ttf`).
pub(crate) const BOLD: &[u8] = include_bytes!("../assets/DejaVuSans-Bold.ttf");

/// The family name inside the font files, as resvg matches it.
pub(crate) const FAMILY_NAME: &str = "DejaVu Sans";

static REGISTERED: OnceLock<Result<(), &'static str>> = OnceLock::new();
static DATABASE: OnceLock<Arc<fontdb::Database>> = OnceLock::new();

/// Registers the embedded fonts with plotters under [`FONT_FAMILY`] (once per process).
pub(crate) fn ensure_registered() -> Result<(), FigureError> {
    let result = REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, REGULAR)
            .map_err(|_| "DejaVuSans.ttf")?;
        plotters::style::register_font(FONT_FAMILY, FontStyle::Bold, BOLD)
            .map_err(|_| "DejaVuSans-Bold.ttf")?;
        Ok(())
    });
    result.map_err(|name| FigureError::Font { name })
}

/// A font database holding only the embedded fonts, with every generic family mapped to them.
pub(crate) fn database() -> Arc<fontdb::Database> {
    DATABASE
        .get_or_init(|| {
            let mut db = fontdb::Database::new();
            db.load_font_source(fontdb::Source::Binary(Arc::new(REGULAR)));
            db.load_font_source(fontdb::Source::Binary(Arc::new(BOLD)));
            db.set_sans_serif_family(FAMILY_NAME);
            db.set_serif_family(FAMILY_NAME);
            db.set_monospace_family(FAMILY_NAME);
            db.set_cursive_family(FAMILY_NAME);
            db.set_fantasy_family(FAMILY_NAME);
            Arc::new(db)
        })
        .clone()
}
