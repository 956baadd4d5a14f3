//! SVG → PNG rasterisation with resvg and the embedded font, and writing figures to disk.

use crate::error::FigureError;
use crate::{font, style};
use resvg::{tiny_skia, usvg};
use std::path::Path;

/// Width in pixels of every figure (SVG user units and PNG pixels alike).
pub const FIGURE_WIDTH: u32 = 1200;

/// A figure rendered in memory: the SVG document and the PNG rasterised from it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RenderedFigure {
    /// The SVG document (UTF-8).
    pub svg: String,
    /// The PNG file's bytes (8-bit RGB).
    pub png: Vec<u8>,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl RenderedFigure {
    /// Writes the SVG to `svg_path` and the PNG to `png_path`.
    ///
    /// # Errors
    /// [`FigureError::Write`] naming the first path that could not be written.
    pub fn write(&self, svg_path: &Path, png_path: &Path) -> Result<(), FigureError> {
        write_file(svg_path, self.svg.as_bytes())?;
        write_file(png_path, &self.png)
    }
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), FigureError> {
    std::fs::write(path, bytes).map_err(|source| FigureError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Divides the `width` and `height` of the root `<svg>` element by the supersampling factor,
/// keeping its `viewBox`, so the document's size is the output size (see [`style::SS`]).
pub(crate) fn downscale_header(svg: String) -> String {
    let Some(end) = svg.find('>') else {
        return svg;
    };
    let (head, rest) = svg.split_at(end);
    let scale = |attr: &str, head: &str| -> Option<String> {
        let key = format!("{attr}=\"");
        let start = head.find(&key)? + key.len();
        let len = head[start..].find('"')?;
        let value: u32 = head[start..start + len].parse().ok()?;
        Some(format!(
            "{}{}{}",
            &head[..start],
            value / style::SS,
            &head[start + len..]
        ))
    };
    let Some(head) = scale("width", head).and_then(|h| scale("height", &h)) else {
        return svg;
    };
    head + rest
}

/// Rasterises `svg` and bundles both.
pub(crate) fn rendered(svg: String) -> Result<RenderedFigure, FigureError> {
    let (png, width, height) = rasterise(&svg)?;
    Ok(RenderedFigure {
        svg,
        png,
        width,
        height,
    })
}

/// See [`crate::svg_to_png`].
pub(crate) fn svg_to_png(svg: &str) -> Result<Vec<u8>, FigureError> {
    rasterise(svg).map(|(png, _, _)| png)
}

fn rasterise(svg: &str) -> Result<(Vec<u8>, u32, u32), FigureError> {
    let options = usvg::Options {
        font_family: font::FAMILY_NAME.to_owned(),
        fontdb: font::database(),
        ..usvg::Options::default()
    };
    let tree = usvg::Tree::from_str(svg, &options).map_err(|e| FigureError::Raster {
        message: format!("the SVG does not parse: {e}"),
    })?;
    let size = tree.size().to_int_size();
    let (width, height) = (size.width(), size.height());
    let mut pixmap = tiny_skia::Pixmap::new(width, height).ok_or_else(|| FigureError::Raster {
        message: format!("cannot allocate a {width}×{height} pixmap"),
    })?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        tiny_skia::Transform::identity(),
        &mut pixmap.as_mut(),
    );

    // The background is opaque white, so dropping alpha loses nothing and shrinks the file.
    let rgb: Vec<u8> = pixmap
        .data()
        .chunks_exact(4)
        .flat_map(|px| [px[0], px[1], px[2]])
        .collect();
    let mut png_bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut png_bytes, width, height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder
            .write_header()
            .map_err(|source| FigureError::PngEncode { source })?;
        writer
            .write_image_data(&rgb)
            .map_err(|source| FigureError::PngEncode { source })?;
        writer
            .finish()
            .map_err(|source| FigureError::PngEncode { source })?;
    }
    Ok((png_bytes, width, height))
}
