//! An SVG's first closed path as a contour in metres: usvg resolves `viewBox`, `width`/`height`, transforms and the basic shapes into paths of CSS pixels; curves are flattened into a fixed number of points each.

use sim_core::math::Vec2;
use usvg::tiny_skia_path::{PathSegment, Point};

use crate::ImportError;

/// Metres per CSS pixel (96 pixels to the inch).
pub(crate) const METRES_PER_PX: f64 = 0.0254 / 96.0;
/// Points per curve segment (quadratic or cubic Bézier), its end point included.
pub(crate) const POINTS_PER_CURVE: u32 = 16;

/// The first closed contour of the SVG `bytes`, in document order, in metres with y up.
pub(crate) fn contour(file: &str, bytes: &[u8]) -> Result<Vec<Vec2>, ImportError> {
    let options = usvg::Options {
        // No files: an <image> is never looked up, on disk or in the data.
        image_href_resolver: usvg::ImageHrefResolver {
            resolve_data: Box::new(|_, _, _| None),
            resolve_string: Box::new(|_, _| None),
        },
        ..usvg::Options::default()
    };
    let tree = usvg::Tree::from_data(bytes, &options).map_err(|e| ImportError::Svg {
        file: file.to_owned(),
        reason: e.to_string(),
    })?;
    first_closed(tree.root()).ok_or_else(|| ImportError::NoClosedPath {
        file: file.to_owned(),
    })
}

/// The first closed sub-path of the group's paths, depth first in document order.
fn first_closed(group: &usvg::Group) -> Option<Vec<Vec2>> {
    group.children().iter().find_map(|node| match node {
        usvg::Node::Group(g) => first_closed(g),
        usvg::Node::Path(p) => closed_subpath(p),
        _ => None,
    })
}

/// The path's first sub-path that ends with a close, mapped by its absolute transform to
/// metres (in f64), y flipped; the closing point dropped when it repeats the first.
fn closed_subpath(path: &usvg::Path) -> Option<Vec<Vec2>> {
    let t = path.abs_transform();
    let [sx, kx, ky, sy, tx, ty] = [t.sx, t.kx, t.ky, t.sy, t.tx, t.ty].map(f64::from);
    let map = |(x, y): (f64, f64)| {
        Vec2::new(
            (sx * x + kx * y + tx) * METRES_PER_PX,
            -(ky * x + sy * y + ty) * METRES_PER_PX,
        )
    };
    let xy = |p: Point| (f64::from(p.x), f64::from(p.y));
    let mut points: Vec<Vec2> = Vec::new();
    let mut last = (0.0, 0.0);
    for segment in path.data().segments() {
        match segment {
            PathSegment::MoveTo(p) => {
                points.clear();
                last = xy(p);
                points.push(map(last));
            }
            PathSegment::LineTo(p) => {
                last = xy(p);
                points.push(map(last));
            }
            PathSegment::QuadTo(c, p) => {
                let (a, c, z) = (last, xy(c), xy(p));
                for k in 1..=POINTS_PER_CURVE {
                    let u = f64::from(k) / f64::from(POINTS_PER_CURVE);
                    let v = 1.0 - u;
                    let (wa, wc, wz) = (v * v, 2.0 * v * u, u * u);
                    points.push(map((
                        wa * a.0 + wc * c.0 + wz * z.0,
                        wa * a.1 + wc * c.1 + wz * z.1,
                    )));
                }
                last = z;
            }
            PathSegment::CubicTo(c1, c2, p) => {
                let (a, c, d, z) = (last, xy(c1), xy(c2), xy(p));
                for k in 1..=POINTS_PER_CURVE {
                    let u = f64::from(k) / f64::from(POINTS_PER_CURVE);
                    let v = 1.0 - u;
                    let (wa, wc, wd, wz) = (v * v * v, 3.0 * v * v * u, 3.0 * v * u * u, u * u * u);
                    points.push(map((
                        wa * a.0 + wc * c.0 + wd * d.0 + wz * z.0,
                        wa * a.1 + wc * c.1 + wd * d.1 + wz * z.1,
                    )));
                }
                last = z;
            }
            PathSegment::Close => {
                if points.len() > 1 && points.first() == points.last() {
                    points.pop();
                }
                return Some(points);
            }
        }
    }
    None
}
