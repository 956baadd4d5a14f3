//! The error type of figure rendering and writing.

use std::path::PathBuf;

/// Why a figure could not be rendered or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FigureError {
    /// A [`TimeFigure`](crate::TimeFigure) without panels.
    #[error("figure {title:?} has no panels")]
    NoPanels {
        /// The figure's title.
        title: String,
    },
    /// A [`TimeFigure`](crate::TimeFigure) with more panels than fit a readable figure.
    #[error("figure {title:?} has {count} panels; at most {max} fit")]
    TooManyPanels {
        /// The figure's title.
        title: String,
        /// How many panels it has.
        count: usize,
        /// The most allowed.
        max: usize,
    },
    /// No finite data point anywhere in the figure.
    #[error("figure {title:?} has no finite data point to plot")]
    NoData {
        /// The figure's title.
        title: String,
    },
    /// The finite data span a range whose width overflows `f64`.
    #[error("figure {title:?}: {axis} values from {min} to {max} span more than f64 can hold")]
    RangeTooWide {
        /// The figure's title.
        title: String,
        /// `"x"` or `"y"`.
        axis: &'static str,
        /// Smallest value.
        min: f64,
        /// Largest value.
        max: f64,
    },
    /// The embedded font could not be loaded (a corrupt build).
    #[error("the embedded font {name} could not be loaded")]
    Font {
        /// The font's file name.
        name: &'static str,
    },
    /// The plotting backend failed while drawing.
    #[error("drawing figure {title:?} failed: {message}")]
    Draw {
        /// The figure's title.
        title: String,
        /// The backend's message.
        message: String,
    },
    /// The SVG could not be rasterised.
    #[error("rasterising the SVG failed: {message}")]
    Raster {
        /// What went wrong.
        message: String,
    },
    /// The PNG encoder failed.
    #[error("encoding the PNG failed: {source}")]
    PngEncode {
        /// The encoder's error.
        #[source]
        source: png::EncodingError,
    },
    /// A file could not be written.
    #[error("could not write {}: {source}", path.display())]
    Write {
        /// The file that could not be written.
        path: PathBuf,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
}

impl FigureError {
    /// A [`FigureError::Draw`] for the figure titled `title`.
    pub(crate) fn draw(title: &str, err: impl std::fmt::Display) -> Self {
        Self::Draw {
            title: title.to_owned(),
            message: err.to_string(),
        }
    }
}
