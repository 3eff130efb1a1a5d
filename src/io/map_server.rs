//! ROS map_server occupancy maps: a binary PGM image (top row = largest y) and a YAML
//! file with resolution and origin.

use crate::grid::Grid;

/// PGM value of an occupied cell.
pub const OCCUPIED: u8 = 0;
/// PGM value of a free cell.
pub const FREE: u8 = 254;
/// PGM value of an unknown cell.
pub const UNKNOWN: u8 = 205;

/// The PGM (P5) bytes of a grid of map_server values (`OCCUPIED`, `FREE`, `UNKNOWN`).
pub fn pgm(grid: &Grid<u8>) -> Vec<u8> {
    let g = grid.geometry;
    let mut out = format!("P5\n{} {}\n255\n", g.width, g.height).into_bytes();
    for j in (0..g.height).rev() {
        out.extend_from_slice(&grid.cells[j * g.width..(j + 1) * g.width]);
    }
    out
}

/// The YAML that map_server reads next to `image`.
pub fn yaml(grid: &Grid<u8>, image: &str) -> String {
    let g = grid.geometry;
    format!(
        "image: {image}\nresolution: {}\norigin: [{}, {}, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
        g.resolution, g.origin[0], g.origin[1]
    )
}

/// A ground-truth raster (true = occupied) as map_server values.
pub fn from_occupancy(occupied: &Grid<bool>) -> Grid<u8> {
    Grid {
        geometry: occupied.geometry,
        cells: occupied
            .cells
            .iter()
            .map(|&o| if o { OCCUPIED } else { FREE })
            .collect(),
    }
}

/// Parses PGM (P5, maxval 255) bytes and the `resolution`/`origin` of its YAML back
/// into a grid; `path` names the image in errors.
pub fn parse(path: &std::path::Path, pgm: &[u8], yaml: &str) -> Result<Grid<u8>, super::FileError> {
    let bad = |field: &str, message: &str| super::FileError::parse(path, 1, field, message);
    let mut header = Vec::new();
    let mut pos = 0;
    while header.len() < 4 {
        while pos < pgm.len() && pgm[pos].is_ascii_whitespace() {
            pos += 1;
        }
        let start = pos;
        while pos < pgm.len() && !pgm[pos].is_ascii_whitespace() {
            pos += 1;
        }
        if start == pos {
            return Err(bad("header", "truncated PGM header"));
        }
        header.push(String::from_utf8_lossy(&pgm[start..pos]).into_owned());
    }
    pos += 1;
    if header[0] != "P5" || header[3] != "255" {
        return Err(bad("header", "not a binary 8-bit PGM (P5, maxval 255)"));
    }
    let width: usize = header[1]
        .parse()
        .map_err(|_| bad("width", "not a number"))?;
    let height: usize = header[2]
        .parse()
        .map_err(|_| bad("height", "not a number"))?;
    let end = width.checked_mul(height).and_then(|n| n.checked_add(pos));
    let pixels = end
        .and_then(|end| pgm.get(pos..end))
        .ok_or_else(|| bad("pixels", "fewer pixels than width × height"))?;
    let mut resolution = None;
    let mut origin = None;
    for line in yaml.lines() {
        if let Some(v) = line.strip_prefix("resolution:") {
            resolution = v.trim().parse::<f64>().ok();
        } else if let Some(v) = line.strip_prefix("origin:") {
            let xs: Vec<f64> = v
                .trim()
                .trim_matches(['[', ']'])
                .split(',')
                .filter_map(|s| s.trim().parse().ok())
                .collect();
            origin = (xs.len() >= 2).then(|| [xs[0], xs[1]]);
        }
    }
    let geometry = crate::grid::GridGeometry {
        origin: origin.ok_or_else(|| bad("origin", "missing from the YAML"))?,
        resolution: resolution.ok_or_else(|| bad("resolution", "missing from the YAML"))?,
        width,
        height,
    };
    let mut cells = Vec::with_capacity(width * height);
    for j in (0..height).rev() {
        cells.extend_from_slice(&pixels[j * width..(j + 1) * width]);
    }
    Ok(Grid { geometry, cells })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::GridGeometry;

    #[test]
    fn pgm_round_trips_with_bottom_row_last() {
        let geometry = GridGeometry {
            origin: [-1.0, 2.5],
            resolution: 0.05,
            width: 3,
            height: 2,
        };
        let grid = Grid {
            geometry,
            cells: vec![OCCUPIED, FREE, FREE, UNKNOWN, UNKNOWN, OCCUPIED],
        };
        let bytes = pgm(&grid);
        // Top row of the image is the grid's last row.
        assert_eq!(
            &bytes[bytes.len() - 6..bytes.len() - 3],
            &[UNKNOWN, UNKNOWN, OCCUPIED]
        );
        let back = parse(std::path::Path::new("m.pgm"), &bytes, &yaml(&grid, "m.pgm")).unwrap();
        assert_eq!(back, grid);
    }
}
