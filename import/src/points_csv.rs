//! A CSV of points as a contour: the header `x_m,y_m`, then one point a line (metres); blank lines are skipped, and a last point repeating the first is dropped (a closed listing).

use sim_core::math::Vec2;

use crate::ImportError;

/// The header a points CSV starts with.
pub(crate) const HEADER: &str = "x_m,y_m";

/// The points of the CSV `bytes`.
pub(crate) fn contour(file: &str, bytes: &[u8]) -> Result<Vec<Vec2>, ImportError> {
    let text = core::str::from_utf8(bytes).map_err(|e| ImportError::NotText {
        file: file.to_owned(),
        byte: e.valid_up_to(),
    })?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text.lines().enumerate();
    let header = lines.next().map_or("", |(_, l)| l.trim());
    let cells: Vec<&str> = header.split(',').map(str::trim).collect();
    if cells.join(",") != HEADER {
        return Err(ImportError::CsvHeader {
            file: file.to_owned(),
            found: header.to_owned(),
        });
    }
    let mut points = Vec::new();
    for (k, line) in lines {
        let line_no = k + 1;
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let [x, y] = cells[..] else {
            return Err(ImportError::CsvColumns {
                file: file.to_owned(),
                line: line_no,
                got: cells.len(),
            });
        };
        let number = |text: &str, column: &'static str| {
            text.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| ImportError::CsvNumber {
                    file: file.to_owned(),
                    line: line_no,
                    column,
                    text: text.to_owned(),
                })
        };
        points.push(Vec2::new(number(x, "x_m")?, number(y, "y_m")?));
    }
    if points.len() > 1 && points.first() == points.last() {
        points.pop();
    }
    Ok(points)
}
